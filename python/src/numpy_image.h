// NumPy <-> compdisp images for the Python module.
//
// Arrays are H x W (one channel) or H x W x C, float32 for Image and uint16
// for CodeImage, C-contiguous. An image going out to Python is moved into a
// capsule that owns it and the array points at its pixels: no copy. An image
// coming in is copied once into an Image (which owns its huge-page-advised
// buffer); arrays of other dtypes or strides are converted by NumPy first.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>

#include "core/image.h"
#include "core/quantize.h"

namespace compdisp::py_bind {

namespace py = pybind11;

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;
using CodeArray = py::array_t<std::uint16_t, py::array::c_style | py::array::forcecast>;

// An array to an Image with `encoding`; `name` is the argument's name in errors.
Image to_image(const FloatArray& array, Encoding encoding, const char* name);
// A uint16 array to codes of `bits` significant bits (each code checked).
CodeImage to_codes(const CodeArray& array, int bits, const char* name);

// Moves the image into a capsule that the returned array owns (no copy).
py::array_t<float> to_array(Image&& image);
py::array_t<std::uint16_t> to_array(CodeImage&& codes);
// A read-only view of an image owned by `owner` (kept alive by the array).
py::array_t<float> view_array(const Image& image, py::handle owner);
py::array_t<std::uint16_t> view_array(const CodeImage& codes, py::handle owner);

// "linear" | "srgb" | "pq" | "hlg" -> Encoding (a ValueError naming `name` otherwise).
Encoding encoding_arg(const std::string& text);

}  // namespace compdisp::py_bind
