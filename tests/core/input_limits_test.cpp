// Sizes that come from files are checked against the limits of core/limits.h
// before anything is allocated for them (docs/hardening.md): image headers that
// claim a huge size (EXR, PNG, TIFF patched after a valid write), text files,
// and the environment variables that move the limits.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <string>

#include "core/image_io.h"
#include "core/lightfield.h"
#include "core/limits.h"
#include "core/test_patterns.h"
#include "crafted_files.h"
#include "test_util.h"

using namespace compdisp;
using compdisp::test_util::expect_user_error;
using compdisp::test_util::fresh_temp_dir;
using compdisp::test_util::read_bytes;
using compdisp::test_util::write_bytes;
using namespace compdisp::test_util;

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

// Found by fuzz_image: an attribute claiming 2 GiB made OpenEXR allocate and
// zero that much before it noticed the 700-byte file ends (15 s per file).
TEST(InputLimits, ExrAttributeLongerThanTheFileIsRefusedBeforeOpenExrReadsIt) {
    const auto dir = fresh_temp_dir();
    write_exr(dir / "small.exr", smooth_scene_image(8, 8), ExrPixelType::half);
    std::string b = read_bytes(dir / "small.exr");
    const std::string key("compression\0compression\0", 24);
    const auto at = b.find(key);
    ASSERT_NE(at, std::string::npos);
    put_u32_le(b, at + key.size(), 0x7fffffffu);
    write_bytes(dir / "long_attribute.exr", b);
    const UserError e = expect_user_error([&] { (void)read_image(dir / "long_attribute.exr"); });
    EXPECT_NE(std::string(e.what()).find("long_attribute.exr: header attribute \"compression\": damaged OpenEXR header"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("found: 2147483647 bytes"), std::string::npos) << e.what();
}

// Found by fuzz_image (a timeout: 8 s under ASan for 211 bytes): the channel
// list's declared size is shorter than its content. OpenEXR reads a chlist by
// its content, so it went on at a different byte than the size says and read
// an "attribute" claiming 996 MB, which it allocated before reading. The
// header check follows OpenEXR's reading and refuses that size.
TEST(InputLimits, ExrChannelListIsFollowedAsOpenExrReadsIt) {
    const auto dir = fresh_temp_dir();
    const std::string hex =
        "762f310102000000457869663a496d61676548692e392c302e382c302e37203478332033202d642068616c66202d6f20"
        "2f746d702f746d702e5339324b4a6b4e7974412f612e6578726361704461746500737472696e67001300000032303236"
        "3a31323a32322030373a30383a32386368616e6e656c730063686c697374003700000042000180000000000000010000"
        "00010000004700010000000000000000000000000000000027000000785e3bdbd0d024d9000152501ac6f601625f206e"
        "04e23a20ae01e22e24362071180600e15c22bc";
    std::string b;
    for (std::size_t i = 0; i + 1 < hex.size(); i += 2) b.push_back(char(std::stoi(hex.substr(i, 2), nullptr, 16)));
    ASSERT_EQ(b.size(), 211u);
    write_bytes(dir / "chlist.exr", b);
    const UserError e = expect_user_error([&] { (void)read_image(dir / "chlist.exr"); });
    EXPECT_NE(std::string(e.what()).find("chlist.exr: header attribute \"'\": damaged OpenEXR header"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("found: 996046848 bytes"), std::string::npos) << e.what();
    // A well-formed file's channel list still reads (and is counted).
    write_exr(dir / "small.exr", smooth_scene_image(8, 8), ExrPixelType::half);
    EXPECT_EQ(probe_image(dir / "small.exr").channels, 3);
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

TEST(InputLimits, ViewNamesWithNumbersBeyondIntAreNoViewNames) {
    // Found by fuzz_lightfield_manifest's view-name check: std::stoi threw
    // std::out_of_range out of the loader (an internal error, not a message).
    EXPECT_FALSE(parse_view_name("view_99999999999_0.png"));
    EXPECT_FALSE(parse_view_name("view_0_2147483648.png"));
    EXPECT_EQ(parse_view_name("view_2147483647_3.png"), std::make_pair(2147483647, 3));
}

TEST(InputLimits, LightFieldGridsOverTheViewLimitAreRefusedBeforeLoading) {
    const auto dir = fresh_temp_dir();
    std::filesystem::create_directories(dir / "views");
    write_png(dir / "views" / "view_0_0.png", smooth_scene_image(4, 4), 8);
    write_png(dir / "views" / "view_5000_5000.png", smooth_scene_image(4, 4), 8);
    const UserError e = expect_user_error([&] { (void)load_lightfield_folder(dir / "views"); });
    EXPECT_NE(std::string(e.what()).find("views 5001x5001 (from the file names): size over the limit"), std::string::npos)
        << e.what();
    // A name with INT_MAX: the grid size is computed in 64 bits (no overflow, still the limit's message).
    write_png(dir / "views" / "view_2147483647_0.png", smooth_scene_image(4, 4), 8);
    expect_user_error([&] { (void)load_lightfield_folder(dir / "views"); });

    std::string list;
    for (int i = 0; i < 100 * 100; ++i) list += (i ? ", " : "") + std::string("\"v.png\"");
    write_bytes(dir / "m.json", "{\"rows\": 100, \"cols\": 100, \"views\": [" + list + "]}");
    const UserError m = expect_user_error([&] { (void)load_lightfield_manifest(dir / "m.json"); });
    EXPECT_NE(std::string(m.what()).find("found: 10000 views"), std::string::npos) << m.what();
}
