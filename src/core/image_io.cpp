#include "core/image_io.h"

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

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include "core/limits.h"

namespace compdisp {

namespace fs = std::filesystem;
namespace OIIO = OIIO_NAMESPACE;

namespace {

// PNG text attribute that records the significant bits of codes in a larger container.
constexpr const char* kBitsAttribute = "compdisp:significant_bits";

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
// Progress lines do not go through fd 2 (ProgressReporter writes to its own dup).
class QuietStderr {
public:
    QuietStderr() {
        std::lock_guard lock(mutex());
        if (depth()++ > 0) return;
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
        if (value + std::size_t(size) > b.size()) break;
        out.push_back({std::string(b.substr(at, name_end - at)), std::string(b.substr(name_end + 1, type_end - name_end - 1)),
                       b.substr(value, std::size_t(size))});
        at = value + std::size_t(size);
    }
    return out;
}

// An EXR's claimed size, checked before OpenEXR opens it: OpenEXR allocates
// its table of chunk offsets from the dataWindow while it opens the file, so
// a header claiming 2^31 rows costs gigabytes before OpenImageIO returns.
void check_exr_header(const fs::path& path) {
    std::error_code ec;
    const std::uint64_t file_size = fs::file_size(path, ec);
    if (ec) return;  // not a regular file: OpenImageIO names the problem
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

std::unique_ptr<OIIO::ImageInput> open_input(const fs::path& path) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw_file_error(path.string(), "no such file");
    if (fs::is_directory(path, ec)) throw_file_error(path.string(), "is a directory, expected an image file");
    check_exr_header(path);
    // Keep alpha as stored: no premultiplication on read (codes must round-trip).
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    std::unique_ptr<OIIO::ImageInput> in;
    {
        QuietStderr quiet;
        in = OIIO::ImageInput::open(path.string(), &config);
    }
    if (!in) {
        std::string err = one_line(OIIO::geterror());
        throw_file_error(path.string(), "cannot read image: " + (err.empty() ? std::string("unknown format") : err));
    }
    return in;
}

int significant_bits(const OIIO::ImageSpec& spec) {
    const int container = int(spec.format.size()) * 8;
    int bits = spec.get_int_attribute("oiio:BitsPerSample", container);
    const std::string ours = spec.get_string_attribute(kBitsAttribute);
    if (!ours.empty()) bits = std::atoi(ours.c_str());
    return (bits >= 1 && bits <= container) ? bits : container;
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

ImageFileInfo info_from_spec(const OIIO::ImageInput& in) {
    const OIIO::ImageSpec& spec = in.spec();
    ImageFileInfo info;
    info.format = in.format_name();
    info.width = spec.width;
    info.height = spec.height;
    info.channels = spec.nchannels;
    info.is_float = spec.format.basetype == OIIO::TypeDesc::HALF || spec.format.basetype == OIIO::TypeDesc::FLOAT ||
                    spec.format.basetype == OIIO::TypeDesc::DOUBLE;
    info.bits_per_sample = info.is_float ? int(spec.format.size()) * 8 : significant_bits(spec);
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

OIIO::ImageSpec png_spec(const CodeImage& codes) {
    const bool wide = codes.bits() > 8;
    OIIO::ImageSpec spec(codes.width(), codes.height(), codes.channels(),
                         wide ? OIIO::TypeDesc::UINT16 : OIIO::TypeDesc::UINT8);
    spec.attribute(kBitsAttribute, std::to_string(codes.bits()));
    spec.attribute("oiio:UnassociatedAlpha", 1);  // alpha is stored as given, never un-premultiplied
    // No per-row filter search (libpng's PNG_FILTER_NONE = 0x08): on tone-mapped
    // 1080p codes it writes 3.4x faster than the adaptive default and the file
    // is smaller (82 ms / 317 kB against 280 ms / 378 kB, docs/performance.md
    // "Production path").
    spec.attribute("png:filter", 0x08);
    return spec;
}

std::vector<std::uint16_t> container_values(const CodeImage& codes) {
    const int container = codes.bits() > 8 ? 16 : 8;
    std::vector<std::uint16_t> v(codes.value_count());
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = replicate_bits(codes.data()[i], codes.bits(), container);
    return v;
}

bool write_codes(OIIO::ImageOutput& out, const CodeImage& codes) {
    const auto v = container_values(codes);
    if (codes.bits() > 8) return out.write_image(OIIO::TypeDesc::UINT16, v.data());
    std::vector<std::uint8_t> b(v.begin(), v.end());
    return out.write_image(OIIO::TypeDesc::UINT8, b.data());
}

}  // namespace

void register_input(const fs::path& path) {
    std::lock_guard lock(g_inputs_mutex);
    g_inputs.insert(canonical_key(path));
}

ImageFileInfo probe_image(const fs::path& path) {
    auto in = open_input(path);
    ImageFileInfo info = info_from_spec(*in);
    in->close();
    return info;
}

Image read_image(const fs::path& path, ImageFileInfo* info_out, ReadOptions opts) {
    auto in = open_input(path);
    const ImageFileInfo info = info_from_spec(*in);
    check_channels(path, info.channels);
    check_claimed_size(path, info);
    if (info.width <= 0 || info.height <= 0)
        throw_user_error(path.string(), "size", "at least 1x1", fmt::format("{}x{}", info.width, info.height),
                         "empty image");
    Image img(info.width, info.height, info.channels, 0.0f, info.is_float ? Encoding::linear : Encoding::srgb);
    bool ok;
    {
        QuietStderr quiet;
        ok = in->read_image(0, 0, 0, info.channels, OIIO::TypeDesc::FLOAT, img.data());
    }
    if (!ok) {
        std::string err = one_line(in->geterror());
        throw_file_error(path.string(), "cannot read image data (truncated or corrupt file?): " + err);
    }
    in->close();
    if (!opts.allow_nonfinite) require_finite(img, path.string());
    if (opts.encoding) apply_encoding(img, *opts.encoding);
    register_input(path);
    if (info_out) *info_out = info;
    return img;
}

CodeImage read_codes(const fs::path& path) {
    auto in = open_input(path);
    const ImageFileInfo info = info_from_spec(*in);
    check_channels(path, info.channels);
    check_claimed_size(path, info);
    const auto base = in->spec().format.basetype;
    if (info.is_float || (base != OIIO::TypeDesc::UINT8 && base != OIIO::TypeDesc::UINT16))
        throw_user_error(path.string(), "sample type", "8- or 16-bit unsigned integer", in->spec().format.c_str(),
                         "expected integer code values");
    const int container = base == OIIO::TypeDesc::UINT16 ? 16 : 8;
    CodeImage codes(info.width, info.height, info.channels, info.bits_per_sample);
    std::vector<std::uint16_t> raw(codes.value_count());
    bool ok;
    QuietStderr quiet;
    if (container == 16) {
        ok = in->read_image(0, 0, 0, info.channels, OIIO::TypeDesc::UINT16, raw.data());
    } else {
        std::vector<std::uint8_t> b(raw.size());
        ok = in->read_image(0, 0, 0, info.channels, OIIO::TypeDesc::UINT8, b.data());
        std::copy(b.begin(), b.end(), raw.begin());
    }
    if (!ok) throw_file_error(path.string(), "cannot read image data (truncated or corrupt file?): " + one_line(in->geterror()));
    const int shift = container - info.bits_per_sample;
    for (std::size_t i = 0; i < raw.size(); ++i) codes.data()[i] = static_cast<std::uint16_t>(raw[i] >> shift);
    register_input(path);
    return codes;
}

void write_png(const fs::path& path, const CodeImage& codes) {
    // Encoded in memory, then written with checked writes: OpenImageIO's PNG
    // writer reports success when the disk fills mid-file (the write error is
    // lost in libpng's stdio callback), which left truncated PNGs in outputs.
    const std::string bytes = encode_png_bytes(codes);
    write_atomically(path, [&](const fs::path& tmp) { write_checked(tmp, bytes, path); });
}

void write_png(const fs::path& path, const Image& normalized, int bits) {
    require_bit_depth(bits, path.string(), "bits");
    write_png(path, quantize(normalized, bits));
}

void write_exr(const fs::path& path, const Image& img, ExrPixelType type) {
    write_atomically(path, [&](const fs::path& tmp) {
        auto out = OIIO::ImageOutput::create(tmp.string());
        if (!out) throw_file_error(path.string(), "cannot write EXR: " + OIIO::geterror());
        OIIO::ImageSpec spec(img.width(), img.height(), img.channels(),
                             type == ExrPixelType::half ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT);
        if (img.channels() == 1) spec.channelnames = {"Y"};
        spec.attribute("compression", "zip");
        if (img.nits_per_unit()) spec.attribute("whiteLuminance", *img.nits_per_unit());
        if (!out->open(tmp.string(), spec) || !out->write_image(OIIO::TypeDesc::FLOAT, img.data()) || !out->close())
            throw_file_error(path.string(), "cannot write EXR: " + out->geterror());
    });
}

void write_text_file(const fs::path& path, const std::string& text) {
    write_atomically(path, [&](const fs::path& tmp) { write_checked(tmp, text, path); });
}

std::string read_text_file(const fs::path& path) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw_file_error(path.string(), "no such file");
    if (fs::is_directory(path, ec)) throw_file_error(path.string(), "is a directory, expected a file");
    // The size is checked before reading, and the read stops one byte past the
    // limit anyway: a device or a pipe (/dev/zero) reports no size.
    const std::uint64_t limit = input_limit(Limit::text_bytes);
    if (const auto size = fs::file_size(path, ec); !ec) require_within_limit(Limit::text_bytes, size, path.string(), "file size");
    std::ifstream f(path, std::ios::binary);
    if (!f) throw_file_error(path.string(), "cannot open file for reading");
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

std::string encode_png_bytes(const CodeImage& codes) {
    std::vector<unsigned char> buffer;
    OIIO::Filesystem::IOVecOutput proxy(buffer);
    auto out = OIIO::ImageOutput::create("memory.png");
    CD_ASSERT(out != nullptr, "no PNG writer in OpenImageIO");
    out->set_ioproxy(&proxy);
    const bool ok = out->open("memory.png", png_spec(codes)) && write_codes(*out, codes) && out->close();
    CD_ASSERT(ok, "PNG encoding to memory failed: {}", out->geterror());
    return std::string(buffer.begin(), buffer.end());
}

}  // namespace compdisp
