// Image files whose headers claim a size they do not hold (a valid small file
// written first, then its header patched), for the input-limit tests of
// core_tests and cli_tests.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "core/image_io.h"
#include "core/test_patterns.h"
#include "test_util.h"

namespace compdisp::test_util {

inline void put_u32_le(std::string& b, std::size_t at, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) b[at + i] = char((v >> (8 * i)) & 0xff);
}
inline void put_u32_be(std::string& b, std::size_t at, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) b[at + i] = char((v >> (24 - 8 * i)) & 0xff);
}

// PNG's CRC-32 (ISO 3309), so a patched IHDR still passes libpng's check.
inline std::uint32_t crc32(const std::string& bytes) {
    std::uint32_t c = 0xffffffffu;
    for (unsigned char ch : bytes) {
        c ^= ch;
        for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return c ^ 0xffffffffu;
}

// A valid 8x8 EXR whose dataWindow is rewritten to claim width x height.
inline std::string exr_claiming(const std::filesystem::path& dir, std::uint32_t width, std::uint32_t height) {
    compdisp::write_exr(dir / "small.exr", smooth_scene_image(8, 8), ExrPixelType::half);
    std::string b = read_bytes(dir / "small.exr");
    const std::string key("dataWindow\0box2i\0", 17);
    const auto at = b.find(key);
    EXPECT_NE(at, std::string::npos);
    const std::size_t box = at + key.size() + 4;  // after the attribute's size field
    put_u32_le(b, box + 8, width - 1);            // xMax (xMin = 0)
    put_u32_le(b, box + 12, height - 1);          // yMax (yMin = 0)
    return b;
}

// A valid 8x8 PNG whose IHDR claims width x height, with its CRC recomputed.
inline std::string png_claiming(const std::filesystem::path& dir, std::uint32_t width, std::uint32_t height) {
    compdisp::write_png(dir / "small.png", smooth_scene_image(8, 8), 8);
    std::string b = read_bytes(dir / "small.png");
    // signature (8), IHDR length (4), "IHDR" (4), width, height, 5 more bytes, CRC.
    put_u32_be(b, 16, width);
    put_u32_be(b, 20, height);
    put_u32_be(b, 29, crc32(b.substr(12, 17)));
    return b;
}

inline void put_u16_le(std::string& b, std::uint16_t v) {
    b += char(v & 0xff);
    b += char(v >> 8);
}
inline void append_u32_le(std::string& b, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) b += char((v >> (8 * i)) & 0xff);
}

// A grey 8-bit baseline TIFF (one strip of 64 bytes) whose tags claim width x height.
inline std::string tiff_claiming(std::uint32_t width, std::uint32_t height) {
    std::string b = "II*";
    b += '\0';
    append_u32_le(b, 8);  // the IFD follows the header
    const std::uint32_t strip = 8 + 2 + 9 * 12 + 4;
    const std::uint16_t tags[9][2] = {{256, 4}, {257, 4}, {258, 3}, {259, 3}, {262, 3},
                                      {273, 4}, {277, 3}, {278, 4}, {279, 4}};
    const std::uint32_t values[9] = {width, height, 8, 1, 1, strip, 1, height, 64};
    put_u16_le(b, 9);
    for (int i = 0; i < 9; ++i) {
        put_u16_le(b, tags[i][0]);
        put_u16_le(b, tags[i][1]);  // 3: SHORT, 4: LONG (left-justified in the value field)
        append_u32_le(b, 1);
        append_u32_le(b, values[i]);
    }
    append_u32_le(b, 0);  // no next IFD
    return b + std::string(64, '\x40');
}

}  // namespace compdisp::test_util
