// Image files. Reads PNG (8/16-bit) and EXR (half/float) through libpng and
// OpenEXR, and TIFF, Radiance HDR, JPEG and the rest through OpenImageIO,
// loaded on first use (core/codecs/reader.h); writes PNG (8/16-bit) and EXR.
// Every write goes to a temporary file beside the target and is renamed into
// place, and no write may replace a file that this process read as input.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/content_options.h"
#include "core/image.h"
#include "core/quantize.h"

namespace compdisp {

struct ImageFileInfo {
    std::string format;        // "png", "openexr", or OpenImageIO's format name ("tiff", "jpeg", ...)
    int width = 0, height = 0, channels = 0;
    int bits_per_sample = 0;   // significant bits of an integer file (sBIT aware); 16/32 for float
    bool is_float = false;     // half or float samples
};

struct ReadOptions {
    bool allow_nonfinite = false;  // NaN/Inf are a user error unless allowed
    // How the stored values relate to light (apply_encoding), for any file; unset:
    // integer files are sRGB, float files linear (docs/formats.md, "Encodings").
    std::optional<TransferSpec> encoding;
};

// Reads any supported file into float. Integer files become [0, 1] values with
// Encoding::srgb (PNG/JPEG/TIFF content is display-encoded by convention); float
// files (EXR, HDR) are linear, unless `opts.encoding` says otherwise. Alpha is
// kept; 2-channel files are refused.
Image read_image(const std::filesystem::path& path, ImageFileInfo* info = nullptr, ReadOptions opts = {});

// Reads an integer file's exact code values. `bits` is the file's significant bits
// (from sBIT/BitsPerSample metadata, else the container depth).
CodeImage read_codes(const std::filesystem::path& path);

// Probes size, channels and sample type without reading pixels.
ImageFileInfo probe_image(const std::filesystem::path& path);

// Writes codes as PNG in an 8-bit (bits <= 8) or 16-bit container. Codes are
// scaled up by bit replication (a 6-bit 63 is stored as 255) and the significant
// bit count is recorded, so read_codes returns the same codes.
void write_png(const std::filesystem::path& path, const CodeImage& codes);

// Quantizes [0, 1] values to `bits` and writes PNG; values are written as they
// are (encode to sRGB first for a viewable preview).
void write_png(const std::filesystem::path& path, const Image& normalized, int bits = 8);

enum class ExrPixelType { half, float32 };
void write_exr(const std::filesystem::path& path, const Image& img, ExrPixelType type = ExrPixelType::half);

// Every channel of an image file by name: an OpenEXR file's layers as Blender
// ("ViewLayer.Combined.R", "ViewLayer.Depth.Z") or Nuke ("depth.Z",
// "motion.u") write them, in OpenImageIO's order (by layer, R G B A first);
// other formats as Y / R G B / R G B A. Float, interleaved, no checks on the
// values (the caller knows what its channels mean).
struct ChannelImage {
    std::filesystem::path path;
    int width = 0, height = 0;
    std::vector<std::string> names;
    std::vector<float> values;  // width * height * names.size()
};
ChannelImage read_channels(const std::filesystem::path& path);
// Writes every channel of `c` under its name to an OpenEXR file (ZIP).
void write_channels(const std::filesystem::path& path, const ChannelImage& c, ExrPixelType type = ExrPixelType::float32);

// Writes text (JSON, HTML) atomically with the same rules as the image writers.
void write_text_file(const std::filesystem::path& path, const std::string& text);
std::string read_text_file(const std::filesystem::path& path);

// Registers a path as an input of this run; writers refuse to replace it.
void register_input(const std::filesystem::path& path);

// An encoded PNG of the image, in memory (for embedding in reports).
std::string encode_png_bytes(const CodeImage& codes);

// An image file held in memory (an embedded texture), decoded to 8-bit codes
// with its own channel count (1 to 4). `name` is used in errors and, for
// formats other than PNG, names the format by its extension ("x.jpg").
// Throws UserError naming `name` when it does not decode.
CodeImage decode_image_bytes(const std::string& bytes, const std::string& name);

}  // namespace compdisp
