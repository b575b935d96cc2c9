#include "displays/filmic/pipeline.h"

#include <chrono>

#include "core/parallel.h"
#include "displays/filmic/grade.h"
#include "displays/filmic/lens.h"
#include "displays/filmic/math.h"

namespace compdisp::filmic {

void quantize_to_half(Image& img) {
    float* d = img.data();
    parallel_for_chunks(0, std::int64_t(img.value_count()), 1 << 15, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t i = b; i < e; ++i) d[i] = to_half_precision(d[i]);
    });
}

CodeImage encode_codes(const Image& display, const OutputParams& out) {
    Image enc(display.width(), display.height(), 3);
    const float* s = display.data();
    float* e = enc.data();
    parallel_for_chunks(0, std::int64_t(enc.value_count()), 1 << 14, [&](std::int64_t b, std::int64_t end) {
        for (std::int64_t i = b; i < end; ++i) e[i] = encode_output(s[i], out.transfer);
    });
    return quantize(enc, out.bits);
}

namespace {

// Runs one stage, times it, rounds the buffer to half and keeps a copy if asked.
class StageRunner {
public:
    StageRunner(PipelineResult& r, bool half, bool keep) : r_(r), half_(half), keep_(keep) {}

    template <class F>
    void operator()(const char* name, Image& buf, bool display_referred, F&& stage) {
        const auto t0 = std::chrono::steady_clock::now();
        stage();
        if (half_) quantize_to_half(buf);
        r_.timing_ms[name] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        if (keep_) r_.stages.push_back({name, buf, display_referred});
    }

private:
    PipelineResult& r_;
    bool half_, keep_;
};

}  // namespace

PipelineResult run_pipeline(const Image& color, const Image& depth, const Image& motion, const FilmicParams& p,
                            bool keep_stages) {
    PipelineResult r;
    StageRunner stage(r, p.half_buffers, keep_stages);
    CD_ASSERT(color.channels() == 3, "the filmic stack works on RGB, got {} channels", color.channels());
    Image buf = color;
    stage("input", buf, false, [] {});
    const bool dof = p.dof.enabled && p.dof.method != DofMethod::pinhole;
    if (dof) stage("depth_of_field", buf, false, [&] { buf = depth_of_field(buf, depth, p.camera, p.dof, &r.dof); });
    r.optical = buf;
    // Motion blur after the lens blur (the shutter integrates the lens's image),
    // before chromatic aberration moves the channels off the depth and motion
    // they were rendered with, and before flare and the tone curve (it averages light).
    if (p.motion.enabled)
        stage("motion_blur", buf, false,
              [&] { buf = motion_blur(buf, depth, motion, p.content.fps, p.motion, &r.motion); });
    if (p.lens.chromatic) stage("chromatic_aberration", buf, false, [&] { chromatic_aberration(buf, p.lens); });
    if (p.lens.vignette > 0) stage("vignette", buf, false, [&] { vignette(buf, p.lens, p.camera); });
    if (p.flare.enabled) stage("lens_flare", buf, false, [&] { lens_flare(buf, p.flare, &r.flare); });
    // The tone curve always runs (a display needs [0, 1]); `enabled: false` is the plain clamp.
    GradeParams grade = p.grade;
    if (!grade.enabled) {
        grade = GradeParams{};
        grade.curve = ToneCurve::clamp;
    }
    stage("tone_and_grade", buf, true, [&] { tone_and_grade(buf, grade, p.output.transfer); });
    if (p.grain.enabled && p.grain.intensity > 0)
        stage("film_grain", buf, true, [&] { film_grain(buf, p.grain, p.output.transfer); });
    const auto t0 = std::chrono::steady_clock::now();
    r.codes = encode_codes(buf, p.output);
    r.timing_ms["encode"] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    r.display = std::move(buf);
    return r;
}

}  // namespace compdisp::filmic
