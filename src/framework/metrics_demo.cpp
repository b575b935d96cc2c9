#include <chrono>
#include <cmath>

#include "core/color.h"
#include "core/image_io.h"
#include "core/quantize.h"
#include "core/test_patterns.h"
#include "framework/registry.h"
#include "perception/colormap.h"
#include "perception/filter.h"
#include "perception/metrics.h"
#include "perception/pu21.h"

namespace compdisp {

namespace fs = std::filesystem;

void metrics_demo(DemoContext& ctx) {
    const int w = ctx.quick ? 256 : 640, h = ctx.quick ? 144 : 360;
    const double peak = 200.0;  // cd/m² of the simulated SDR display
    ctx.progress("metrics demo", 0.0);

    // The intent: a smooth scene in linear light, shown as sRGB on a 200 cd/m² display.
    const Image scene = smooth_scene_image(w, h);
    Image reference = from_linear(scene, Encoding::srgb);

    struct Variant { std::string name, label; Image shown; std::optional<CodeImage> signal; double bits = 0; };
    std::vector<Variant> variants;
    for (int bits : {4, 5, 6, 8}) {
        CodeImage codes = quantize(reference, bits);
        Image shown = dequantize(codes, Encoding::srgb);
        variants.push_back({fmt::format("quantized_{}bit", bits), fmt::format("{}-bit panel (rounding)", bits),
                            std::move(shown), std::move(codes), double(bits)});
    }
    const auto blur = gaussian_kernel(1.5, 5);
    variants.push_back({"blur", "Gaussian blur, sigma 1.5 px", convolve_separable(reference, blur, blur), {}, 0});
    Image noisy = add_uniform_noise(reference, 0.03f, 7);
    for (float& v : noisy.values()) v = std::clamp(v, 0.0f, 1.0f);
    variants.push_back({"noise", "uniform noise, +-3% of full scale", std::move(noisy), {}, 0});

    const fs::path sig = ctx.output.signals() / "metrics", per = ctx.output.perceived() / "metrics";
    fs::create_directories(sig);
    fs::create_directories(per);
    write_png(per / "reference.png", reference, 8);

    ReportSection& section = ctx.report.add_section("Metrics on built-in synthetic images");
    section.paragraph(fmt::format(
        "A smooth synthetic scene ({}x{}) is shown on a simulated {} cd/m² sRGB display (gain-gamma-offset, "
        "gamma 2.2, 1000:1) and degraded by quantization to panel bit depths, blur and noise. Each variant is "
        "scored against the 8-bit-exact intent with every metric of compdisp; FLIP at 67 pixels per degree. "
        "Display families add their own sections beside this one.",
        w, h, peak));

    CompareOptions opts;
    opts.metrics = known_metrics();
    opts.peak_nits = peak;
    Table table{{"variant", "PSNR (dB)", "SSIM", "FLIP", "PU21-PSNR (dB)", "PU21-SSIM", "mean |ΔJND|", "time (ms)"}, {}};
    PlotSeries psnr_series{"PSNR (sRGB values)", {}, {}}, pu_series{"PU21-PSNR", {}, {}};
    std::vector<Figure> figures{{"perceived/metrics/reference.png", "intent"}};
    for (std::size_t i = 0; i < variants.size(); ++i) {
        Variant& v = variants[i];
        const auto t0 = std::chrono::steady_clock::now();
        CompareResult r = compare_images(reference, v.shown, opts);
        const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        const Json& m = r.metrics;
        table.rows.push_back({v.label, format_number(m["psnr"]), format_number(m["ssim"]), format_number(m["flip"]),
                              format_number(m["pu21-psnr"]), format_number(m["pu21-ssim"]), format_number(m["jnd"]),
                              format_number(ms, 3)});
        section.data()["variants"][v.name] = m;
        if (v.signal) {
            write_png(sig / (v.name + ".png"), *v.signal);
            psnr_series.x.push_back(v.bits);
            psnr_series.y.push_back(m["psnr"].get<double>());
            pu_series.x.push_back(v.bits);
            pu_series.y.push_back(m["pu21-psnr"].get<double>());
        }
        write_exr(per / (v.name + ".exr"), to_absolute(v.shown, peak));
        write_png(per / (v.name + ".png"), v.shown, 8);
        write_png(per / (v.name + "_flip.png"), colourize_error_map(*r.flip_map), 8);
        if (v.name == "quantized_4bit" || v.name == "noise") {
            figures.push_back({"perceived/metrics/" + v.name + ".png", v.label});
            figures.push_back({"perceived/metrics/" + v.name + "_flip.png", "FLIP error map, " + v.label});
        }
        ctx.progress("metrics demo", double(i + 1) / double(variants.size()));
    }
    section.table(std::move(table));
    section.figures(std::move(figures));
    section.plot(Plot{"Quality vs panel bit depth (rounding only)", "panel bits", "dB", {psnr_series, pu_series}});
    section.data()["display"] = {{"peak_nits", peak}, {"contrast", 1000}, {"gamma", 2.2}};
    section.data()["size"] = {w, h};
}

}  // namespace compdisp
