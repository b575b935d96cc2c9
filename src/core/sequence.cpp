#include "core/sequence.h"

#include <algorithm>
#include <cstdio>

#include "core/image_io.h"
#include "core/video.h"

namespace compdisp {

namespace fs = std::filesystem;

bool is_image_file(const fs::path& p) {
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    static const char* const kExts[] = {".png", ".exr", ".hdr", ".tif", ".tiff", ".jpg", ".jpeg"};
    return std::any_of(std::begin(kExts), std::end(kExts), [&](const char* e) { return ext == e; });
}

namespace {
std::vector<fs::path> pattern_files(const std::string& pattern) {
    std::vector<fs::path> files;
    auto name = [&](int i) {
        char buf[4096];
        std::snprintf(buf, sizeof buf, pattern.c_str(), i);
        return fs::path(buf);
    };
    int first = -1;
    for (int i = 0; i <= 1; ++i)
        if (fs::exists(name(i))) { first = i; break; }
    if (first < 0) return files;
    for (int i = first; fs::exists(name(i)); ++i) files.push_back(name(i));
    return files;
}
}  // namespace

bool is_sequence_path(const fs::path& path) {
    const std::string s = path.string();
    const auto hash = s.rfind('#');
    if (is_video_file(hash == std::string::npos ? path : fs::path(s.substr(0, hash))))
        return true;  // a video, or a frame range of one (core/video.h)
    std::error_code ec;
    return path.string().find('%') != std::string::npos || fs::is_directory(path, ec);
}

std::vector<fs::path> sequence_files(const fs::path& source) {
    std::vector<fs::path> files;
    std::error_code ec;
    const std::string s = source.string();
    if (const auto video = video_input(source)) {
        files = video_frame_paths(*video);
    } else if (s.find('%') != std::string::npos) {
        files = pattern_files(s);
    } else if (fs::is_directory(source, ec)) {
        for (const auto& e : fs::directory_iterator(source))
            if (e.is_regular_file() && is_image_file(e.path()) && e.path().filename().string()[0] != '.')
                files.push_back(e.path());
        std::sort(files.begin(), files.end());
    } else if (fs::exists(source, ec)) {
        files.push_back(source);
    } else {
        throw_file_error(s, "no such file, folder or frame pattern");
    }
    if (files.empty()) throw_file_error(s, "no image frames found");
    return files;
}

ImageSequence load_sequence(const fs::path& source, double rate_hz, const ReadOptions& read) {
    if (!(rate_hz > 0.0))
        throw_user_error(source.string(), "rate", "(0, inf) Hz", fmt::format("{}", rate_hz), "frame rate must be positive");
    const std::vector<fs::path> files = sequence_files(source);
    ImageSequence seq;
    seq.rate_hz = rate_hz;
    for (const auto& f : files) {
        seq.frames.push_back(read_image(f, nullptr, read));
        if (seq.frames.size() > 1)
            require_same_shape(seq.frames.front(), seq.frames.back(), files.front().string(), f.string());
    }
    return seq;
}

}  // namespace compdisp
