#include <algorithm>
#include <cmath>
#include <filesystem>

#include "apps/compdisp/commands.h"
#include "core/color.h"
#include "core/image_io.h"
#include "perception/colormap.h"
#include "perception/metrics.h"

namespace compdisp::cli {

namespace fs = std::filesystem;

namespace {
struct CompareArgs {
    std::string reference, test, error_map;
    std::vector<std::string> metrics;
    double ppd = 67.02;
    double peak = 0;  // 0: not given
    bool json = false;
};

void validate(const CompareArgs& a) {
    for (const auto& m : a.metrics) {
        const auto known = known_metrics();
        if (std::find(known.begin(), known.end(), m) == known.end()) {
            std::string list;
            for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
            throw_user_error("", "--metrics", list, m, "unknown metric");
        }
    }
    if (!a.error_map.empty()) {
        const std::string ext = fs::path(a.error_map).extension().string();
        if (ext != ".png" && ext != ".exr")
            throw_user_error(a.error_map, "--error-map", ".png (colour map) or .exr (raw values)", ext.empty() ? "no extension" : ext,
                             "unsupported error map format");
    }
}

std::string format_metric(const Json& v) {
    const double d = v.get<double>();
    if (std::isinf(d)) return "inf (identical)";
    return fmt::format("{:.6g}", d);
}
}  // namespace

void add_compare_command(CLI::App& app, const GlobalOptions&) {
    auto a = std::make_shared<CompareArgs>();
    auto* cmd = app.add_subcommand("compare", "Metrics between a reference and a test image");
    cmd->add_option("reference", a->reference, "Reference image")->required();
    cmd->add_option("test", a->test, "Test image")->required();
    cmd->add_option("--metrics,--metric", a->metrics,
                    "Metrics (comma-separated; snake_case or kebab-case): psnr, ssim, flip, pu21_psnr, pu21_ssim, jnd; "
                    "default psnr, ssim, flip")
        ->delimiter(',')
        ->transform([](std::string m) {  // the metrics' internal names are kebab-case
            std::replace(m.begin(), m.end(), '_', '-');
            return m;
        });
    cmd->add_option("--ppd", a->ppd, "Viewer's pixels per degree for FLIP")->check(CLI::Range(1.0, 1000.0));
    cmd->add_option("--peak", a->peak, "Display peak luminance in cd/m2 for PU21/JND metrics (default: 100 for display-encoded images)")
        ->check(CLI::Range(0.1, 10000.0));
    cmd->add_flag("--json", a->json, "Print the metrics as JSON");
    cmd->add_option("--error-map", a->error_map, "Write the FLIP error map (.png heat map or .exr values)");
    cmd->callback([a] {
        validate(*a);
        const Image ref = read_image(a->reference), test = read_image(a->test);
        require_same_shape(ref, test, a->reference, a->test);
        if (ref.encoding() != test.encoding())
            throw_user_error(a->test, "encoding", "the reference's encoding (" + to_string(ref.encoding()) + ")",
                             to_string(test.encoding()), "cannot compare a display-encoded with a linear image");
        CompareOptions opts;
        if (!a->metrics.empty()) opts.metrics = a->metrics;
        if (!a->error_map.empty() && std::find(opts.metrics.begin(), opts.metrics.end(), "flip") == opts.metrics.end())
            opts.metrics.push_back("flip");
        opts.pixels_per_degree = a->ppd;
        if (a->peak > 0) opts.peak_nits = a->peak;
        const CompareResult r = compare_images(ref, test, opts);
        if (!a->error_map.empty()) {
            if (fs::path(a->error_map).extension() == ".exr") write_exr(a->error_map, *r.flip_map, ExrPixelType::float32);
            else write_png(a->error_map, colourize_error_map(*r.flip_map), 8);
        }
        if (a->json) {
            Json out = {{"reference", a->reference}, {"test", a->test}, {"metrics", r.metrics}, {"ppd", a->ppd}};
            if (opts.peak_nits) out["peak_nits"] = *opts.peak_nits;
            // JSON has no infinity: identical images report PSNR as null with "identical": true.
            for (auto& [k, v] : out["metrics"].items())
                if (v.is_number() && std::isinf(v.get<double>())) { v = nullptr; out["identical"] = true; }
            fmt::print("{}\n", out.dump(2));
        } else {
            for (const auto& name : opts.metrics) fmt::print("{:<10} {}\n", name, format_metric(r.metrics[name]));
        }
    });
}

}  // namespace compdisp::cli
