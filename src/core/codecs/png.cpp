#include "core/codecs/png.h"

#include <png.h>

#include <algorithm>
#include <csetjmp>
#include <cstring>
#include <stdexcept>
#include <vector>

namespace compdisp::codecs {

namespace {

// libpng reports errors through a callback that must not return: it jumps
// back to the setjmp of the call that failed, with the message kept here.
struct PngState {
    std::string error;
    const std::string* bytes = nullptr;
    std::size_t at = 0;
    std::string* out = nullptr;
};

void on_error(png_structp png, png_const_charp msg) {
    static_cast<PngState*>(png_get_error_ptr(png))->error = msg ? msg : "libpng error";
    png_longjmp(png, 1);
}
void on_warning(png_structp, png_const_charp) {}  // warnings (e.g. a bad CRC in an ancillary chunk) are not errors

void read_bytes(png_structp png, png_bytep data, png_size_t n) {
    auto* s = static_cast<PngState*>(png_get_io_ptr(png));
    if (s->at + n > s->bytes->size()) png_error(png, "file is truncated");
    std::memcpy(data, s->bytes->data() + s->at, n);
    s->at += n;
}

void write_bytes(png_structp png, png_bytep data, png_size_t n) {
    static_cast<PngState*>(png_get_io_ptr(png))->out->append(reinterpret_cast<const char*>(data), n);
}
void flush_nothing(png_structp) {}

// The chunks' claimed lengths against the bytes that follow them, before
// libpng sees the file: libpng 1.6 allocates and clears a text chunk's whole
// claimed length first (a tEXt chunk claiming 738 MB in a 217-byte file cost
// 2.8 s, 25 s under ASan; found by fuzz_image). Returns "" or the damage.
std::string chunk_damage(const std::string& b) {
    std::size_t at = 8;  // the signature
    while (at + 8 <= b.size()) {
        const auto byte = [&](std::size_t i) { return std::uint32_t(static_cast<unsigned char>(b[i])); };
        const std::uint32_t length = byte(at) << 24 | byte(at + 1) << 16 | byte(at + 2) << 8 | byte(at + 3);
        const std::string type = b.substr(at + 4, 4);
        const std::size_t left = b.size() - (at + 8);
        if (std::uint64_t(length) + 4 > left)  // data and CRC
            return "damaged PNG: chunk \"" + type + "\" claims " + std::to_string(length) + " bytes, " +
                   std::to_string(left < 4 ? 0 : left - 4) + " follow";
        if (type == "IEND") break;
        at += 12 + std::size_t(length);
    }
    return {};
}

class PngReader final : public Reader {
public:
    PngReader(std::string bytes, std::string& error) : bytes_(std::move(bytes)) {
        state_.bytes = &bytes_;
        png_ = png_create_read_struct(PNG_LIBPNG_VER_STRING, &state_, on_error, on_warning);
        if (png_) info_ = png_create_info_struct(png_);
        if (!png_ || !info_) {
            error = "out of memory";
            return;
        }
        if (setjmp(png_jmpbuf(png_))) {
            error = state_.error;
            return;
        }
        png_set_read_fn(png_, &state_, read_bytes);
        if (const std::string damage = chunk_damage(bytes_); !damage.empty()) {
            error = damage;
            return;
        }
        png_read_info(png_, info_);
        int depth = 0, colour = 0;
        png_uint_32 w = 0, h = 0;
        png_get_IHDR(png_, info_, &w, &h, &depth, &colour, nullptr, nullptr, nullptr);
        const int stored_depth = depth;
        if (colour == PNG_COLOR_TYPE_PALETTE) {
            png_set_palette_to_rgb(png_);
            depth = 8;
        }
        if (png_get_valid(png_, info_, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png_);
        if (colour == PNG_COLOR_TYPE_GRAY && depth < 8) {
            png_set_expand_gray_1_2_4_to_8(png_);
            depth = 8;
        }
        if (depth == 16) png_set_swap(png_);  // PNG is big-endian
        png_set_interlace_handling(png_);
        png_read_update_info(png_, info_);
        header_.format = "png";
        header_.width = int(w);
        header_.height = int(h);
        header_.channels = int(png_get_channels(png_, info_));
        header_.container_bits = depth;
        header_.sample_type = depth == 16 ? "uint16" : "uint8";
        header_.significant_bits = significant_bits(colour == PNG_COLOR_TYPE_PALETTE ? 8 : stored_depth);
        header_.channel_names = default_channel_names(header_.channels);
        ok_ = true;
    }
    ~PngReader() override { png_destroy_read_struct(&png_, &info_, nullptr); }
    bool ok() const { return ok_; }

    std::string read(Sample sample, void* out) override {
        const std::size_t w = std::size_t(header_.width), h = std::size_t(header_.height);
        const std::size_t values_per_row = w * std::size_t(header_.channels);
        const bool wide = header_.container_bits == 16;
        std::vector<std::uint8_t> raw(values_per_row * h * (wide ? 2 : 1));
        std::vector<png_bytep> rows(h);
        for (std::size_t y = 0; y < h; ++y) rows[y] = raw.data() + y * values_per_row * (wide ? 2 : 1);
        if (setjmp(png_jmpbuf(png_))) return state_.error;
        png_read_image(png_, rows.data());
        const std::size_t n = values_per_row * h;
        auto value = [&](std::size_t i) -> std::uint32_t {
            if (!wide) return raw[i];
            std::uint16_t v;
            std::memcpy(&v, raw.data() + 2 * i, 2);
            return v;
        };
        const double max = wide ? 65535.0 : 255.0;
        switch (sample) {
            case Sample::f32: {
                float* o = static_cast<float*>(out);
                for (std::size_t i = 0; i < n; ++i) o[i] = float(double(value(i)) / max);
                break;
            }
            case Sample::u16: {
                auto* o = static_cast<std::uint16_t*>(out);
                // An 8-bit file as 16 bits: v * 257, as OpenImageIO converts.
                for (std::size_t i = 0; i < n; ++i) o[i] = std::uint16_t(wide ? value(i) : value(i) * 257u);
                break;
            }
            case Sample::u8: {
                auto* o = static_cast<std::uint8_t*>(out);
                for (std::size_t i = 0; i < n; ++i)
                    o[i] = std::uint8_t(wide ? (value(i) * 255u + 32767u) / 65535u : value(i));
                break;
            }
        }
        return {};
    }

private:
    // compdisp's own record wins, then sBIT (the largest of the channels'), else the depth.
    int significant_bits(int stored_depth) {
        int bits = stored_depth;
        png_color_8p sig = nullptr;
        if (png_get_sBIT(png_, info_, &sig) && sig) {
            const int b = std::max({int(sig->red), int(sig->green), int(sig->blue), int(sig->gray)});
            if (b >= 1 && b <= header_.container_bits) bits = b;
        }
        png_textp text = nullptr;
        int count = 0;
        png_get_text(png_, info_, &text, &count);
        for (int i = 0; i < count; ++i)
            if (text[i].key && std::strcmp(text[i].key, kBitsKey) == 0 && text[i].text) {
                const int b = std::atoi(text[i].text);
                if (b >= 1 && b <= header_.container_bits) bits = b;
            }
        return bits;
    }

    std::string bytes_;
    PngState state_;
    png_structp png_ = nullptr;
    png_infop info_ = nullptr;
    bool ok_ = false;
};

}  // namespace

std::unique_ptr<Reader> open_png(std::string bytes, std::string& error) {
    auto r = std::make_unique<PngReader>(std::move(bytes), error);
    if (!r->ok()) return nullptr;
    return r;
}

std::string encode_png(const std::uint16_t* samples, int width, int height, int channels, bool wide, int significant_bits) {
    std::string out;
    PngState state;
    state.out = &out;
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &state, on_error, on_warning);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!png || !info) {
        png_destroy_write_struct(&png, &info);
        throw std::bad_alloc();
    }
    const std::size_t values_per_row = std::size_t(width) * std::size_t(channels);
    std::vector<std::uint8_t> row(values_per_row * (wide ? 2 : 1));
    std::string bits_text = std::to_string(significant_bits);  // before setjmp: a longjmp must skip no destructor
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        throw std::runtime_error("PNG encoding failed: " + state.error);
    }
    png_set_write_fn(png, &state, write_bytes, flush_nothing);
    const int colour = channels == 1 ? PNG_COLOR_TYPE_GRAY : channels == 3 ? PNG_COLOR_TYPE_RGB
                                                          : channels == 4 ? PNG_COLOR_TYPE_RGBA
                                                                          : PNG_COLOR_TYPE_GRAY_ALPHA;
    png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), wide ? 16 : 8, colour, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    // No per-row filter search: on tone-mapped 1080p codes it writes 3.4x
    // faster than libpng's adaptive default and the file is smaller
    // (docs/performance.md, "Production path").
    png_set_filter(png, 0, PNG_FILTER_NONE);
    // zlib level 2 (libpng's default is 6): on the same 1080p codes 2.9x
    // faster (28 vs 81 ms) for a file 1.6x larger (0.52 vs 0.32 MB of 6.2 MB
    // raw). Drive signals are written per frame and per sub-frame, where the
    // write is the bottleneck; their size hardly matters (docs/performance.md).
    png_set_compression_level(png, 2);
    const int container = wide ? 16 : 8;
    png_text text{};
    if (significant_bits < container) {
        png_color_8 sig{};
        sig.red = sig.green = sig.blue = sig.gray = sig.alpha = png_byte(significant_bits);
        png_set_sBIT(png, info, &sig);
        text.compression = PNG_TEXT_COMPRESSION_NONE;
        text.key = const_cast<char*>(kBitsKey);
        text.text = bits_text.data();
        png_set_text(png, info, &text, 1);
    }
    png_write_info(png, info);
    for (int y = 0; y < height; ++y) {
        const std::uint16_t* s = samples + std::size_t(y) * values_per_row;
        if (wide)
            for (std::size_t i = 0; i < values_per_row; ++i) {  // big-endian samples
                row[2 * i] = std::uint8_t(s[i] >> 8);
                row[2 * i + 1] = std::uint8_t(s[i] & 0xff);
            }
        else
            for (std::size_t i = 0; i < values_per_row; ++i) row[i] = std::uint8_t(s[i]);
        png_write_row(png, row.data());
    }
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return out;
}

}  // namespace compdisp::codecs
