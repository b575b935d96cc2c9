// Viewer input: tracked eye positions with timestamps, from a file (CSV or
// JSON) or a scripted orbit, with prediction to the time the frame will be on
// the display (the latency between the last tracker sample and scan-out).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "render/camera.h"

namespace compdisp::render {

struct HeadSample {
    HeadSample() = default;
    HeadSample(double time, const Vec3& position, std::optional<Eigen::Quaterniond> pose = std::nullopt)
        : t(time), eye(position), orientation(pose) {}

    double t = 0;  // seconds
    Vec3 eye{0, 0, 0};  // the tracked position (the eye, unless an eye offset places the eye relative to it)
    // The tracker's orientation (head to display coordinates; in the head's
    // frame +x is right, +y up, −z forward), when it reports one.
    std::optional<Eigen::Quaterniond> orientation;
};

class HeadTrack {
public:
    HeadTrack() = default;
    explicit HeadTrack(std::vector<HeadSample> samples);  // sorted by strictly increasing t

    // CSV: a row per sample "t,x,y,z" or "t,x,y,z,qw,qx,qy,qz" (a header line
    // is allowed; '#' starts a comment). JSON: {"samples": [{"t": 0, "eye":
    // [x, y, z], "orientation": [w, x, y, z]}, ...]} (orientation optional) or
    // [[t, x, y, z (, qw, qx, qy, qz)], ...]. Throws UserError naming the file,
    // the row or JSON path, and the rule (4 or 8 numbers, finite, a unit
    // quaternion within 1e-3, increasing time).
    static HeadTrack load(const std::filesystem::path& path);
    // A scripted orbit around `center` in the horizontal plane at `height`
    // above it: `frames` samples over `duration` seconds, sweeping `arc_degrees`
    // centred on +z; the head faces the centre's axis (its −z forward, +y up).
    static HeadTrack orbit(const Vec3& center, double radius, double height, double arc_degrees, double duration,
                           int frames);

    // The eye of each sample at `offset` (metres) in the tracker's frame:
    // eye + orientation · offset. For trackers that report a point on the head
    // (a marker, the headset) rather than the eye. Throws UserError naming
    // `file` and `field` (where the offset was given) and the track `name`
    // with the first sample that has no orientation.
    HeadTrack with_eye_offset(const Vec3& offset, const std::string& file, const std::string& field,
                              const std::string& name) const;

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
