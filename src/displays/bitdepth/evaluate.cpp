#include "displays/bitdepth/evaluate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "core/color.h"
#include "core/image_io.h"
#include "core/parallel.h"
#include "core/sequence.h"
#include "core/test_patterns.h"
#include "displays/bitdepth/family.h"
#include "displays/bitdepth/mixing.h"
#include "perception/gsdf.h"
#include "perception/observer.h"

namespace compdisp::bitdepth {

namespace fs = std::filesystem;

Content full_ramp(int bits, int height) {
    const int n = 1 << bits;
    Content c{fmt::format("ramp{}", bits), fmt::format("{}-bit full ramp", bits), {}, true};
    CodeImage img(n, height, 1, bits);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < n; ++x) img.at(x, y, 0) = std::uint16_t(x);
    c.frames.push_back(std::move(img));
    return c;
}

Content dark_ramp(int bits, int columns_per_code, int codes, int height) {
    Content c{fmt::format("dark_ramp{}", bits), fmt::format("{}-bit dark ramp (codes 0-{})", bits, codes - 1), {}, true};
    CodeImage img(codes * columns_per_code, height, 1, bits);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < img.width(); ++x) img.at(x, y, 0) = std::uint16_t(x / columns_per_code);
    c.frames.push_back(std::move(img));
    return c;
}

Content smooth_gradient(int bits, int width, int height) {
    Content c{fmt::format("gradient{}", bits), fmt::format("{}-bit smooth scene", bits), {}, false};
    // The scene is linear light; content codes are display-encoded (gamma 2.2 drive values).
    Image scene = smooth_scene_image(width, height);
    for (float& v : scene.values()) v = gamma_encode(v, 2.2f);
    c.frames.push_back(quantize(scene, bits));
    return c;
}

Content load_content(const fs::path& source, const BitDepthDisplay& d) {
    const ImageSequence seq = load_sequence(source, d.content_hz);
    Content c{source.stem().string(), source.filename().string(), {}, false};
    for (const Image& f : seq.frames) {
        Image norm = f;
        if (f.encoding() == Encoding::linear) {
            // Float files hold display drive values in [0, 1] here (the content's code values, normalized).
            for (float v : norm.values())
                if (v < 0.0f || v > 1.0f)
                    throw_user_error(source.string(), "pixel values", "[0, 1] (normalized N-bit code values)",
                                     fmt::format("{}", v), "content values out of range");
        }
        c.frames.push_back(quantize(norm.channels() == 4 ? norm.channel(0) : norm, d.content_bits));
    }
    return c;
}

double code_of(double nits, const std::vector<double>& table) {
    if (nits <= table.front()) return 0.0;
    if (nits >= table.back()) return double(table.size() - 1);
    const auto it = std::upper_bound(table.begin(), table.end(), nits);
    const int hi = int(it - table.begin()), lo = hi - 1;
    return lo + (nits - table[lo]) / (table[hi] - table[lo]);
}

Image to_luminance(const CodeImage& codes, const std::vector<double>& table) {
    Image img(codes.width(), codes.height(), codes.channels());
    img.set_nits_per_unit(1.0f);
    const std::uint16_t* c = codes.data();
    float* o = img.data();
    parallel_for_chunks(0, std::int64_t(codes.value_count()), 1 << 16, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t i = b; i < e; ++i) o[i] = float(table[c[i]]);
    });
    return img;
}

namespace {

// Mean |a - b| / (local N-bit step), in LSBs.
double mean_error_lsb(const Image& a, const Image& target, const CodeImage& codes, const LuminanceTables& t) {
    double sum = 0;
    for (std::size_t i = 0; i < a.value_count(); ++i)
        sum += std::abs(double(a.data()[i]) - double(target.data()[i])) / t.content_step(codes.data()[i]);
    return a.value_count() ? sum / double(a.value_count()) : 0.0;
}

std::vector<double> column_means(const Image& img) {
    std::vector<double> m(img.width(), 0.0);
    for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x) m[x] += img.at(x, y, 0);
    for (double& v : m) v /= img.height();
    return m;
}

}  // namespace

ObserverParams observer_params(const BitDepthDisplay& d, double pursuit) {
    ObserverParams p;
    p.filter = d.observer.filter == "exponential" ? TemporalFilter::exponential : TemporalFilter::box;
    if (d.observer.tau_ms > 0) p.tau_s = d.observer.tau_ms / 1000.0;
    p.pixels_per_degree = d.pixels_per_degree;
    p.pursuit_px_per_frame = pursuit;
    p.spatial_pooling = true;
    return p;
}

Image time_average(const std::vector<Image>& light, const BitDepthDisplay& d) {
    ObserverParams time_only = observer_params(d, 0.0);
    time_only.filter = TemporalFilter::box;
    time_only.spatial_pooling = false;
    return integrate_subframes(light, d.refresh_hz, time_only);
}

std::vector<double> ramp_profile(const Image& nits, const std::vector<double>& content_table) {
    std::vector<double> profile;
    for (double v : column_means(nits)) profile.push_back(code_of(v, content_table));
    return profile;
}

const std::vector<MetricColumn>& metric_columns(bool ramp) {
    static const std::vector<MetricColumn> image_cols = {
        {"pixel_error_lsb", "time-avg error (LSB)", false}, {"pooled_error_lsb", "perceived error (LSB)", false},
        {"jnd_error", "perceived error (JND)", false},      {"csf_noise", "CSF noise", false},
        {"flicker", "flicker energy", false},               {"pursuit_error_lsb", "pursuit error (LSB)", false},
        {"ms_per_subframe", "ms / sub-frame", false}};
    static const std::vector<MetricColumn> ramp_cols = [] {
        std::vector<MetricColumn> c = {{"ramp_error_lsb", "ramp error (LSB)", false}, {"levels", "levels", true}};
        c.insert(c.end(), image_cols.begin(), image_cols.end());
        return c;
    }();
    return ramp ? ramp_cols : image_cols;
}

// --- the verbs ---------------------------------------------------------------

Family::Stream Family::start_stream(const Params& d) { return Stream{std::make_shared<SubframeGenerator>(d)}; }

// The frames of `content` as content frames `first`, `first` + 1, ...: the
// sub-frames are numbered from the sequence's first, so patterns stay
// continuous across frames (and across the frames of a streamed sequence).
Family::Signals Family::generate_next(const Content& content, const Params& d, Stream& stream, std::size_t first) {
    SubframeGenerator& gen = *stream.generator;
    const int k = gen.subframes_per_frame();
    Signals s;
    s.subframes_per_frame = k;
    s.refresh_hz = d.refresh_hz;
    s.ramp = content.ramp;
    s.subframes.reserve(content.frames.size() * std::size_t(k));
    double seconds = 0;
    for (std::size_t fi = 0; fi < content.frames.size(); ++fi) {
        const CodeImage& codes = content.frames[fi];
        const auto t0 = std::chrono::steady_clock::now();
        gen.set_frame(codes);  // the generator reads `codes` until the next set_frame
        for (int j = 0; j < k; ++j) {
            CodeImage sf(codes.width(), codes.height(), codes.channels(), d.panel_bits);
            gen.generate(std::int64_t(first + fi) * k + j, sf);
            s.subframes.push_back(std::move(sf));
        }
        seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    s.generate_ms = 1000.0 * seconds;
    return s;
}

Family::Signals Family::generate(const Content& content, const Params& d) {
    Stream stream = start_stream(d);
    return generate_next(content, d, stream, 0);
}

Family::Perceived Family::simulate(const Signals& s, const Params& d) {
    const LuminanceTables tables = LuminanceTables::make(d);
    const int k = s.subframes_per_frame;
    const ObserverParams seen = observer_params(d, 0.0);
    const ObserverParams pursuing = observer_params(d, d.observer.pursuit_px_per_frame);
    Perceived q;
    for (int fi = 0; fi < s.frames(); ++fi) {
        FramePercept f;
        for (int j = 0; j < k; ++j) f.light.push_back(to_luminance(s.subframes[std::size_t(fi) * k + j], tables.panel));
        f.time_average = time_average(f.light, d);
        f.percept = integrate_subframes(f.light, d.refresh_hz, seen);
        f.pursuit = integrate_subframes(f.light, d.refresh_hz, pursuing);
        q.frames.push_back(std::move(f));
    }
    return q;
}

Metrics Family::evaluate(const Perceived& q, const Content& content, const Params& d, EvalMode mode) {
    if (q.frames.size() != content.frames.size())
        throw std::invalid_argument("bitdepth::Family::evaluate: percept and content differ in frame count");
    const LuminanceTables tables = LuminanceTables::make(d);
    const int k = d.subframes_per_frame();
    const bool full = mode == EvalMode::full;
    const ObserverParams seen = observer_params(d, 0.0);
    const ObserverParams pursuing = observer_params(d, d.observer.pursuit_px_per_frame);
    Metrics m = Json::object();
    double sums[6] = {0};  // per-frame metric sums, averaged at the end
    const int frames = int(content.frames.size());
    for (int fi = 0; fi < frames; ++fi) {
        const CodeImage& codes = content.frames[fi];
        const FramePercept& f = q.frames[fi];
        const Image& time_avg = f.time_average;
        const Image& percept = f.percept;
        // The target as the same observer sees it: K identical sub-frames.
        const Image target = to_luminance(codes, tables.content);
        const std::vector<Image> target_frames(std::size_t(k), target);
        const Image target_seen = integrate_subframes(target_frames, d.refresh_hz, seen);
        const double mean_nits = compute_stats(target).mean;

        sums[0] += mean_error_lsb(time_avg, target, codes, tables);
        sums[1] += mean_error_lsb(percept, target_seen, codes, tables);
        double jnd = 0;
        for (std::size_t i = 0; i < percept.value_count(); ++i)
            jnd += std::abs(gsdf_jnd(percept.data()[i]) - gsdf_jnd(target_seen.data()[i]));
        sums[2] += jnd / double(std::max<std::size_t>(1, percept.value_count()));
        if (full) {
            sums[3] += csf_weighted_noise(time_avg, target, d.pixels_per_degree, std::max(mean_nits, 0.01));
            FlickerParams flicker;
            flicker.pixels_per_degree = d.pixels_per_degree;  // neighbours' complementary phases cancel within the eye's blur
            sums[4] += flicker_energy(f.light, d.refresh_hz, std::max(mean_nits, 0.01), flicker);
            const Image target_pursuit = integrate_subframes(target_frames, d.refresh_hz, pursuing);
            sums[5] += mean_error_lsb(f.pursuit, target_pursuit, codes, tables);
        }

        if (content.ramp && fi == 0) {
            // Per plateau (the run of columns sharing one target code), averaged
            // over the plateau: what a viewer pools of a uniform band.
            const auto avg = column_means(time_avg), tgt = column_means(target);
            std::vector<double> plateau_seen, plateau_target;
            double err = 0, max_err = 0;
            for (std::size_t x0 = 0; x0 < avg.size();) {
                std::size_t x1 = x0 + 1;
                while (x1 < avg.size() && codes.at(int(x1), 0, 0) == codes.at(int(x0), 0, 0)) ++x1;
                double a = 0, t = 0;
                for (std::size_t x = x0; x < x1; ++x) { a += avg[x]; t += tgt[x]; }
                a /= double(x1 - x0);
                t /= double(x1 - x0);
                const double e = std::abs(a - t) / tables.content_step(codes.at(int(x0), 0, 0));
                err += e;
                max_err = std::max(max_err, e);
                plateau_seen.push_back(code_of(a, tables.content));
                plateau_target.push_back(code_of(t, tables.content));
                x0 = x1;
            }
            m["ramp_error_lsb"] = err / double(plateau_seen.size());
            m["max_ramp_error_lsb"] = max_err;
            // Distinct monotone levels: one value per plateau, a new level per rise of half an N-bit step.
            m["levels"] = count_distinct_levels(plateau_seen, 0.5);
            m["ideal_levels"] = count_distinct_levels(plateau_target, 0.5);
        }
    }
    const char* keys[6] = {"pixel_error_lsb", "pooled_error_lsb", "jnd_error", "csf_noise", "flicker", "pursuit_error_lsb"};
    for (int i = 0; i < (full ? 6 : 3); ++i) m[keys[i]] = sums[i] / frames;
    m["subframes_per_frame"] = k;
    return m;
}

}  // namespace compdisp::bitdepth
