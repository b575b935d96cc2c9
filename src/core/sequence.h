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

// True for the extensions read_image accepts.
bool is_image_file(const std::filesystem::path& p);

}  // namespace compdisp
