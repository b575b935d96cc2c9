// The codecs behind core/image_io.h. PNG and OpenEXR, the formats compdisp
// writes and streams, are read and written directly through libpng and
// OpenEXR; every other format (TIFF, JPEG, Radiance HDR, ...) and Lanczos
// resampling go through OpenImageIO, which is loaded on first use as a plugin
// (oiio_plugin.h): Debian's libOpenImageIO pulls in about 250 shared
// libraries, and loading them cost 0.3-0.5 s of every process start
// (docs/performance.md, "Production path").
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace compdisp::codecs {

enum class Sample { u8, u16, f32 };

struct Header {
    std::string format;       // "png", "openexr", or OpenImageIO's format name
    std::string sample_type;  // "uint8", "uint16", "half", "float", ... (for messages)
    int width = 0, height = 0, channels = 0;
    bool is_float = false;    // half or float samples
    int container_bits = 8;   // bits per stored sample: 8/16 (integers), 16/32 (floats)
    int significant_bits = 8; // of an integer file: sBIT or compdisp's own record, else the container
    // One name per channel, in the order read() interleaves them: OpenEXR's
    // own (R, G, B, A first within each layer, as OpenImageIO orders them),
    // else Y / Y,A / R,G,B / R,G,B,A.
    std::vector<std::string> channel_names;
    // A video's transfer tag ("pq", "hlg", "linear", ...; "" for image files):
    // read_image gives pq / hlg / linear frames that encoding.
    std::string transfer;
};

// The conventional names of n channels: Y, Y A, R G B, R G B A (else C0, C1, ...).
std::vector<std::string> default_channel_names(int n);

// An open image file: its header, then its pixels once.
class Reader {
public:
    virtual ~Reader() = default;
    const Header& header() const { return header_; }
    // All pixels, interleaved, top row first, as `sample` (integers to float
    // as v / (2^container - 1); float to integers scaled and clamped). Returns
    // "" or why the data could not be read.
    virtual std::string read(Sample sample, void* out) = 0;

protected:
    Header header_;
};

// The first bytes of a file or a buffer name its format.
bool is_png_signature(const unsigned char* bytes, std::size_t n);
bool is_exr_signature(const unsigned char* bytes, std::size_t n);

// Opens `path` with the codec its signature names (OpenImageIO for anything
// but PNG and OpenEXR). Throws UserError naming the file when it cannot be
// opened; `memory` (optional) holds the file's bytes instead of the file.
std::unique_ptr<Reader> open_reader(const std::filesystem::path& path, const std::string* memory = nullptr);

// The PNG key of compdisp's record of the significant bits of codes stored
// in a larger container (also written as sBIT).
inline constexpr const char* kBitsKey = "compdisp:significant_bits";

}  // namespace compdisp::codecs
