// OpenEXR through the OpenEXR library itself (core/codecs/reader.h).
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/codecs/reader.h"

namespace compdisp::codecs {

// The first part of a scanline or tiled file: its data window, channels R, G,
// B, A first (then the others, which image_io refuses), half/float/uint.
// Returns nullptr and sets `error` when OpenEXR cannot open it.
std::unique_ptr<Reader> open_exr(const std::filesystem::path& path, std::string& error);

// Writes interleaved float pixels, one channel per name (any names: "Y";
// "R", "G", "B", "A"; "depth.Z"), as a ZIP compressed scanline file of half
// or float samples, with whiteLuminance when `nits_per_unit` > 0. Returns ""
// or why it failed.
std::string write_exr_file(const std::filesystem::path& path, const float* pixels, int width, int height,
                           const std::vector<std::string>& names, bool half, double nits_per_unit);

}  // namespace compdisp::codecs
