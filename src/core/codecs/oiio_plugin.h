// The OpenImageIO plugin's interface (core/codecs/reader.h): the formats other
// than PNG and OpenEXR, and Lanczos resampling, through OpenImageIO in a
// separately loaded module (compdisp_oiio.so), so that a process that reads
// and writes only PNG and EXR never loads OpenImageIO's ~250 libraries. Plain
// C types only: the module and compdisp share no C++ objects.
#pragma once

#include <cstddef>

extern "C" {

struct CompdispOiioHeader {
    int width, height, channels;
    int is_float;          // half, float or double samples
    int container_bits;    // bits per stored sample
    int significant_bits;  // oiio:BitsPerSample or compdisp's PNG record, else container_bits
    char format[32];       // OpenImageIO's format name
    char sample_type[32];  // OpenImageIO's type name
};

enum CompdispOiioSample { compdisp_oiio_u8 = 0, compdisp_oiio_u16 = 1, compdisp_oiio_f32 = 2 };

struct CompdispOiioApi {
    int abi;  // kCompdispOiioAbi
    // Opens `path`; null with `error` filled on failure.
    void* (*open)(const char* path, CompdispOiioHeader* header, char* error, std::size_t error_size);
    // Every pixel, interleaved, top row first, as `sample`; 0 with `error` on failure.
    int (*read)(void* handle, int sample, void* out, char* error, std::size_t error_size);
    void (*close)(void* handle);
    // Lanczos-3 resampling of interleaved float pixels; 0 with `error` on failure.
    int (*resize)(const float* in, int width, int height, int channels, float* out, int out_width, int out_height,
                  char* error, std::size_t error_size);
};

const CompdispOiioApi* compdisp_oiio_api(void);
}

inline constexpr int kCompdispOiioAbi = 1;

namespace compdisp::codecs {
// The plugin, loaded on first call (thread-safe). Throws UserError naming the
// module and where it was looked for when it cannot be loaded.
const CompdispOiioApi& oiio_plugin();
}  // namespace compdisp::codecs
