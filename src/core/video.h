// Video in and out (FFmpeg through the module of codecs/video_plugin.h).
//
// A video file is a frame sequence: INPUT `clip.mkv` (every frame) or
// `clip.mkv#FIRST-LAST` (a frame range, 0-based, inclusive; `#FIRST-` to the
// end) streams like a folder of frames (core/sequence.h, framework/runner.h
// run_sequence). Each frame is named `clip.mkv#N`, and read_image /
// read_codes / probe_image read such a name as that frame: decoding runs
// forward through the stream (one decoder per file, kept open), so reading
// the frames in order decodes each once. PQ / HLG transfer tags give the
// frames' Image encoding (pq, hlg), as --encoding would.
//
// Drive signals are written as FFV1 in Matroska (lossless: the codes come
// back exact, their bit count kept in a tag), previews as H.264 (8-bit 4:2:0,
// BT.709 matrix, the transfer tagged); `compdisp video` is the command.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/quantize.h"

namespace compdisp {

// The extensions read as video: .mkv .mp4 .mov .avi .webm .m4v .mxf .ts .nut .y4m.
bool is_video_file(const std::filesystem::path& p);

// One frame of a video: "clip.mkv#12".
struct VideoFrameRef {
    std::filesystem::path file;
    int index = 0;
};
std::filesystem::path video_frame_path(const std::filesystem::path& file, int index);
// The frame a path names, when it is "VIDEO#N" (N a non-negative integer).
std::optional<VideoFrameRef> video_frame_ref(const std::filesystem::path& p);

// A video INPUT: the file and a frame range (last: none = to the end).
struct VideoInput {
    std::filesystem::path file;
    int first = 0;
    std::optional<int> last;
};
// "clip.mkv", "clip.mkv#10-20", "clip.mkv#10-": when `p` names a video by its
// extension. A malformed range is a UserError naming the path and the syntax.
std::optional<VideoInput> video_input(const std::filesystem::path& p);

struct VideoInfo {
    int width = 0, height = 0, channels = 0, frames = 0;
    double rate_hz = 0;
    int rate_num = 0, rate_den = 1;
    int bits = 0;            // the stream's bits per component
    int significant_bits = 0;  // the codes' bits (FFV1 written by compdisp), else `bits`
    std::string codec, pix_fmt, transfer, primaries;
};
// Opens the video (the decoder stays cached for reading its frames).
VideoInfo probe_video(const std::filesystem::path& file);

// The frames of a video INPUT, "clip.mkv#N" for N in its range; a UserError
// naming the file when the range lies outside the video or is empty.
std::vector<std::filesystem::path> video_frame_paths(const VideoInput& input);

// Writes a video frame by frame to a temporary beside `path`, renamed into
// place by finish(); without finish() (an exception) the temporary is removed.
struct VideoOutput {
    std::string codec = "ffv1";      // "ffv1" (lossless drive signals) or "h264" (preview)
    double rate_hz = 60.0;           // frame rate (a rational close to it is written)
    std::string transfer = "srgb";   // colour tag: srgb, bt709, pq, hlg, linear
    std::string primaries = "bt709"; // bt709 or bt2020
};
class VideoWriter {
public:
    VideoWriter(std::filesystem::path path, VideoOutput output);
    ~VideoWriter();
    VideoWriter(const VideoWriter&) = delete;
    VideoWriter& operator=(const VideoWriter&) = delete;
    // Every frame must have the first frame's size, channels (1 or 3) and bits.
    void write(const CodeImage& codes, const std::string& source);
    void finish();
    int frames() const { return frames_; }

private:
    std::filesystem::path path_, temp_;
    VideoOutput output_;
    void* handle_ = nullptr;
    int width_ = 0, height_ = 0, channels_ = 0, bits_ = 0, frames_ = 0;
};

namespace codecs {
class Reader;
// The reader of one video frame (image_io's open_input for "VIDEO#N").
std::unique_ptr<Reader> open_video_frame(const VideoFrameRef& ref);
}  // namespace codecs

}  // namespace compdisp
