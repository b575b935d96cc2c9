// The images a family's Content / Signals / Perceived hold, as NumPy arrays
// for Python (name -> read-only array that keeps its owner alive, no copy).
// The family contract has no generic image accessor, so each family's types
// list theirs here, one small overload each; a type without one gives {}.
#pragma once

#include <pybind11/pybind11.h>

#include <string>
#include <vector>

#include "displays/bitdepth/family.h"
#include "displays/curved/family.h"
#include "displays/filmic/family.h"
#include "displays/hdr/family.h"
#include "displays/lightfield/family.h"
#include "displays/multiplanar/family.h"
#include "displays/perceptual/family.h"
#include "displays/projector/family.h"
#include "displays/tonemap/family.h"
#include "displays/wall/family.h"
#include "numpy_image.h"

namespace compdisp::py_bind {

namespace py = pybind11;

// Collects named images into a dict; empty images are skipped.
class ImageDict {
public:
    explicit ImageDict(py::handle owner) : owner_(owner) {}
    void add(const std::string& name, const Image& img) {
        if (!img.empty()) dict_[py::str(name)] = view_array(img, owner_);
    }
    void add(const std::string& name, const CodeImage& codes) {
        if (codes.value_count()) dict_[py::str(name)] = view_array(codes, owner_);
    }
    template <class T>
    void add_all(const std::string& prefix, const std::vector<T>& list) {
        for (std::size_t i = 0; i < list.size(); ++i) add(prefix + std::to_string(i), list[i]);
    }
    py::dict take() { return dict_; }

private:
    py::handle owner_;
    py::dict dict_;
};

// The fallback: no images known.
template <class T>
py::dict images_of(const T&, py::handle) {
    return {};
}

py::dict images_of(const bitdepth::Content& c, py::handle owner);
py::dict images_of(const bitdepth::Family::Signals& s, py::handle owner);
py::dict images_of(const bitdepth::Family::Perceived& q, py::handle owner);
py::dict images_of(const hdr::Family::Content& c, py::handle owner);
py::dict images_of(const hdr::Family::Signals& s, py::handle owner);
py::dict images_of(const hdr::Family::Perceived& q, py::handle owner);
py::dict images_of(const tonemap::Family::Content& c, py::handle owner);
py::dict images_of(const tonemap::Family::Signals& s, py::handle owner);
py::dict images_of(const tonemap::Family::Perceived& q, py::handle owner);
py::dict images_of(const lightfield::Family::Content& c, py::handle owner);
py::dict images_of(const lightfield::Family::Signals& s, py::handle owner);
py::dict images_of(const lightfield::Family::Perceived& q, py::handle owner);
py::dict images_of(const multiplanar::Family::Signals& s, py::handle owner);
py::dict images_of(const multiplanar::Family::Perceived& q, py::handle owner);
py::dict images_of(const curved::Family::Signals& s, py::handle owner);
py::dict images_of(const curved::Family::Perceived& q, py::handle owner);
py::dict images_of(const filmic::Family::Content& c, py::handle owner);
py::dict images_of(const filmic::Family::Signals& s, py::handle owner);
py::dict images_of(const filmic::Family::Perceived& q, py::handle owner);
py::dict images_of(const projector::Family::Content& c, py::handle owner);
py::dict images_of(const projector::Family::Signals& s, py::handle owner);
py::dict images_of(const projector::Family::Perceived& q, py::handle owner);

}  // namespace compdisp::py_bind
