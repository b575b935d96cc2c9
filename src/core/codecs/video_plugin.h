// The FFmpeg video module's interface: videos read as frame sequences and
// drive signals / previews written as video, through libavformat, libavcodec
// and libswscale in a separately loaded module (compdisp_video.so), so that
// no compdisp program pays for loading FFmpeg's libraries at start (the same
// reason as the OpenImageIO module, oiio_plugin.h). Plain C types only.
#pragma once

#include <cstddef>
#include <cstdint>

extern "C" {

struct CompdispVideoInfo {
    int width, height;
    int channels;       // 1 (grey) or 3 (RGB): what read_frame delivers (alpha dropped)
    int frames;         // frames in the stream (packets counted when the container does not say)
    int rate_num, rate_den;  // frame rate
    int sample_bits;    // bits of each value read_frame delivers: the stream's own for RGB/grey
                        // streams (exact codes), 8 or 16 for YUV streams converted to RGB
    int stream_bits;    // the stream's bits per component (8, 10, 12, ...)
    int significant_bits;  // compdisp's record of the codes' bits (COMPDISP_BITS tag), else stream_bits
    char codec[32];     // "hevc", "h264", "ffv1", "prores", ...
    char pix_fmt[32];   // the stream's pixel format
    char transfer[16];  // "pq", "hlg", "srgb", "bt709", "linear" or "" (untagged)
    char primaries[16]; // "bt709", "bt2020" or ""
};

// What to write: size, channels (1 or 3), codes of `bits` (1..16), the codec
// ("ffv1": lossless, codes exact; "h264": an 8-bit 4:2:0 preview), the frame
// rate and the colour tags ("srgb", "bt709", "pq", "hlg", "linear").
struct CompdispVideoOutput {
    int width, height, channels, bits;
    int rate_num, rate_den;
    const char* codec;
    const char* transfer;
    const char* primaries;  // "bt709" or "bt2020"
};

struct CompdispVideoApi {
    int abi;  // kCompdispVideoAbi
    // Opens a video for reading; null with `error` filled on failure.
    void* (*open)(const char* path, CompdispVideoInfo* info, char* error, std::size_t error_size);
    // Frame `index` (0-based) as width * height * channels interleaved values
    // of info.sample_bits, top row first. Reading forward is sequential
    // decoding; an earlier frame rewinds to the start. 0 with `error` on failure.
    int (*read_frame)(void* handle, int index, std::uint16_t* out, char* error, std::size_t error_size);
    void (*close)(void* handle);
    // Creates a video file (the container from the extension: .mkv, .mp4, ...).
    void* (*create)(const char* path, const CompdispVideoOutput* output, char* error, std::size_t error_size);
    // One frame of codes (width * height * channels interleaved values of `bits`).
    int (*write_frame)(void* handle, const std::uint16_t* codes, char* error, std::size_t error_size);
    // Flushes the encoder and writes the trailer; frees the handle either way.
    int (*finish)(void* handle, char* error, std::size_t error_size);
};

const CompdispVideoApi* compdisp_video_api(void);
}

inline constexpr int kCompdispVideoAbi = 1;

namespace compdisp::codecs {
// The module, loaded on first call (thread-safe). Throws UserError naming the
// module and where it was looked for when it cannot be loaded.
const CompdispVideoApi& video_plugin();
}  // namespace compdisp::codecs
