// ImageSequence: video as frames with a rate.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/image_io.h"

namespace compdisp {

struct ImageSequence {
    std::vector<Image> frames;
    double rate_hz = 60.0;  // content frame rate

    int size() const { return static_cast<int>(frames.size()); }
    double duration_s() const { return frames.empty() ? 0.0 : double(frames.size()) / rate_hz; }
};

// Loads a sequence from a folder (every image file in it, in lexicographic order)
// or a printf pattern such as "clip/frame_%04d.png" (consecutive numbers from the
// first that exists). All frames must share size and channels. `read` is passed
// to read_image for every frame (e.g. an encoding for integer frames).
ImageSequence load_sequence(const std::filesystem::path& folder_or_pattern, double rate_hz, const ReadOptions& read = {});

// The frame files of a folder (every image file in it, lexicographic order,
// hidden files skipped) or of a printf pattern (consecutive numbers from 0 or
// 1), without reading them. A UserError when there are none.
std::vector<std::filesystem::path> sequence_files(const std::filesystem::path& folder_or_pattern);

// True when `path` names a sequence rather than one image: a folder, or a
// path containing '%' (a printf pattern).
bool is_sequence_path(const std::filesystem::path& path);

// True for the extensions read_image accepts.
bool is_image_file(const std::filesystem::path& p);

}  // namespace compdisp
