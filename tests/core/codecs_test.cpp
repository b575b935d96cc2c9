// The direct PNG and OpenEXR codecs (core/codecs/) against OpenImageIO, the
// reference they replace on the hot path: files that OpenImageIO (or libpng,
// for what OpenImageIO cannot write) makes are read by both and must give the
// same header and the same values; files the codecs write must read back
// through OpenImageIO with the same values and metadata. And the formats that
// stay with OpenImageIO go through its module.
#include <gtest/gtest.h>

#include <Imath/half.h>
#include <OpenImageIO/imageio.h>
#include <fmt/format.h>
#include <png.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "core/codecs/reader.h"
#include "core/error.h"
#include "core/image_io.h"
#include "test_util.h"

namespace compdisp {
namespace {

namespace fs = std::filesystem;
namespace OIIO = OIIO_NAMESPACE;
using test_util::fresh_temp_dir;

std::vector<float> ramp_values(std::size_t n, float scale) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.0f, scale);
    std::vector<float> v(n);
    for (auto& x : v) x = u(rng);
    return v;
}

// Writes `values` (float, interleaved) with OpenImageIO as `spec` says.
void oiio_write(const fs::path& file, OIIO::ImageSpec spec, const std::vector<float>& values) {
    auto out = OIIO::ImageOutput::create(file.string());
    ASSERT_TRUE(out) << OIIO::geterror();
    ASSERT_TRUE(out->open(file.string(), spec)) << out->geterror();
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, values.data())) << out->geterror();
    ASSERT_TRUE(out->close());
}

struct OiioRead {
    OIIO::ImageSpec spec;
    std::vector<float> values;
};
OiioRead oiio_read(const fs::path& file) {
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(file.string(), &config);
    EXPECT_TRUE(in) << OIIO::geterror();
    OiioRead r;
    if (!in) return r;
    r.spec = in->spec();
    r.values.resize(r.spec.image_pixels() * std::size_t(r.spec.nchannels));
    EXPECT_TRUE(in->read_image(0, 0, 0, r.spec.nchannels, OIIO::TypeDesc::FLOAT, r.values.data())) << in->geterror();
    return r;
}

// The codec and OpenImageIO agree on the header and on every value.
void expect_same_as_oiio(const fs::path& file, const std::string& format) {
    SCOPED_TRACE(file.filename().string());
    const OiioRead ref = oiio_read(file);
    auto reader = codecs::open_reader(file);
    const codecs::Header& h = reader->header();
    EXPECT_EQ(h.format, format);
    EXPECT_EQ(h.width, ref.spec.width);
    EXPECT_EQ(h.height, ref.spec.height);
    EXPECT_EQ(h.channels, ref.spec.nchannels);
    EXPECT_EQ(h.sample_type, std::string(ref.spec.format.c_str()));
    std::vector<float> ours(ref.values.size());
    ASSERT_EQ(reader->read(codecs::Sample::f32, ours.data()), "");
    for (std::size_t i = 0; i < ours.size(); ++i)
        ASSERT_NEAR(ours[i], ref.values[i], 1e-7f * std::max(1.0f, std::abs(ref.values[i]))) << "value " << i;
}

TEST(Codecs, ExrReadsAsOpenImageIOForEveryLayout) {
    const auto dir = fresh_temp_dir();
    const int w = 37, h = 23;  // not a multiple of ZIP's 16 scanlines or the 16-pixel tiles
    int n = 0;
    for (const char* type : {"half", "float"})
        for (const int channels : {1, 3, 4})
            for (const char* compression : {"none", "zip", "piz", "rle"})
                for (const bool tiled : {false, true}) {
                    OIIO::ImageSpec spec(w, h, channels, OIIO::TypeDesc(type));
                    if (channels == 1) spec.channelnames = {"Y"};
                    spec.attribute("compression", compression);
                    if (tiled) spec.tile_width = spec.tile_height = 16;
                    const fs::path f = dir / fmt::format("e{}.exr", n++);
                    oiio_write(f, spec, ramp_values(std::size_t(w) * h * channels, 3000.0f));
                    expect_same_as_oiio(f, "openexr");
                }
    // Luminance/chroma channels are refused, not read as RGB.
    OIIO::ImageSpec yc(8, 8, 3, OIIO::TypeDesc::HALF);
    yc.channelnames = {"Y", "RY", "BY"};
    oiio_write(dir / "yc.exr", yc, std::vector<float>(8 * 8 * 3, 0.5f));
    EXPECT_THROW(codecs::open_reader(dir / "yc.exr"), UserError);
    // A data window that does not start at the origin; channels stored out of order.
    OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::HALF);
    spec.x = 5;
    spec.y = -3;
    oiio_write(dir / "window.exr", spec, ramp_values(std::size_t(w) * h * 3, 1.0f));
    expect_same_as_oiio(dir / "window.exr", "openexr");
    fs::remove_all(dir);
}

// A PNG that OpenImageIO cannot write: a palette with transparency, 1-bit grey.
void write_png_raw(const fs::path& file, int w, int h, int depth, int colour, const std::vector<std::uint8_t>& rows,
                   bool palette_alpha) {
    FILE* fp = std::fopen(file.c_str(), "wb");
    ASSERT_TRUE(fp);
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png_create_info_struct(png);
    png_init_io(png, fp);
    png_set_IHDR(png, info, png_uint_32(w), png_uint_32(h), depth, colour, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    if (colour == PNG_COLOR_TYPE_PALETTE) {
        png_color pal[4] = {{0, 0, 0}, {255, 0, 0}, {0, 128, 255}, {250, 250, 250}};
        png_set_PLTE(png, info, pal, 4);
        if (palette_alpha) {
            png_byte alpha[4] = {255, 128, 0, 255};
            png_set_tRNS(png, info, alpha, 4, nullptr);
        }
    }
    png_write_info(png, info);
    const std::size_t stride = rows.size() / std::size_t(h);
    for (int y = 0; y < h; ++y) png_write_row(png, const_cast<std::uint8_t*>(rows.data() + std::size_t(y) * stride));
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    std::fclose(fp);
}

TEST(Codecs, PngReadsAsOpenImageIO) {
    const auto dir = fresh_temp_dir();
    const int w = 19, h = 11;
    int n = 0;
    for (const char* type : {"uint8", "uint16"})
        for (const int channels : {1, 3, 4}) {
            OIIO::ImageSpec spec(w, h, channels, OIIO::TypeDesc(type));
            const fs::path f = dir / fmt::format("p{}.png", n++);
            oiio_write(f, spec, ramp_values(std::size_t(w) * h * channels, 1.0f));
            expect_same_as_oiio(f, "png");
        }
    // Interlaced (Adam7).
    OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::UINT8);
    spec.attribute("png:interlace", 1);
    oiio_write(dir / "interlaced.png", spec, ramp_values(std::size_t(w) * h * 3, 1.0f));
    expect_same_as_oiio(dir / "interlaced.png", "png");
    // Palettes (with and without transparency) and 1-bit grey, as libpng writes them.
    std::vector<std::uint8_t> pal(std::size_t(w) * h);
    for (std::size_t i = 0; i < pal.size(); ++i) pal[i] = std::uint8_t(i % 4);
    write_png_raw(dir / "palette.png", w, h, 8, PNG_COLOR_TYPE_PALETTE, pal, false);
    expect_same_as_oiio(dir / "palette.png", "png");
    write_png_raw(dir / "palette_alpha.png", w, h, 8, PNG_COLOR_TYPE_PALETTE, pal, true);
    expect_same_as_oiio(dir / "palette_alpha.png", "png");
    const int stride = (w + 7) / 8;
    std::vector<std::uint8_t> bits(std::size_t(stride) * h);
    for (std::size_t i = 0; i < bits.size(); ++i) bits[i] = std::uint8_t(0x5a ^ i);
    write_png_raw(dir / "grey1.png", w, h, 1, PNG_COLOR_TYPE_GRAY, bits, false);
    expect_same_as_oiio(dir / "grey1.png", "png");
    fs::remove_all(dir);
}

// A chunk that claims more bytes than the file holds is refused before libpng
// allocates it (fuzz/open/image-png-slow-25s.bin, the fuzzer's finding).
TEST(Codecs, PngChunkLongerThanTheFileIsRefusedAtOnce) {
    const auto dir = fresh_temp_dir();
    CodeImage codes(4, 3, 3, 8);
    std::string png = encode_png_bytes(codes);
    // A tEXt chunk claiming 0x2c000085 bytes before IEND.
    const std::string bad("\x2c\x00\x00\x85tEXtSoftware\0x", 18);
    png.insert(png.size() - 12, bad);
    test_util::write_bytes(dir / "bad.png", png);
    try {
        (void)read_image(dir / "bad.png");
        FAIL() << "read a damaged PNG";
    } catch (const UserError& e) {
        EXPECT_NE(std::string(e.what()).find("chunk \"tEXt\" claims 738197637 bytes"), std::string::npos) << e.what();
    }
    fs::remove_all(dir);
}

// What write_png and write_exr write reads back through OpenImageIO unchanged,
// with the significant bits and the luminance scale.
TEST(Codecs, WrittenFilesReadBackThroughOpenImageIO) {
    const auto dir = fresh_temp_dir();
    for (const int bits : {6, 8, 10, 16})
        for (const int channels : {1, 3, 4}) {
            CodeImage codes(13, 7, channels, bits);
            for (std::size_t i = 0; i < codes.value_count(); ++i) codes.data()[i] = std::uint16_t((i * 37) % (codes.max_code() + 1));
            const fs::path f = dir / fmt::format("c{}_{}.png", bits, channels);
            write_png(f, codes);
            OIIO::ImageSpec config;
            config.attribute("oiio:UnassociatedAlpha", 1);
            auto in = OIIO::ImageInput::open(f.string(), &config);
            ASSERT_TRUE(in);
            const OIIO::ImageSpec& spec = in->spec();
            EXPECT_EQ(spec.nchannels, channels);
            EXPECT_EQ(spec.format, bits > 8 ? OIIO::TypeDesc::UINT16 : OIIO::TypeDesc::UINT8);
            if (bits != 8 && bits != 16) {
                EXPECT_EQ(spec.get_string_attribute("compdisp:significant_bits"), std::to_string(bits));
            }
            std::vector<std::uint16_t> v(codes.value_count());
            ASSERT_TRUE(in->read_image(0, 0, 0, channels, OIIO::TypeDesc::UINT16, v.data()));
            const int container = bits > 8 ? 16 : 8;
            for (std::size_t i = 0; i < v.size(); ++i) {
                const std::uint32_t stored = container == 16 ? v[i] : v[i] / 257u;
                ASSERT_EQ(stored >> (container - bits), codes.data()[i]) << f << " value " << i;
            }
            EXPECT_EQ(read_codes(f), codes) << f;  // and our own reader
        }
    for (const ExrPixelType type : {ExrPixelType::half, ExrPixelType::float32})
        for (const int channels : {1, 3, 4}) {
            Image img(21, 9, channels, 0.0f, Encoding::linear);
            const auto v = ramp_values(img.value_count(), 4000.0f);
            std::copy(v.begin(), v.end(), img.data());
            img.set_nits_per_unit(1.0);
            const fs::path f = dir / fmt::format("x{}_{}.exr", int(type), channels);
            write_exr(f, img, type);
            const OiioRead ref = oiio_read(f);
            EXPECT_EQ(ref.spec.format, type == ExrPixelType::half ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT);
            EXPECT_EQ(ref.spec.get_string_attribute("compression"), "zip");
            EXPECT_FLOAT_EQ(ref.spec.get_float_attribute("whiteLuminance"), 1.0f);
            if (channels == 1) {
                EXPECT_EQ(ref.spec.channelnames[0], "Y");
            }
            for (std::size_t i = 0; i < v.size(); ++i) {
                const float expect = type == ExrPixelType::half ? float(Imath::half(v[i])) : v[i];
                ASSERT_EQ(ref.values[i], expect) << f << " value " << i;
            }
        }
    fs::remove_all(dir);
}

// Layers as Blender and Nuke write them: every channel by name, in
// OpenImageIO's order, and back through write_channels.
TEST(Codecs, ChannelsByNameInOpenImageIOsOrder) {
    const auto dir = fresh_temp_dir();
    const std::vector<std::string> blender = {"ViewLayer.Combined.R", "ViewLayer.Combined.G", "ViewLayer.Combined.B",
                                              "ViewLayer.Combined.A", "ViewLayer.Depth.Z",    "ViewLayer.Vector.X",
                                              "ViewLayer.Vector.Y",   "ViewLayer.Vector.Z",   "ViewLayer.Vector.W"};
    const std::vector<std::string> nuke = {"R", "G", "B", "depth.Z", "motion.u", "motion.v"};
    for (const auto& names : {blender, nuke}) {
        OIIO::ImageSpec spec(11, 6, int(names.size()), OIIO::TypeDesc::FLOAT);
        spec.channelnames = names;
        spec.alpha_channel = -1;
        const fs::path f = dir / fmt::format("layers{}.exr", names.size());
        oiio_write(f, spec, ramp_values(11 * 6 * names.size(), 10.0f));
        const OiioRead ref = oiio_read(f);
        const ChannelImage c = read_channels(f);
        EXPECT_EQ(c.names, ref.spec.channelnames);
        EXPECT_EQ(c.values, ref.values);
        const fs::path copy = dir / fmt::format("again{}.exr", names.size());
        write_channels(copy, c);
        const ChannelImage again = read_channels(copy);
        EXPECT_EQ(again.names, c.names);
        EXPECT_EQ(again.values, c.values);
    }
    fs::remove_all(dir);
}

// TIFF and JPEG stay with OpenImageIO, through its module.
TEST(Codecs, OtherFormatsGoThroughTheOpenImageIOModule) {
    const auto dir = fresh_temp_dir();
    OIIO::ImageSpec spec(17, 9, 3, OIIO::TypeDesc::UINT16);
    oiio_write(dir / "t.tif", spec, ramp_values(17 * 9 * 3, 1.0f));
    expect_same_as_oiio(dir / "t.tif", "tiff");
    ImageFileInfo info;
    const Image img = read_image(dir / "t.tif", &info);
    EXPECT_EQ(info.format, "tiff");
    EXPECT_EQ(info.bits_per_sample, 16);
    EXPECT_EQ(img.width(), 17);
    // A JPEG in memory (an embedded glTF texture), decoded by its extension.
    OIIO::ImageSpec jspec(16, 8, 3, OIIO::TypeDesc::UINT8);
    oiio_write(dir / "t.jpg", jspec, std::vector<float>(16 * 8 * 3, 0.5f));
    std::ifstream f(dir / "t.jpg", std::ios::binary);
    const std::string bytes{std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
    const CodeImage codes = decode_image_bytes(bytes, "embedded.jpg");
    EXPECT_EQ(codes.width(), 16);
    EXPECT_EQ(codes.channels(), 3);
    EXPECT_NEAR(codes.data()[0], 128, 2);  // JPEG is lossy
    EXPECT_THROW(decode_image_bytes("not an image at all", "embedded.jpg"), UserError);
    fs::remove_all(dir);
}

}  // namespace
}  // namespace compdisp
