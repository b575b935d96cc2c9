#include "numpy_image.h"

#include <fmt/format.h>

#include <cstring>
#include <stdexcept>

namespace compdisp::py_bind {

namespace {
struct Shape {
    int height = 0, width = 0, channels = 0;
};

Shape shape_of(const py::array& a, const char* name) {
    if (a.ndim() != 2 && a.ndim() != 3)
        throw py::value_error(fmt::format("{}: an H x W or H x W x C array; found {} dimensions", name, a.ndim()));
    Shape s{int(a.shape(0)), int(a.shape(1)), a.ndim() == 3 ? int(a.shape(2)) : 1};
    if (s.channels != 1 && s.channels != 3 && s.channels != 4)
        throw py::value_error(fmt::format("{}: 1, 3 or 4 channels; found {}", name, s.channels));
    if (s.width <= 0 || s.height <= 0) throw py::value_error(fmt::format("{}: an empty array", name));
    return s;
}

std::vector<py::ssize_t> array_shape(int height, int width, int channels) {
    if (channels == 1) return {height, width};
    return {height, width, channels};
}
}  // namespace

Image to_image(const FloatArray& array, Encoding encoding, const char* name) {
    const Shape s = shape_of(array, name);
    Image img(s.width, s.height, s.channels, 0.0f, encoding);
    std::memcpy(img.data(), array.data(), img.value_count() * sizeof(float));
    return img;
}

CodeImage to_codes(const CodeArray& array, int bits, const char* name) {
    require_bit_depth(bits, "", name);
    const Shape s = shape_of(array, name);
    CodeImage codes(s.width, s.height, s.channels, bits);
    std::memcpy(codes.data(), array.data(), codes.value_count() * sizeof(std::uint16_t));
    for (std::size_t i = 0; i < codes.value_count(); ++i)
        if (codes.data()[i] > codes.max_code())
            throw py::value_error(fmt::format("{}: codes of {} bits are 0..{}; found {}", name, bits,
                                              codes.max_code(), codes.data()[i]));
    return codes;
}

py::array_t<float> to_array(Image&& image) {
    auto* owned = new Image(std::move(image));
    py::capsule base(owned, [](void* p) { delete static_cast<Image*>(p); });
    return py::array_t<float>(array_shape(owned->height(), owned->width(), owned->channels()), owned->data(), base);
}

py::array_t<std::uint16_t> to_array(CodeImage&& codes) {
    auto* owned = new CodeImage(std::move(codes));
    py::capsule base(owned, [](void* p) { delete static_cast<CodeImage*>(p); });
    return py::array_t<std::uint16_t>(array_shape(owned->height(), owned->width(), owned->channels()),
                                      owned->data(), base);
}

namespace {
template <class T>
py::array_t<T> readonly(py::array_t<T> a) {
    py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
    return a;
}
}  // namespace

py::array_t<float> view_array(const Image& image, py::handle owner) {
    return readonly(py::array_t<float>(array_shape(image.height(), image.width(), image.channels()), image.data(),
                                       owner));
}

py::array_t<std::uint16_t> view_array(const CodeImage& codes, py::handle owner) {
    return readonly(py::array_t<std::uint16_t>(array_shape(codes.height(), codes.width(), codes.channels()),
                                               codes.data(), owner));
}

Encoding encoding_arg(const std::string& text) {
    if (text == "linear") return Encoding::linear;
    if (text == "srgb") return Encoding::srgb;
    if (text == "pq") return Encoding::pq;
    if (text == "hlg") return Encoding::hlg;
    throw py::value_error("encoding: linear, srgb, pq or hlg; found \"" + text + "\"");
}

}  // namespace compdisp::py_bind
