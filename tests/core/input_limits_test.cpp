// Sizes that come from files are checked against the limits of core/limits.h
// before anything is allocated for them (docs/hardening.md): image headers that
// claim a huge size (EXR, PNG, TIFF patched after a valid write), text files,
// and the environment variables that move the limits.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <string>

#include "core/image_io.h"
#include "core/limits.h"
#include "core/test_patterns.h"
#include "test_util.h"

using namespace compdisp;
using compdisp::test_util::expect_user_error;
using compdisp::test_util::fresh_temp_dir;
using compdisp::test_util::read_bytes;
using compdisp::test_util::write_bytes;

namespace {

// Sets an environment variable for one test and restores it after.
class ScopedEnv {
public:
    ScopedEnv(const char* name, const char* value) : name_(name) {
        if (const char* old = std::getenv(name)) old_ = old;
        ::setenv(name, value, 1);
    }
    ~ScopedEnv() {
        if (old_.empty()) ::unsetenv(name_);
        else ::setenv(name_, old_.c_str(), 1);
    }

private:
    const char* name_;
    std::string old_;
};

void put_u32_le(std::string& b, std::size_t at, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) b[at + i] = char((v >> (8 * i)) & 0xff);
}
void put_u32_be(std::string& b, std::size_t at, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) b[at + i] = char((v >> (24 - 8 * i)) & 0xff);
}

// PNG's CRC-32 (ISO 3309), so a patched IHDR still passes libpng's check.
std::uint32_t crc32(const std::string& bytes) {
    std::uint32_t c = 0xffffffffu;
    for (unsigned char ch : bytes) {
        c ^= ch;
        for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return c ^ 0xffffffffu;
}

// A valid 8x8 EXR whose dataWindow is rewritten to claim width x height.
std::string exr_claiming(const std::filesystem::path& dir, std::uint32_t width, std::uint32_t height) {
    write_exr(dir / "small.exr", smooth_scene_image(8, 8), ExrPixelType::half);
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
std::string png_claiming(const std::filesystem::path& dir, std::uint32_t width, std::uint32_t height) {
    write_png(dir / "small.png", smooth_scene_image(8, 8), 8);
    std::string b = read_bytes(dir / "small.png");
    // signature (8), IHDR length (4), "IHDR" (4), width, height, 5 more bytes, CRC.
    put_u32_be(b, 16, width);
    put_u32_be(b, 20, height);
    put_u32_be(b, 29, crc32(b.substr(12, 17)));
    return b;
}

void put_u16_le(std::string& b, std::uint16_t v) {
    b += char(v & 0xff);
    b += char(v >> 8);
}
void append_u32_le(std::string& b, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) b += char((v >> (8 * i)) & 0xff);
}

// A grey 8-bit baseline TIFF (one strip of 64 bytes) whose tags claim width x height.
std::string tiff_claiming(std::uint32_t width, std::uint32_t height) {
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

// The one-line message of an image over the limit: file, size, the variable.
void expect_size_message(const UserError& e, const std::string& file, const std::string& size) {
    const std::string what = e.what();
    EXPECT_NE(what.find(file), std::string::npos) << what;
    EXPECT_NE(what.find(size), std::string::npos) << what;
    EXPECT_NE(what.find("size over the limit"), std::string::npos) << what;
    EXPECT_NE(what.find("COMPDISP_MAX_IMAGE_VALUES"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
}

}  // namespace

TEST(InputLimits, DefaultsAndEnvironmentOverride) {
    EXPECT_EQ(input_limit(Limit::image_values), 8192ull * 8192 * 4);
    EXPECT_EQ(limit_variable(Limit::lut_entries), "COMPDISP_MAX_LUT_ENTRIES");
    {
        ScopedEnv env("COMPDISP_MAX_LIGHTFIELD_VIEWS", "9");
        EXPECT_EQ(input_limit(Limit::lightfield_views), 9u);
        EXPECT_NO_THROW(require_within_limit(Limit::lightfield_views, 9, "f", "views"));
        const UserError e = expect_user_error([] { require_within_limit(Limit::lightfield_views, 10, "f", "views"); });
        EXPECT_NE(std::string(e.what()).find("found: 10 views"), std::string::npos) << e.what();
    }
    ScopedEnv bad("COMPDISP_MAX_LIGHTFIELD_VIEWS", "lots");
    const UserError e = expect_user_error([] { (void)input_limit(Limit::lightfield_views); });
    EXPECT_NE(std::string(e.what()).find("COMPDISP_MAX_LIGHTFIELD_VIEWS"), std::string::npos);
}

TEST(InputLimits, ExrHeaderClaimingAHugeSizeIsRefusedBeforeAllocation) {
    const auto dir = fresh_temp_dir();
    // 65536 x 1048576 x 3 half: 384 GiB as float; OpenEXR alone would allocate
    // its chunk table (65536 chunks of 16 lines) before OpenImageIO returns.
    write_bytes(dir / "huge.exr", exr_claiming(dir, 65536, 1u << 20));
    const UserError e = expect_user_error([&] { (void)read_image(dir / "huge.exr"); });
    expect_size_message(e, "huge.exr", "65536x1048576x3");
    expect_user_error([&] { (void)probe_image(dir / "huge.exr"); });
}

TEST(InputLimits, PngAndTiffHeadersClaimingAHugeSizeAreRefused) {
    const auto dir = fresh_temp_dir();
    write_bytes(dir / "huge.png", png_claiming(dir, 100000, 100000));
    expect_size_message(expect_user_error([&] { (void)read_image(dir / "huge.png"); }), "huge.png", "100000x100000x3");
    expect_size_message(expect_user_error([&] { (void)read_codes(dir / "huge.png"); }), "huge.png", "100000x100000x3");
    write_bytes(dir / "small.tif", tiff_claiming(8, 8));
    EXPECT_EQ(read_image(dir / "small.tif").width(), 8);  // the hand-made TIFF is valid at its true size
    write_bytes(dir / "huge.tif", tiff_claiming(100000, 100000));
    expect_size_message(expect_user_error([&] { (void)read_image(dir / "huge.tif"); }), "huge.tif", "100000x100000x1");
}

TEST(InputLimits, ImagesWithinALoweredLimitStillRead) {
    const auto dir = fresh_temp_dir();
    write_png(dir / "a.png", smooth_scene_image(16, 16), 8);
    ScopedEnv env("COMPDISP_MAX_IMAGE_VALUES", "768");  // 16 x 16 x 3 exactly
    EXPECT_EQ(read_image(dir / "a.png").width(), 16);
    ScopedEnv lower("COMPDISP_MAX_IMAGE_VALUES", "767");
    expect_size_message(expect_user_error([&] { (void)read_image(dir / "a.png"); }), "a.png", "16x16x3");
}

TEST(InputLimits, TextFilesOverTheLimitAreRefusedWithoutReadingThemWhole) {
    const auto dir = fresh_temp_dir();
    write_bytes(dir / "big.json", std::string(2000, ' ') + "{}");
    ScopedEnv env("COMPDISP_MAX_TEXT_BYTES", "1000");
    const UserError e = expect_user_error([&] { (void)read_text_file(dir / "big.json"); });
    EXPECT_NE(std::string(e.what()).find("big.json: file size: size over the limit"), std::string::npos) << e.what();
    // A device reports no size: the read stops one byte past the limit.
    const UserError z = expect_user_error([&] { (void)read_text_file("/dev/zero"); });
    EXPECT_NE(std::string(z.what()).find("found: 1001 bytes"), std::string::npos) << z.what();
}
