// PNG through libpng itself (core/codecs/reader.h).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "core/codecs/reader.h"

namespace compdisp::codecs {

// A PNG in memory (`bytes`, the whole file): grey, RGB or RGBA (palettes and
// their transparency expanded to RGB(A), grey below 8 bits scaled to 8 bits,
// grey+alpha kept as 2 channels for image_io to refuse), 8 or 16 bits, the
// significant bits from compdisp's text record or sBIT. Returns nullptr and
// sets `error` when libpng refuses the header.
std::unique_ptr<Reader> open_png(std::string bytes, std::string& error);

// Container samples (8-bit when `wide` is false, else 16-bit; 1, 3 or 4
// channels) encoded as a PNG file in memory, with no row filter and zlib's
// default level, the significant bits recorded as sBIT and as compdisp's
// text record when below the container.
std::string encode_png(const std::uint16_t* samples, int width, int height, int channels, bool wide, int significant_bits);

}  // namespace compdisp::codecs
