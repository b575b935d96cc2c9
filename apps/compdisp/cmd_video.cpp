// `compdisp video probe|encode|decode`: videos through FFmpeg's libraries
// (core/video.h). A video is also an INPUT of every streaming family
// (`compdisp hdr clip.mkv -d ... -o out`), frame by frame.
#include <filesystem>

#include <fmt/format.h>

#include "apps/compdisp/commands.h"
#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/quantize.h"
#include "core/sequence.h"
#include "core/video.h"

namespace compdisp::cli {

namespace fs = std::filesystem;

namespace {

struct EncodeArgs {
    std::string input, output, codec = "ffv1", transfer = "srgb", primaries = "bt709";
    double rate = 60.0;
    bool force = false;
};

struct DecodeArgs {
    std::string input, output;
    bool force = false;
};

// A frame as codes: integer files exactly; float files (a simulation in
// linear light) sRGB-encoded to 8 bits for a preview.
CodeImage frame_codes(const fs::path& file) {
    const ImageFileInfo info = probe_image(file);
    if (!info.is_float) return read_codes(file);
    Image img = read_image(file);
    for (float& v : img.values()) v = std::clamp(v, 0.0f, 1.0f);
    return quantize(from_linear(img, Encoding::srgb), 8);
}

void encode(const EncodeArgs& a, const GlobalOptions& global) {
    if (is_video_file(a.input)) throw_user_error(a.input, "INPUT", "a folder of frames or a %0Nd pattern", a.input, "already a video");
    if (fs::exists(a.output) && !a.force)
        throw_file_error(a.output, "exists; use -f to replace it");
    const std::vector<fs::path> files = sequence_files(a.input);
    VideoOutput o;
    o.codec = a.codec;
    o.rate_hz = a.rate;
    o.transfer = a.transfer;
    o.primaries = a.primaries;
    VideoWriter writer(a.output, o);
    ProgressReporter progress(global.progress_style());
    for (std::size_t i = 0; i < files.size(); ++i) {
        writer.write(frame_codes(files[i]), files[i].string());
        progress.update("video encode", double(i + 1) / double(files.size()));
    }
    writer.finish();
    progress.finish();
    if (!global.quiet) fmt::print("wrote {} ({} frames, {})\n", a.output, writer.frames(), a.codec);
}

void decode(const DecodeArgs& a, const GlobalOptions& global) {
    const auto in = video_input(a.input);
    if (!in) throw_user_error(a.input, "INPUT", "a video file (.mkv, .mp4, .mov, ...), optionally #FIRST-LAST", a.input, "not a video");
    const std::vector<fs::path> frames = video_frame_paths(*in);
    std::error_code ec;
    if (fs::exists(a.output, ec) && !fs::is_empty(a.output, ec) && !a.force)
        throw_file_error(a.output, "output folder is not empty; use -f to write into it");
    fs::create_directories(a.output, ec);
    if (ec) throw_file_error(a.output, "cannot create folder: " + ec.message());
    ProgressReporter progress(global.progress_style());
    for (std::size_t i = 0; i < frames.size(); ++i) {
        write_png(fs::path(a.output) / fmt::format("frame_{:05d}.png", in->first + int(i)), read_codes(frames[i]));
        progress.update("video decode", double(i + 1) / double(frames.size()));
    }
    progress.finish();
    if (!global.quiet) fmt::print("wrote {} frames to {}\n", frames.size(), a.output);
}

}  // namespace

void add_video_command(CLI::App& app, const GlobalOptions& global) {
    auto* video = app.add_subcommand("video", "Video files: probe, encode frames, decode frames");
    video->require_subcommand(1);

    auto* probe = video->add_subcommand("probe", "Print a video's stream as JSON (size, frames, rate, bits, tags)");
    auto file = std::make_shared<std::string>();
    probe->add_option("video", *file, "Video file")->required();
    probe->callback([file] {
        const VideoInfo i = probe_video(*file);
        const Json j = {{"file", *file}, {"width", i.width}, {"height", i.height}, {"channels", i.channels},
                        {"frames", i.frames}, {"rate_hz", i.rate_hz}, {"rate", fmt::format("{}/{}", i.rate_num, i.rate_den)},
                        {"bits", i.bits}, {"significant_bits", i.significant_bits}, {"codec", i.codec},
                        {"pix_fmt", i.pix_fmt}, {"transfer", i.transfer}, {"primaries", i.primaries}};
        fmt::print("{}\n", j.dump(2));
    });

    auto e = std::make_shared<EncodeArgs>();
    auto* enc = video->add_subcommand("encode", "Frames (a folder or a %0Nd pattern) to a video: FFV1 drive signals "
                                                "(codes exact) or an H.264 preview");
    enc->add_option("input", e->input, "Frames: a folder or a pattern such as out/signals/frame_%05d/lcd.png")->required();
    enc->add_option("-o,--output", e->output, "Video file (.mkv; .mp4 for H.264)")->required();
    enc->add_option("--codec", e->codec, "ffv1 (lossless, default) or h264 (8-bit 4:2:0 preview)");
    enc->add_option("--rate", e->rate, "Frame rate in Hz (default 60)");
    enc->add_option("--transfer", e->transfer, "Transfer tag: srgb (default), bt709, pq, hlg, linear");
    enc->add_option("--primaries", e->primaries, "Primaries tag: bt709 (default), bt2020");
    enc->add_flag("-f,--force", e->force, "Replace an existing output file");
    enc->callback([e, &global] { encode(*e, global); });

    auto d = std::make_shared<DecodeArgs>();
    auto* dec = video->add_subcommand("decode", "A video (or VIDEO#FIRST-LAST) to PNG frames with their codes");
    dec->add_option("input", d->input, "Video file, optionally #FIRST-LAST")->required();
    dec->add_option("-o,--output", d->output, "Folder for frame_NNNNN.png")->required();
    dec->add_flag("-f,--force", d->force, "Write into a non-empty folder");
    dec->callback([d, &global] { decode(*d, global); });
}

}  // namespace compdisp::cli
