#include "core/codecs/reader.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

#include "core/codecs/exr.h"
#include "core/codecs/oiio_plugin.h"
#include "core/codecs/png.h"
#include "core/error.h"

namespace compdisp::codecs {

namespace {

// A file of another format, through the OpenImageIO module.
class OiioReader final : public Reader {
public:
    // `temporary`: a file made for in-memory bytes, removed on close.
    OiioReader(void* handle, const CompdispOiioHeader& h, std::filesystem::path temporary)
        : handle_(handle), temporary_(std::move(temporary)) {
        header_.format = h.format;
        header_.sample_type = h.sample_type;
        header_.width = h.width;
        header_.height = h.height;
        header_.channels = h.channels;
        header_.is_float = h.is_float != 0;
        header_.container_bits = h.container_bits;
        header_.significant_bits = h.significant_bits;
        header_.channel_names = default_channel_names(h.channels);
    }
    ~OiioReader() override {
        oiio_plugin().close(handle_);
        std::error_code ec;
        if (!temporary_.empty()) std::filesystem::remove(temporary_, ec);
    }
    std::string read(Sample sample, void* out) override {
        char error[512] = "";
        const int s = sample == Sample::u8 ? compdisp_oiio_u8 : sample == Sample::u16 ? compdisp_oiio_u16 : compdisp_oiio_f32;
        return oiio_plugin().read(handle_, s, out, error, sizeof error) ? std::string() : std::string(error);
    }

private:
    void* handle_;
    std::filesystem::path temporary_;
};

// In-memory bytes as a temporary file with `name`'s extension: not every
// OpenImageIO reader takes its input from memory (JPEG does not, in 2.4).
std::filesystem::path temporary_file(const std::string& bytes, const std::filesystem::path& name) {
    static std::atomic<unsigned> counter{0};
    const std::filesystem::path p = std::filesystem::temp_directory_path() /
                                    ("compdisp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) +
                                     name.extension().string());
    std::ofstream f(p, std::ios::binary);
    f.write(bytes.data(), std::streamsize(bytes.size()));
    f.close();
    if (!f) throw_file_error(p.string(), "cannot write a temporary copy of " + name.string());
    return p;
}

std::string read_file(const std::filesystem::path& path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw_file_error(path.string(), std::string("cannot open file for reading: ") + std::strerror(errno));
    return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

// The first bytes of a file; a file that cannot be opened or read (permission
// denied, a directory) is a file error with the system's reason.
std::string signature(const std::filesystem::path& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw_file_error(path.string(), std::string("cannot read image: ") + std::strerror(errno));
    std::string head(8, '\0');
    const ssize_t n = ::read(fd, head.data(), head.size());
    const int read_errno = errno;
    ::close(fd);
    if (n < 0) throw_file_error(path.string(), std::string("cannot read image: ") + std::strerror(read_errno));
    head.resize(std::size_t(n));
    return head;
}

}  // namespace

std::vector<std::string> default_channel_names(int n) {
    switch (n) {
        case 1: return {"Y"};
        case 2: return {"Y", "A"};
        case 3: return {"R", "G", "B"};
        case 4: return {"R", "G", "B", "A"};
        default: break;
    }
    std::vector<std::string> names;
    for (int i = 0; i < n; ++i) names.push_back("C" + std::to_string(i));
    return names;
}

bool is_png_signature(const unsigned char* b, std::size_t n) {
    static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    return n >= 8 && std::memcmp(b, kPng, 8) == 0;
}

bool is_exr_signature(const unsigned char* b, std::size_t n) {
    return n >= 4 && b[0] == 0x76 && b[1] == 0x2f && b[2] == 0x31 && b[3] == 0x01;  // 20000630, little-endian
}

std::unique_ptr<Reader> open_reader(const std::filesystem::path& path, const std::string* memory) {
    const std::string head = memory ? memory->substr(0, 8) : signature(path);
    const auto* h = reinterpret_cast<const unsigned char*>(head.data());
    std::string error;
    std::unique_ptr<Reader> r;
    if (is_png_signature(h, head.size())) {
        r = open_png(memory ? *memory : read_file(path), error);
    } else if (is_exr_signature(h, head.size()) && !memory) {
        r = open_exr(path, error);
    } else {
        CompdispOiioHeader header{};
        char text[512] = "";
        const std::filesystem::path temporary = memory ? temporary_file(*memory, path) : std::filesystem::path();
        void* handle = oiio_plugin().open(memory ? temporary.c_str() : path.c_str(), &header, text, sizeof text);
        if (handle) {
            r = std::make_unique<OiioReader>(handle, header, temporary);
        } else {
            error = text;
            std::error_code ec;
            if (memory) std::filesystem::remove(temporary, ec);
        }
    }
    if (!r) throw_file_error(path.string(), "cannot read image: " + (error.empty() ? std::string("unknown format") : error));
    return r;
}

}  // namespace compdisp::codecs
