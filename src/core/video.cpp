#include "core/video.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cctype>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>

#include <fmt/format.h>

#include "core/codecs/reader.h"
#include "core/codecs/video_plugin.h"
#include "core/error.h"

namespace compdisp {

namespace fs = std::filesystem;

bool is_video_file(const fs::path& p) {
    static const std::array<const char*, 10> kExt = {".mkv", ".mp4", ".mov", ".avi", ".webm",
                                                     ".m4v", ".mxf", ".ts", ".nut", ".y4m"};
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return std::find(kExt.begin(), kExt.end(), ext) != kExt.end();
}

fs::path video_frame_path(const fs::path& file, int index) { return fs::path(file.string() + "#" + std::to_string(index)); }

namespace {
bool all_digits(const std::string& s) {
    return !s.empty() && s.size() <= 9 && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
}
}  // namespace

std::optional<VideoFrameRef> video_frame_ref(const fs::path& p) {
    const std::string s = p.string();
    const auto hash = s.rfind('#');
    if (hash == std::string::npos) return std::nullopt;
    const fs::path file = s.substr(0, hash);
    const std::string n = s.substr(hash + 1);
    if (!is_video_file(file) || !all_digits(n)) return std::nullopt;
    return VideoFrameRef{file, std::stoi(n)};
}

std::optional<VideoInput> video_input(const fs::path& p) {
    const std::string s = p.string();
    const auto hash = s.rfind('#');
    const fs::path file = hash == std::string::npos ? p : fs::path(s.substr(0, hash));
    if (!is_video_file(file)) return std::nullopt;
    VideoInput in{file, 0, std::nullopt};
    if (hash == std::string::npos) return in;
    const std::string range = s.substr(hash + 1);
    const auto dash = range.find('-');
    const std::string a = range.substr(0, dash), b = dash == std::string::npos ? a : range.substr(dash + 1);
    if (!all_digits(a) || (!b.empty() && !all_digits(b)))
        throw_user_error(s, "frame range", "VIDEO#FIRST-LAST, VIDEO#FIRST- or VIDEO#N (0-based frame numbers)", range,
                         "malformed frame range");
    in.first = std::stoi(a);
    if (!b.empty()) in.last = std::stoi(b);
    if (in.last && *in.last < in.first)
        throw_user_error(s, "frame range", "FIRST <= LAST", range, "empty frame range");
    return in;
}

namespace {

// One open decoder per video file, for the process (frames are read in order
// by the sequence runner's reader thread; the mutex serializes other readers).
struct OpenVideo {
    std::mutex mutex;
    void* handle = nullptr;
    CompdispVideoInfo info{};
    ~OpenVideo() {
        if (handle) codecs::video_plugin().close(handle);
    }
};

std::shared_ptr<OpenVideo> open_video(const fs::path& file) {
    static std::mutex mutex;
    static std::map<std::string, std::shared_ptr<OpenVideo>> cache;
    std::error_code ec;
    if (!fs::exists(file, ec)) throw_file_error(file.string(), "no such file");
    if (fs::is_directory(file, ec)) throw_file_error(file.string(), "is a directory, expected a video file");
    const std::string key = fs::absolute(file).lexically_normal().string() + "|" +
                            std::to_string(fs::last_write_time(file, ec).time_since_epoch().count());
    std::lock_guard lock(mutex);
    if (auto it = cache.find(key); it != cache.end()) return it->second;
    auto v = std::make_shared<OpenVideo>();
    char error[512] = "";
    v->handle = codecs::video_plugin().open(file.c_str(), &v->info, error, sizeof error);
    if (!v->handle) throw_file_error(file.string(), std::string("cannot read video: ") + error);
    if (cache.size() >= 8) cache.erase(cache.begin());  // a bounded number of open decoders
    cache.emplace(key, v);
    return v;
}

// The depth of the values read_frame delivers: the codes' own bits for RGB
// and grey streams, 8 or 16 for YUV streams converted to RGB.
int value_bits(const CompdispVideoInfo& i) {
    return i.significant_bits < i.sample_bits && i.stream_bits == i.sample_bits ? i.significant_bits : i.sample_bits;
}

class VideoFrameReader : public codecs::Reader {
public:
    VideoFrameReader(std::shared_ptr<OpenVideo> video, VideoFrameRef ref) : video_(std::move(video)), ref_(std::move(ref)) {
        const CompdispVideoInfo& i = video_->info;
        header_.format = std::string("video:") + i.codec;
        header_.width = i.width;
        header_.height = i.height;
        header_.channels = i.channels;
        header_.is_float = false;
        bits_ = value_bits(i);
        header_.container_bits = bits_ <= 8 ? 8 : 16;
        header_.significant_bits = std::min(i.significant_bits, header_.container_bits);
        header_.sample_type = header_.container_bits == 8 ? "uint8" : "uint16";
        header_.channel_names = codecs::default_channel_names(i.channels);
        header_.transfer = i.transfer;
    }

    std::string read(codecs::Sample sample, void* out) override {
        const std::size_t n = std::size_t(header_.width) * header_.height * header_.channels;
        std::vector<std::uint16_t> v(n);
        {
            std::lock_guard lock(video_->mutex);
            char error[512] = "";
            if (!codecs::video_plugin().read_frame(video_->handle, ref_.index, v.data(), error, sizeof error))
                return error;
        }
        // Values of bits_ into the container by bit replication (as PNG stores codes).
        const int container = header_.container_bits;
        const double up = double((1u << container) - 1) / double((1u << bits_) - 1);
        const double cmax = double((1u << container) - 1);
        for (std::size_t k = 0; k < n; ++k) {
            const double c = bits_ == container ? double(v[k]) : std::round(double(v[k]) * up);
            switch (sample) {
            case codecs::Sample::u8:
                static_cast<std::uint8_t*>(out)[k] = std::uint8_t(container == 8 ? c : std::round(c / 257.0));
                break;
            case codecs::Sample::u16:
                static_cast<std::uint16_t*>(out)[k] = std::uint16_t(container == 16 ? c : c * 257.0);
                break;
            case codecs::Sample::f32: static_cast<float*>(out)[k] = float(c / cmax); break;
            }
        }
        return "";
    }

private:
    std::shared_ptr<OpenVideo> video_;
    VideoFrameRef ref_;
    int bits_ = 8;
};

}  // namespace

VideoInfo probe_video(const fs::path& file) {
    const auto v = open_video(file);
    const CompdispVideoInfo& i = v->info;
    VideoInfo out;
    out.width = i.width;
    out.height = i.height;
    out.channels = i.channels;
    out.frames = i.frames;
    out.rate_num = i.rate_num;
    out.rate_den = i.rate_den;
    out.rate_hz = i.rate_den > 0 ? double(i.rate_num) / double(i.rate_den) : 0.0;
    out.bits = i.stream_bits;
    out.significant_bits = i.significant_bits;
    out.codec = i.codec;
    out.pix_fmt = i.pix_fmt;
    out.transfer = i.transfer;
    out.primaries = i.primaries;
    return out;
}

std::vector<fs::path> video_frame_paths(const VideoInput& in) {
    const VideoInfo info = probe_video(in.file);
    if (info.frames <= 0) throw_file_error(in.file.string(), "the video has no frames");
    const int last = in.last.value_or(info.frames - 1);
    if (in.first >= info.frames || last >= info.frames)
        throw_user_error(in.file.string(), "frame range", fmt::format("0..{} (the video's {} frames)", info.frames - 1, info.frames),
                         fmt::format("{}-{}", in.first, last), "frame range outside the video");
    std::vector<fs::path> frames;
    for (int k = in.first; k <= last; ++k) frames.push_back(video_frame_path(in.file, k));
    return frames;
}

namespace codecs {
std::unique_ptr<Reader> open_video_frame(const VideoFrameRef& ref) {
    auto v = open_video(ref.file);
    if (ref.index >= v->info.frames)
        throw_user_error(ref.file.string(), "frame", fmt::format("0..{}", v->info.frames - 1), std::to_string(ref.index),
                         "no such frame");
    return std::make_unique<VideoFrameReader>(std::move(v), ref);
}
}  // namespace codecs

// ------------------------------------------------------------------ writing

namespace {
// A rational frame rate: integers as n/1, the NTSC rates as n·1000/1001.
std::pair<int, int> rational_rate(double hz) {
    if (std::abs(hz - std::round(hz)) < 1e-6) return {int(std::round(hz)), 1};
    const double ntsc = hz * 1.001;
    if (std::abs(ntsc - std::round(ntsc)) < 1e-3) return {int(std::round(ntsc)) * 1000, 1001};
    return {int(std::round(hz * 1000)), 1000};
}
}  // namespace

VideoWriter::VideoWriter(fs::path path, VideoOutput output) : path_(std::move(path)), output_(std::move(output)) {
    if (output_.codec != "ffv1" && output_.codec != "h264")
        throw_user_error(path_.string(), "codec", "ffv1 (lossless drive signals), h264 (preview)", output_.codec, "unknown codec");
    if (!(output_.rate_hz > 0 && output_.rate_hz <= 1000))
        throw_user_error(path_.string(), "rate", "(0, 1000] Hz", fmt::format("{}", output_.rate_hz), "frame rate out of range");
    static const std::array<const char*, 5> kTransfers = {"srgb", "bt709", "pq", "hlg", "linear"};
    if (std::find(kTransfers.begin(), kTransfers.end(), output_.transfer) == kTransfers.end())
        throw_user_error(path_.string(), "transfer", "srgb, bt709, pq, hlg, linear", output_.transfer, "unknown transfer");
    if (output_.primaries != "bt709" && output_.primaries != "bt2020")
        throw_user_error(path_.string(), "primaries", "bt709, bt2020", output_.primaries, "unknown primaries");
    const std::string ext = path_.extension().string();
    if (output_.codec == "ffv1" && ext != ".mkv")
        throw_user_error(path_.string(), "output", "a .mkv file (FFV1 in Matroska)", ext.empty() ? "no extension" : ext,
                         "FFV1 drive signals are written as Matroska");
    if (output_.codec == "h264" && ext != ".mkv" && ext != ".mp4")
        throw_user_error(path_.string(), "output", "a .mkv or .mp4 file", ext.empty() ? "no extension" : ext,
                         "unsupported container for H.264");
    const fs::path parent = path_.parent_path().empty() ? fs::path(".") : path_.parent_path();
    std::error_code ec;
    if (!fs::is_directory(parent, ec))
        throw_file_error(path_.string(), "cannot write: directory " + parent.string() + " does not exist");
    static std::atomic<unsigned> counter{0};
    temp_ = parent / ("." + path_.stem().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                      std::to_string(counter++) + ext);
}

VideoWriter::~VideoWriter() {
    if (handle_) {
        char error[256] = "";
        codecs::video_plugin().finish(handle_, error, sizeof error);
    }
    if (!temp_.empty()) {
        std::error_code ec;
        fs::remove(temp_, ec);
    }
}

void VideoWriter::write(const CodeImage& codes, const std::string& source) {
    if (codes.channels() != 1 && codes.channels() != 3)
        throw_user_error(source, "channels", "1 (grey) or 3 (RGB)", std::to_string(codes.channels()),
                         "video frames are grey or RGB");
    if (!handle_) {
        width_ = codes.width();
        height_ = codes.height();
        channels_ = codes.channels();
        bits_ = codes.bits();
        const auto [num, den] = rational_rate(output_.rate_hz);
        const CompdispVideoOutput o{width_, height_, channels_, bits_, num, den,
                                    output_.codec.c_str(), output_.transfer.c_str(), output_.primaries.c_str()};
        char error[512] = "";
        handle_ = codecs::video_plugin().create(temp_.c_str(), &o, error, sizeof error);
        if (!handle_) throw_file_error(path_.string(), std::string("cannot write video: ") + error);
    } else if (codes.width() != width_ || codes.height() != height_ || codes.channels() != channels_ ||
               codes.bits() != bits_) {
        throw_user_error(source, "frame", fmt::format("{}x{}, {} channels, {} bits (the first frame's)", width_, height_, channels_, bits_),
                         fmt::format("{}x{}, {} channels, {} bits", codes.width(), codes.height(), codes.channels(), codes.bits()),
                         "every frame of a video has the same size, channels and bits");
    }
    char error[512] = "";
    if (!codecs::video_plugin().write_frame(handle_, codes.data(), error, sizeof error))
        throw_file_error(path_.string(), std::string("cannot write video: ") + error);
    ++frames_;
}

void VideoWriter::finish() {
    if (!handle_) throw_file_error(path_.string(), "no frames to write");
    char error[512] = "";
    void* h = handle_;
    handle_ = nullptr;
    if (!codecs::video_plugin().finish(h, error, sizeof error))
        throw_file_error(path_.string(), std::string("cannot write video: ") + error);
    std::error_code ec;
    fs::rename(temp_, path_, ec);
    if (ec) throw_file_error(path_.string(), "cannot write: " + ec.message());
    temp_.clear();
}

}  // namespace compdisp
