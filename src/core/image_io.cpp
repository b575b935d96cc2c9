#include "core/image_io.h"
#include "core/console.h"
#include "core/interrupt.h"


#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include <atomic>
#include <fstream>
#include <mutex>
#include <set>
#include <string_view>
#include <sstream>

#include "core/codecs/exr.h"
#include "core/codecs/png.h"
#include "core/codecs/reader.h"

#include "core/limits.h"
#include "core/video.h"

namespace compdisp {

namespace fs = std::filesystem;

namespace {

std::mutex g_inputs_mutex;
std::set<std::string> g_inputs;

std::string canonical_key(const fs::path& p) {
    std::error_code ec;
    const fs::path c = fs::weakly_canonical(p, ec);
    return (ec ? fs::absolute(p) : c).string();
}

void refuse_overwriting_input(const fs::path& target) {
    std::lock_guard lock(g_inputs_mutex);
    if (g_inputs.count(canonical_key(target)))
        throw_file_error(target.string(), "refusing to overwrite a file that this run reads as input");
}

void require_writable_parent(const fs::path& target) {
    const fs::path parent = target.parent_path().empty() ? fs::path(".") : target.parent_path();
    std::error_code ec;
    if (!fs::is_directory(parent, ec))
        throw_file_error(target.string(), "cannot write: directory " + parent.string() + " does not exist");
    if (::access(parent.c_str(), W_OK) != 0)
        throw_file_error(target.string(), "cannot write: directory " + parent.string() + " is not writable");
}

// A hidden temporary beside the target, with the target's extension so that
// OpenImageIO picks the same format; renamed into place on success.
fs::path temporary_for(const fs::path& target) {
    static std::atomic<unsigned> counter{0};
    const std::string name = "." + target.stem().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                             std::to_string(counter++) + target.extension().string();
    return target.parent_path() / name;
}

// Writes bytes to `tmp`; a short write or a failed close (a full disk, a file
// size limit) is an error naming `target`, the file the user asked for.
void write_checked(const fs::path& tmp, const std::string& bytes, const fs::path& target) {
    errno = 0;
    std::ofstream f(tmp, std::ios::binary);
    f.write(bytes.data(), std::streamsize(bytes.size()));
    f.close();
    if (!f) throw_file_error(target.string(), std::string("cannot write file: ") + (errno ? std::strerror(errno) : "write failed"));
}

template <class WriteFn>
void write_atomically(const fs::path& target, WriteFn&& write_to) {
    const InterruptCleanup::Write in_flight;  // an interruption waits for the rename
    refuse_overwriting_input(target);
    require_writable_parent(target);
    const fs::path tmp = temporary_for(target);
    try {
        write_to(tmp);
        std::error_code ec;
        fs::rename(tmp, target, ec);
        if (ec) throw_file_error(target.string(), "cannot write: " + ec.message());
    } catch (...) {
        std::error_code ignore;
        fs::remove(tmp, ignore);
        throw;
    }
}

// libpng prints its own copy of every error to stderr before OpenImageIO hands
// the same text back to us; silence fd 2 around reads so that the user sees one
// message (ours). fd 2 is process-wide and reads run on several threads (the
// sequence reader, parallel light-field views), so the silencing is counted:
// the first reader saves and redirects, the last one restores. (Without the
// count, two overlapping readers could leave fd 2 on /dev/null for good.)
// Messages for the user do not go through fd 2 but through console().
class QuietStderr {
public:
    QuietStderr() {
        std::lock_guard lock(mutex());
        if (depth()++ > 0) return;
        (void)console();  // the user's messages keep the real fd 2 (core/console.h)
        std::fflush(stderr);
        saved() = ::dup(2);
        const int null_fd = ::open("/dev/null", O_WRONLY);
        if (saved() >= 0 && null_fd >= 0) ::dup2(null_fd, 2);
        if (null_fd >= 0) ::close(null_fd);
    }
    ~QuietStderr() {
        std::lock_guard lock(mutex());
        if (--depth() > 0) return;
        std::fflush(stderr);
        if (saved() >= 0) {
            ::dup2(saved(), 2);
            ::close(saved());
            saved() = -1;
        }
    }
    QuietStderr(const QuietStderr&) = delete;
    QuietStderr& operator=(const QuietStderr&) = delete;

private:
    static std::mutex& mutex() {
        static std::mutex m;
        return m;
    }
    static int& depth() {
        static int d = 0;
        return d;
    }
    static int& saved() {
        static int fd = -1;
        return fd;
    }
};

// OpenImageIO errors can span lines (one per layer of the library); keep one line.
std::string one_line(std::string text) {
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
    const auto nl = text.find('\n');
    return nl == std::string::npos ? text : text.substr(0, nl);
}

// An OpenEXR header attribute: its name, type and value bytes.
struct ExrAttribute {
    std::string name, type;
    std::string_view value;
};

std::int32_t le_i32(std::string_view b, std::size_t at) {
    std::uint32_t v = 0;
    for (int i = 3; i >= 0; --i) v = v << 8 | static_cast<unsigned char>(b[at + i]);
    return static_cast<std::int32_t>(v);
}

// The attributes of the first header of an OpenEXR file ("name\0type\0" size
// value, up to an empty name) in its first bytes `b`; stops quietly where `b`
// ends (OpenEXR then names any damage). An attribute longer than the whole
// file is refused here: OpenEXR allocates and zeroes the claimed size (up to
// 2 GiB, 15 s under ASan) before it finds the file too short (fuzz_image).
std::vector<ExrAttribute> exr_attributes(std::string_view b, std::uint64_t file_size, const fs::path& path) {
    std::vector<ExrAttribute> out;
    std::size_t at = 8;  // magic, version
    while (at < b.size() && b[at] != '\0') {
        const std::size_t name_end = b.find('\0', at);
        const std::size_t type_end = name_end == b.npos ? b.npos : b.find('\0', name_end + 1);
        if (type_end == b.npos || type_end + 4 >= b.size()) break;
        const std::int32_t size = le_i32(b, type_end + 1);
        const std::size_t value = type_end + 5;
        const std::uint64_t left = file_size - std::min<std::uint64_t>(value, file_size);
        if (size < 0 || std::uint64_t(size) > left)
            throw_user_error(path.string(), fmt::format("header attribute \"{}\"", b.substr(at, name_end - at)),
                             fmt::format("at most the {} bytes left in the file", left), fmt::format("{} bytes", size),
                             "damaged OpenEXR header");
        std::size_t value_end = value + std::size_t(size);
        const std::string type(b.substr(name_end + 1, type_end - name_end - 1));
        if (type == "chlist") {
            // OpenEXR reads a channel list by its content (names, each with 16
            // bytes, up to an empty name) and ignores the size: follow it there.
            std::size_t c = value;
            while (c < b.size() && b[c] != '\0') {
                const std::size_t end = b.find('\0', c);
                if (end == b.npos) return out;
                c = end + 17;
            }
            if (c >= b.size()) return out;
            value_end = c + 1;
        }
        if (value_end > b.size()) break;
        out.push_back({std::string(b.substr(at, name_end - at)), type, b.substr(value, value_end - value)});
        at = value_end;
    }
    return out;
}

// An EXR's claimed size, checked before OpenEXR opens it: OpenEXR allocates
// its table of chunk offsets from the dataWindow while it opens the file, so
// a header claiming 2^31 rows costs gigabytes before OpenEXR returns.
void check_exr_header(const fs::path& path) {
    std::error_code ec;
    const std::uint64_t file_size = fs::file_size(path, ec);
    if (ec) return;  // not a regular file: the codec names the problem
    std::ifstream f(path, std::ios::binary);
    std::string head(1 << 16, '\0');
    f.read(head.data(), std::streamsize(head.size()));
    head.resize(std::size_t(f.gcount()));
    if (head.size() < 8 || le_i32(head, 0) != 20000630) return;  // not OpenEXR: the magic number
    std::int64_t width = 0, height = 0, channels = 0;
    for (const ExrAttribute& a : exr_attributes(head, file_size, path)) {
        if (a.name == "dataWindow" && a.type == "box2i" && a.value.size() == 16) {
            width = std::int64_t(le_i32(a.value, 8)) - le_i32(a.value, 0) + 1;
            height = std::int64_t(le_i32(a.value, 12)) - le_i32(a.value, 4) + 1;
        } else if (a.name == "channels" && a.type == "chlist") {
            // name\0 then 16 bytes per channel, an empty name at the end.
            for (std::size_t at = 0; at < a.value.size() && a.value[at] != '\0'; ++channels) {
                const std::size_t end = a.value.find('\0', at);
                if (end == a.value.npos) break;
                at = end + 17;
            }
        }
    }
    if (width <= 0 || height <= 0) return;  // OpenEXR refuses it with its own message
    const std::uint64_t values = std::uint64_t(width) * std::uint64_t(height) * std::uint64_t(std::max<std::int64_t>(channels, 1));
    require_within_limit(Limit::image_values, values, path.string(), fmt::format("size {}x{}x{}", width, height, channels));
}

std::unique_ptr<codecs::Reader> open_input(const fs::path& path) {
    if (const auto frame = video_frame_ref(path)) return codecs::open_video_frame(*frame);  // "clip.mkv#12" (core/video.h)
    std::error_code ec;
    if (!fs::exists(path, ec)) throw_file_error(path.string(), "no such file");
    if (fs::is_directory(path, ec)) throw_file_error(path.string(), "is a directory, expected an image file");
    check_exr_header(path);
    QuietStderr quiet;  // the OpenImageIO module's format libraries may print their own copy of an error
    return codecs::open_reader(path);
}

// Reads every pixel of `in` as `sample`, fd 2 quiet (the OpenImageIO
// module's format libraries print their own copy of an error); a failure is
// one error naming `file`.
void read_pixels(codecs::Reader& in, codecs::Sample sample, void* out, const std::string& file,
                 const char* what = "cannot read image data (truncated or corrupt file?): ") {
    std::string err;
    {
        QuietStderr quiet;
        err = in.read(sample, out);
    }
    if (!err.empty()) throw_file_error(file, what + one_line(err));
}

// The header's claimed size against the limit, before any pixel buffer exists
// (a damaged header can claim 2^31 rows). Computed in 64 bits: w * h * c of
// two ints and a channel count overflows int.
void check_claimed_size(const fs::path& path, const ImageFileInfo& info) {
    const std::uint64_t values = std::uint64_t(std::max(info.width, 0)) * std::uint64_t(std::max(info.height, 0)) *
                                 std::uint64_t(std::max(info.channels, 0));
    require_within_limit(Limit::image_values, values, path.string(),
                         fmt::format("size {}x{}x{}", info.width, info.height, info.channels));
}

void check_channels(const fs::path& path, int n) {
    if (n != 1 && n != 3 && n != 4)
        throw_user_error(path.string(), "channels", "1 (grey), 3 (RGB) or 4 (RGBA)", std::to_string(n),
                         "unsupported channel count");
}

ImageFileInfo info_from_header(const codecs::Header& h) {
    ImageFileInfo info;
    info.format = h.format;
    info.width = h.width;
    info.height = h.height;
    info.channels = h.channels;
    info.is_float = h.is_float;
    info.bits_per_sample = h.is_float ? h.container_bits : h.significant_bits;
    return info;
}

// Stores a b-bit code in a C-bit container by repeating its bit pattern, so that
// full scale stays full scale and the top b bits are the code.
std::uint16_t replicate_bits(std::uint32_t code, int bits, int container) {
    int shift = container - bits;
    std::uint32_t v = code << shift;
    while (shift > 0) {
        shift -= bits;
        v |= shift >= 0 ? code << shift : code >> -shift;
    }
    return static_cast<std::uint16_t>(v);
}

std::vector<std::uint16_t> container_values(const CodeImage& codes) {
    const int container = codes.bits() > 8 ? 16 : 8;
    std::vector<std::uint16_t> v(codes.value_count());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = replicate_bits(codes.data()[i], codes.bits(), container);
    return v;
}

}  // namespace

void register_input(const fs::path& path) {
    std::lock_guard lock(g_inputs_mutex);
    g_inputs.insert(canonical_key(path));
}

ImageFileInfo probe_image(const fs::path& path) {
    return info_from_header(open_input(path)->header());
}

Image read_image(const fs::path& path, ImageFileInfo* info_out, ReadOptions opts) {
    auto in = open_input(path);
    const ImageFileInfo info = info_from_header(in->header());
    check_channels(path, info.channels);
    check_claimed_size(path, info);
    if (info.width <= 0 || info.height <= 0)
        throw_user_error(path.string(), "size", "at least 1x1", fmt::format("{}x{}", info.width, info.height),
                         "empty image");
    Encoding encoding = info.is_float ? Encoding::linear : Encoding::srgb;
    const std::string& transfer = in->header().transfer;  // a video's tag (core/video.h)
    if (transfer == "pq") encoding = Encoding::pq;
    else if (transfer == "hlg") encoding = Encoding::hlg;
    else if (transfer == "linear") encoding = Encoding::linear;
    Image img(info.width, info.height, info.channels, 0.0f, encoding);
    read_pixels(*in, codecs::Sample::f32, img.data(), path.string());
    if (!opts.allow_nonfinite) require_finite(img, path.string());
    if (opts.encoding) apply_encoding(img, *opts.encoding);
    register_input(path);
    if (info_out) *info_out = info;
    return img;
}

CodeImage read_codes(const fs::path& path) {
    auto in = open_input(path);
    const codecs::Header& h = in->header();
    const ImageFileInfo info = info_from_header(h);
    check_channels(path, info.channels);
    check_claimed_size(path, info);
    if (h.is_float || (h.container_bits != 8 && h.container_bits != 16))
        throw_user_error(path.string(), "sample type", "8- or 16-bit unsigned integer", h.sample_type,
                         "expected integer code values");
    const int container = h.container_bits;
    CodeImage codes(info.width, info.height, info.channels, info.bits_per_sample);
    std::vector<std::uint16_t> raw(codes.value_count());
    if (container == 16) {
        read_pixels(*in, codecs::Sample::u16, raw.data(), path.string());
    } else {
        std::vector<std::uint8_t> b(raw.size());
        read_pixels(*in, codecs::Sample::u8, b.data(), path.string());
        std::copy(b.begin(), b.end(), raw.begin());
    }
    const int shift = container - info.bits_per_sample;
    for (std::size_t i = 0; i < raw.size(); ++i) codes.data()[i] = static_cast<std::uint16_t>(raw[i] >> shift);
    register_input(path);
    return codes;
}

void write_png(const fs::path& path, const CodeImage& codes) {
    // Encoded in memory, then written with checked writes: a write error
    // (a full disk) must not leave a truncated PNG renamed into place, as
    // OpenImageIO's PNG writer once did (it lost the error in libpng's stdio
    // callback).
    const std::string bytes = encode_png_bytes(codes);
    write_atomically(path, [&](const fs::path& tmp) { write_checked(tmp, bytes, path); });
}

void write_png(const fs::path& path, const Image& normalized, int bits) {
    require_bit_depth(bits, path.string(), "bits");
    write_png(path, quantize(normalized, bits));
}

void write_exr(const fs::path& path, const Image& img, ExrPixelType type) {
    write_atomically(path, [&](const fs::path& tmp) {
        const std::string err =
            codecs::write_exr_file(tmp, img.data(), img.width(), img.height(), codecs::default_channel_names(img.channels()),
                                   type == ExrPixelType::half, img.nits_per_unit().value_or(0.0));
        if (!err.empty()) throw_file_error(path.string(), "cannot write EXR: " + err);
    });
}

void write_text_file(const fs::path& path, const std::string& text) {
    write_atomically(path, [&](const fs::path& tmp) { write_checked(tmp, text, path); });
}

std::string read_text_file(const fs::path& path) {
    std::error_code ec;
    const bool exists = fs::exists(path, ec);
    if (ec) throw_file_error(path.string(), "cannot read: " + ec.message());  // e.g. a folder on the way not searchable
    if (!exists) throw_file_error(path.string(), "no such file");
    if (fs::is_directory(path, ec)) throw_file_error(path.string(), "is a directory, expected a file");
    // The size is checked before reading, and the read stops one byte past the
    // limit anyway: a device or a pipe (/dev/zero) reports no size.
    const std::uint64_t limit = input_limit(Limit::text_bytes);
    if (const auto size = fs::file_size(path, ec); !ec) require_within_limit(Limit::text_bytes, size, path.string(), "file size");
    std::ifstream f(path, std::ios::binary);
    if (!f) throw_file_error(path.string(), std::string("cannot open file for reading: ") + std::strerror(errno));
    std::string text(std::size_t(std::min<std::uint64_t>(limit + 1, 1 << 16)), '\0');
    std::size_t used = 0;
    while (f && used <= limit) {
        if (used == text.size()) text.resize(std::size_t(std::min<std::uint64_t>(limit + 1, 2 * text.size())));
        f.read(text.data() + used, std::streamsize(text.size() - used));
        used += std::size_t(f.gcount());
    }
    require_within_limit(Limit::text_bytes, used, path.string(), "file size");
    text.resize(used);
    register_input(path);
    return text;
}

ChannelImage read_channels(const fs::path& path) {
    auto in = open_input(path);
    const codecs::Header& h = in->header();
    if (h.width <= 0 || h.height <= 0)
        throw_user_error(path.string(), "size", "at least 1x1", fmt::format("{}x{}", h.width, h.height), "empty image");
    check_claimed_size(path, info_from_header(h));
    ChannelImage c;
    c.path = path;
    c.width = h.width;
    c.height = h.height;
    c.names = h.channel_names;
    c.values.resize(std::size_t(h.width) * std::size_t(h.height) * c.names.size());
    read_pixels(*in, codecs::Sample::f32, c.values.data(), path.string());
    register_input(path);
    return c;
}

void write_channels(const fs::path& path, const ChannelImage& c, ExrPixelType type) {
    CD_ASSERT(c.values.size() == std::size_t(c.width) * std::size_t(c.height) * c.names.size(), "channel data size");
    write_atomically(path, [&](const fs::path& tmp) {
        const std::string err =
            codecs::write_exr_file(tmp, c.values.data(), c.width, c.height, c.names, type == ExrPixelType::half, 0.0);
        if (!err.empty()) throw_file_error(path.string(), "cannot write EXR: " + err);
    });
}

CodeImage decode_image_bytes(const std::string& bytes, const std::string& name) {
    std::unique_ptr<codecs::Reader> in;
    {
        QuietStderr quiet;
        in = codecs::open_reader(name, &bytes);
    }
    const codecs::Header& h = in->header();
    if (h.width < 1 || h.height < 1 || h.channels < 1 || h.channels > 4)
        throw_user_error(name, "size", "1x1 or more, 1 to 4 channels", fmt::format("{}x{}x{}", h.width, h.height, h.channels),
                         "unsupported image");
    check_claimed_size(name, info_from_header(h));
    CodeImage codes(h.width, h.height, h.channels, 8);
    std::vector<std::uint8_t> b(codes.value_count());
    read_pixels(*in, codecs::Sample::u8, b.data(), name, "cannot decode image data: ");
    std::copy(b.begin(), b.end(), codes.data());
    return codes;
}

std::string encode_png_bytes(const CodeImage& codes) {
    CD_ASSERT(codes.channels() >= 1 && codes.channels() <= 4, "PNG of {} channels", codes.channels());
    const auto v = container_values(codes);
    return codecs::encode_png(v.data(), codes.width(), codes.height(), codes.channels(), codes.bits() > 8, codes.bits());
}

}  // namespace compdisp
