// Viewer input: tracked eye positions with timestamps, from a file (CSV or
// JSON) or a scripted orbit, with prediction to the time the frame will be on
// the display (the latency between the last tracker sample and scan-out).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "render/camera.h"

namespace compdisp::render {

struct HeadSample {
    double t = 0;  // seconds
    Vec3 eye{0, 0, 0};
};

class HeadTrack {
public:
    HeadTrack() = default;
    explicit HeadTrack(std::vector<HeadSample> samples);  // sorted by strictly increasing t

    // CSV: a row per sample "t,x,y,z" (a header line is allowed; '#' starts a
    // comment). JSON: {"samples": [{"t": 0, "eye": [x, y, z]}, ...]} or
    // [[t, x, y, z], ...]. Throws UserError naming the file, the row or JSON
    // path, and the rule (4 numbers, finite, increasing time).
    static HeadTrack load(const std::filesystem::path& path);
    // A scripted orbit around `center` in the horizontal plane at `height`
    // above it: `frames` samples over `duration` seconds, starting at angle 0 (+z).
    static HeadTrack orbit(const Vec3& center, double radius, double height, double arc_degrees, double duration,
                           int frames);

    const std::vector<HeadSample>& samples() const { return samples_; }
    bool empty() const { return samples_.empty(); }
    double start() const { return samples_.front().t; }
    double end() const { return samples_.back().t; }

    // The eye at time t: linear between samples; held before the first sample.
    // After the last sample it is predicted at constant velocity (the mean
    // velocity over the last `prediction_window` seconds of samples).
    Vec3 eye_at(double t, double prediction_window = 0.05) const;
    // Prediction from what the tracker had reported by `now` to `now + latency`.
    Vec3 predict(double now, double latency, double prediction_window = 0.05) const;

private:
    std::vector<HeadSample> samples_;
};

}  // namespace compdisp::render
