#include <gtest/gtest.h>

#include <sys/stat.h>

#include <thread>
#include <vector>

#include <cmath>
#include <limits>

#include "core/image_io.h"
#include "core/test_patterns.h"
#include "test_util.h"

using namespace compdisp;
using compdisp::test_util::fresh_temp_dir;

TEST(ImageIo, PngCodesRoundTripAtEveryDepth) {
    const auto dir = fresh_temp_dir();
    for (int bits : {1, 4, 6, 8, 10, 12, 16}) {
        for (int channels : {1, 3, 4}) {
            CodeImage c(37, 5, channels, bits);
            for (std::size_t i = 0; i < c.value_count(); ++i) c.data()[i] = std::uint16_t((i * 7919) % (c.max_code() + 1));
            const auto p = dir / fmt::format("c{}_{}.png", bits, channels);
            write_png(p, c);
            const ImageFileInfo info = probe_image(p);
            EXPECT_EQ(info.format, "png");
            EXPECT_EQ(info.bits_per_sample, bits);
            EXPECT_EQ(read_codes(p), c) << bits << " bits, " << channels << " channels";
        }
    }
}

TEST(ImageIo, LowBitCodesFillTheContainerByReplication) {
    const auto dir = fresh_temp_dir();
    CodeImage c(2, 1, 1, 6);
    c.at(0, 0, 0) = 63;
    c.at(1, 0, 0) = 32;
    write_png(dir / "six.png", c);
    const Image v = read_image(dir / "six.png");  // float view: full scale stays full scale
    EXPECT_FLOAT_EQ(v.at(0, 0, 0), 1.0f);
    EXPECT_NEAR(v.at(1, 0, 0), 130.0f / 255.0f, 1e-6);  // 100000 -> 10000010
    EXPECT_EQ(v.encoding(), Encoding::srgb);
}

TEST(ImageIo, ExrHalfAndFloatRoundTrip) {
    const auto dir = fresh_temp_dir();
    Image img = smooth_scene_image(40, 30);
    for (float& v : img.values()) v *= 4000.0f;  // HDR values
    img.set_nits_per_unit(1.0f);
    write_exr(dir / "f.exr", img, ExrPixelType::float32);
    write_exr(dir / "h.exr", img, ExrPixelType::half);
    ImageFileInfo info;
    const Image f = read_image(dir / "f.exr", &info);
    EXPECT_TRUE(info.is_float);
    EXPECT_EQ(f.encoding(), Encoding::linear);
    const Image h = read_image(dir / "h.exr");
    for (std::size_t i = 0; i < img.value_count(); ++i) {
        EXPECT_EQ(f.data()[i], img.data()[i]);
        EXPECT_NEAR(h.data()[i], img.data()[i], std::abs(img.data()[i]) * 1e-3 + 1e-4);  // half: 11-bit mantissa
    }
}

TEST(ImageIo, ReadsOtherFormatsThroughOpenImageIo) {
    const auto dir = fresh_temp_dir();
    CodeImage c(16, 8, 3, 8);
    for (std::size_t i = 0; i < c.value_count(); ++i) c.data()[i] = std::uint16_t(i % 256);
    write_png(dir / "src.png", c);
    // Convert with OpenImageIO's own tool where available, else skip that format.
    for (const char* ext : {"tif", "jpg", "hdr"}) {
        const auto out = dir / (std::string("conv.") + ext);
        const std::string cmd = fmt::format("oiiotool {} -o {} >/dev/null 2>&1", (dir / "src.png").string(), out.string());
        if (std::system(cmd.c_str()) != 0) GTEST_SKIP() << "oiiotool not available";
        const Image img = read_image(out);
        EXPECT_EQ(img.width(), 16);
        EXPECT_EQ(img.channels(), 3);
    }
}

TEST(ImageIo, MissingCorruptAndTruncatedFilesAreUserErrors) {
    const auto dir = fresh_temp_dir();
    EXPECT_THROW(read_image(dir / "none.png"), UserError);
    compdisp::test_util::write_bytes(dir / "bad.png", "\x89PNG\r\n\x1a\n this is not a png");
    try {
        read_image(dir / "bad.png");
        FAIL();
    } catch (const UserError& e) {
        EXPECT_NE(std::string(e.what()).find("bad.png"), std::string::npos);
    }
    Image img = smooth_scene_image(64, 64);
    write_exr(dir / "full.exr", img, ExrPixelType::float32);
    const std::string bytes = compdisp::test_util::read_bytes(dir / "full.exr");
    compdisp::test_util::write_bytes(dir / "cut.exr", bytes.substr(0, bytes.size() / 2));
    EXPECT_THROW(read_image(dir / "cut.exr"), UserError);
}

TEST(ImageIo, NonFiniteInputIsRefusedUnlessAllowed) {
    const auto dir = fresh_temp_dir();
    Image img(4, 4, 1, 0.5f);
    img.at(1, 2, 0) = std::numeric_limits<float>::quiet_NaN();
    write_exr(dir / "nan.exr", img, ExrPixelType::float32);
    EXPECT_THROW(read_image(dir / "nan.exr"), UserError);
    ReadOptions ok;
    ok.allow_nonfinite = true;
    EXPECT_TRUE(std::isnan(read_image(dir / "nan.exr", nullptr, ok).at(1, 2, 0)));
}

TEST(ImageIo, WritesAreAtomicAndNeverReplaceAnInput) {
    const auto dir = fresh_temp_dir();
    CodeImage c(8, 8, 1, 8);
    write_png(dir / "in.png", c);
    (void)read_image(dir / "in.png");
    EXPECT_THROW(write_png(dir / "in.png", c), UserError);
    EXPECT_THROW(write_png(dir / "missing_dir" / "x.png", c), UserError);
    write_png(dir / "out.png", c);
    // Only the two final files remain: no temporaries.
    int n = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) { (void)e; ++n; }
    EXPECT_EQ(n, 2);
}

TEST(ImageIo, EncodePngBytesDecodesToTheSameCodes) {
    const auto dir = fresh_temp_dir();
    CodeImage c(5, 3, 3, 8);
    for (std::size_t i = 0; i < c.value_count(); ++i) c.data()[i] = std::uint16_t(i * 11 % 256);
    const std::string png = encode_png_bytes(c);
    ASSERT_GT(png.size(), 8u);
    EXPECT_EQ(png.substr(1, 3), "PNG");
    compdisp::test_util::write_bytes(dir / "mem.png", png);
    EXPECT_EQ(read_codes(dir / "mem.png"), c);
}

// Reads silence fd 2 (libpng's duplicate messages) while they run; readers on
// several threads must leave it as it was (before the silencing was counted,
// overlapping readers could leave fd 2 on /dev/null, and every later error
// message vanished).
TEST(ImageIo, ConcurrentReadsLeaveStderrAlone) {
    const auto dir = compdisp::test_util::fresh_temp_dir();
    CodeImage codes(64, 32, 3, 8);
    for (std::size_t i = 0; i < std::size_t(64 * 32 * 3); ++i) codes.data()[i] = std::uint16_t(i % 256);
    write_png(dir / "a.png", codes);
    struct stat before {}, after {};
    ASSERT_EQ(::fstat(2, &before), 0);
    std::vector<std::thread> threads;
    for (int t = 0; t < 4; ++t)
        threads.emplace_back([&] {
            for (int i = 0; i < 50; ++i) (void)read_image(dir / "a.png");
        });
    for (auto& t : threads) t.join();
    ASSERT_EQ(::fstat(2, &after), 0);
    EXPECT_EQ(before.st_dev, after.st_dev);
    EXPECT_EQ(before.st_ino, after.st_ino);
}
