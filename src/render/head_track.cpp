#include "render/head_track.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/image_io.h"

namespace compdisp::render {

HeadTrack::HeadTrack(std::vector<HeadSample> samples) : samples_(std::move(samples)) {
    for (std::size_t i = 1; i < samples_.size(); ++i)
        CD_ASSERT(samples_[i].t > samples_[i - 1].t, "head track times not increasing at {}", i);
}

namespace {
// A tracker's quaternion (w, x, y, z): finite and of unit length within 1e-3
// (the UDP packets' rule), normalized; else a UserError at `where`.
Eigen::Quaterniond unit_quaternion(double w, double x, double y, double z, const std::string& file,
                                   const std::string& where) {
    const Eigen::Quaterniond q(w, x, y, z);
    if (!q.coeffs().allFinite() || std::abs(q.norm() - 1.0) > 1e-3)
        throw_user_error(file, where, "a unit quaternion w, x, y, z (norm 1 within 1e-3)",
                         fmt::format("[{}, {}, {}, {}]", w, x, y, z), "bad head-track orientation");
    return q.normalized();
}

bool all_numbers(const nlohmann::json& a, std::size_t n) {
    return a.is_array() && a.size() == n && std::all_of(a.begin(), a.end(), [](auto& x) { return x.is_number(); });
}

HeadTrack checked(std::vector<HeadSample> s, const std::string& file, const std::vector<std::string>& where) {
    if (s.empty()) throw_user_error(file, "samples", "at least one sample (t, x, y, z)", "none", "empty head track");
    for (std::size_t i = 0; i < s.size(); ++i) {
        if (!std::isfinite(s[i].t) || !s[i].eye.allFinite())
            throw_user_error(file, where[i], "finite numbers", "NaN or Inf", "bad head-track sample");
        if (i > 0 && !(s[i].t > s[i - 1].t))
            throw_user_error(file, where[i], fmt::format("t > {} (strictly increasing time)", s[i - 1].t),
                             fmt::format("{}", s[i].t), "head-track samples out of order");
    }
    return HeadTrack(std::move(s));
}
}  // namespace

HeadTrack HeadTrack::load(const std::filesystem::path& path) {
    const std::string file = path.string();
    const std::string text = read_text_file(path);
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    std::vector<HeadSample> samples;
    std::vector<std::string> where;
    if (ext == ".json") {
        nlohmann::json j;
        try {
            j = nlohmann::json::parse(text, nullptr, true, true);
        } catch (const nlohmann::json::exception& e) {
            throw_user_error(file, "", "JSON", "", std::string("head track is not valid JSON: ") + e.what());
        }
        const nlohmann::json* arr = &j;
        std::string base = "";
        if (j.is_object()) {
            if (!j.contains("samples") || !j["samples"].is_array())
                throw_user_error(file, "/samples", "an array of {\"t\": s, \"eye\": [x, y, z]}", "missing",
                                 "head track has no samples");
            arr = &j["samples"];
            base = "/samples";
        }
        if (!arr->is_array()) throw_user_error(file, "/", "an array of samples", j.type_name(), "bad head track");
        for (std::size_t i = 0; i < arr->size(); ++i) {
            const auto& e = (*arr)[i];
            const std::string at = fmt::format("{}/{}", base, i);
            HeadSample s;
            const auto q = [&](const nlohmann::json& a, std::size_t first, const std::string& field) {
                return unit_quaternion(a[first].get<double>(), a[first + 1].get<double>(), a[first + 2].get<double>(),
                                       a[first + 3].get<double>(), file, field);
            };
            if (all_numbers(e, 4) || all_numbers(e, 8)) {
                s.t = e[0].get<double>();
                s.eye = Vec3(e[1].get<double>(), e[2].get<double>(), e[3].get<double>());
                if (e.size() == 8) s.orientation = q(e, 4, at);
            } else if (e.is_object() && e.contains("t") && e["t"].is_number() && e.contains("eye") &&
                       all_numbers(e["eye"], 3) && (!e.contains("orientation") || all_numbers(e["orientation"], 4))) {
                s.t = e["t"].get<double>();
                s.eye = Vec3(e["eye"][0].get<double>(), e["eye"][1].get<double>(), e["eye"][2].get<double>());
                if (e.contains("orientation")) s.orientation = q(e["orientation"], 0, at + "/orientation");
            } else {
                throw_user_error(file, at,
                                 "[t, x, y, z (, qw, qx, qy, qz)] or {\"t\": s, \"eye\": [x, y, z], \"orientation\": [w, x, y, z]}",
                                 e.dump().substr(0, 60), "bad head-track sample");
            }
            samples.push_back(s);
            where.push_back(at);
        }
    } else {
        std::istringstream in(text);
        std::string line;
        int row = 0;
        while (std::getline(in, line)) {
            ++row;
            if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
            if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
            std::replace(line.begin(), line.end(), ',', ' ');
            std::istringstream fields(line);
            double v[8];
            int n = 0;
            std::string tok;
            bool numeric = true;
            while (fields >> tok) {
                char* endp = nullptr;
                const double x = std::strtod(tok.c_str(), &endp);
                if (endp == tok.c_str() || *endp != '\0') numeric = false;
                if (n < 8) v[n] = x;
                ++n;
            }
            if (!numeric && samples.empty() && where.empty()) continue;  // a header line
            const std::string at = fmt::format("line {}", row);
            if (!numeric || (n != 4 && n != 8))
                throw_user_error(file, at, "4 numbers t, x, y, z, or 8 with the orientation qw, qx, qy, qz",
                                 line.substr(0, 60), "bad head-track row");
            HeadSample s(v[0], Vec3(v[1], v[2], v[3]));
            if (n == 8) s.orientation = unit_quaternion(v[4], v[5], v[6], v[7], file, at);
            samples.push_back(s);
            where.push_back(at);
        }
    }
    return checked(std::move(samples), file, where);
}

HeadTrack HeadTrack::orbit(const Vec3& center, double radius, double height, double arc_degrees, double duration,
                           int frames) {
    CD_ASSERT(frames >= 1, "orbit with {} frames", frames);
    std::vector<HeadSample> s;
    for (int i = 0; i < frames; ++i) {
        const double f = frames == 1 ? 0.0 : double(i) / (frames - 1);
        const double a = (f - 0.5) * arc_degrees * std::numbers::pi / 180;
        s.push_back({f * duration, center + Vec3(radius * std::sin(a), height, radius * std::cos(a)),
                     Eigen::Quaterniond(Eigen::AngleAxisd(a, Vec3::UnitY()))});
    }
    return HeadTrack(std::move(s));
}

HeadTrack HeadTrack::with_eye_offset(const Vec3& offset, const std::string& file, const std::string& field,
                                     const std::string& name) const {
    std::vector<HeadSample> s = samples_;
    for (std::size_t i = 0; i < s.size(); ++i) {
        if (!s[i].orientation)
            throw_user_error(file, field, "[0, 0, 0] with a track that has no orientation in every sample",
                             fmt::format("[{}, {}, {}] with {} (sample {}, t = {} s, without one)", offset.x(), offset.y(),
                                         offset.z(), name, i, s[i].t),
                             "an eye offset needs the tracker's orientation in every sample");
        // Interpolating and predicting the offset eyes (not the poses) is the
        // chord of the turn between two samples: for a 10 cm offset and 10°
        // between samples it is 0.4 mm off the arc.
        s[i].eye += *s[i].orientation * offset;
    }
    return HeadTrack(std::move(s));
}

Vec3 HeadTrack::eye_at(double t, double window) const {
    CD_ASSERT(!samples_.empty(), "eye_at on an empty track");
    if (t <= samples_.front().t) return samples_.front().eye;
    if (t <= samples_.back().t) {
        const auto it = std::upper_bound(samples_.begin(), samples_.end(), t,
                                         [](double v, const HeadSample& s) { return v < s.t; });
        const HeadSample& b = *it;
        const HeadSample& a = *(it - 1);
        const double w = (t - a.t) / (b.t - a.t);
        return (1 - w) * a.eye + w * b.eye;
    }
    return predict(samples_.back().t, t - samples_.back().t, window);
}

Vec3 HeadTrack::predict(double now, double latency, double window) const {
    CD_ASSERT(!samples_.empty(), "predict on an empty track");
    // The samples known at `now`.
    auto last = std::upper_bound(samples_.begin(), samples_.end(), now,
                                 [](double v, const HeadSample& s) { return v < s.t; });
    if (last == samples_.begin()) return samples_.front().eye;
    const HeadSample& newest = *(last - 1);
    // Constant velocity: least-squares slope over the samples in [newest.t − window, newest.t].
    double st = 0, n = 0;
    Vec3 sx = Vec3::Zero();
    for (auto it = last; it != samples_.begin();) {
        --it;
        if (it->t < newest.t - window && n >= 2) break;
        st += it->t;
        sx += it->eye;
        n += 1;
    }
    if (n < 2) return newest.eye;
    const double mt = st / n;
    const Vec3 mx = sx / n;
    double stt = 0;
    Vec3 stx = Vec3::Zero();
    int k = 0;
    for (auto it = last; it != samples_.begin() && k < int(n); ++k) {
        --it;
        stt += (it->t - mt) * (it->t - mt);
        stx += (it->t - mt) * (it->eye - mx);
    }
    const Vec3 velocity = stt > 0 ? Vec3(stx / stt) : Vec3::Zero();
    const double target = now + latency;
    return newest.eye + velocity * (target - newest.t);
}

}  // namespace compdisp::render
