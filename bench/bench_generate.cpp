// The kernel rate of the production path (bench/bench_production.sh): one
// family's generate on one frame, best of N, through the family contract, so
// that it is the same call run_sequence makes per frame (generate_next with a
// stream that lives across frames for hdr and bitdepth, generate for tonemap).
//
//   bench_generate FAMILY DISPLAY.json|default INPUT [--set PATH=VALUE]... [--repeat=N]
//
// Prints the best time in ms. FAMILY: tonemap, hdr, bitdepth.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/error.h"
#include "displays/bitdepth/family.h"
#include "displays/hdr/family.h"
#include "displays/tonemap/family.h"
#include "framework/family.h"

using namespace compdisp;

namespace {

struct Args {
    std::string family, display, input;
    std::vector<std::string> set;
    int repeat = 5;
};

template <class F>
double best_ms(const Args& a) {
    Config config = a.display == "default" ? Config::parse(F::info().default_display, "default display")
                                           : Config::load(a.display);
    for (const auto& s : a.set) config.apply_override(s);
    typename F::Params params = F::parse(config.root());
    config.require_all_keys_known();
    F::validate(params);
    ContentRequest request;
    request.path = a.input;
    const typename F::Content content = F::load_frame(request, params);
    auto stream = [&] {
        if constexpr (HasStream<F>) return F::start_stream(params);
        else return 0;
    }();
    double best = 1e30;
    for (int i = 0; i < a.repeat; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        typename F::Signals s = [&] {
            if constexpr (HasStream<F>) return F::generate_next(content, params, stream, std::size_t(i));
            else return F::generate(content, params);
        }();
        const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        best = std::min(best, ms);
        (void)s;
    }
    return best;
}

}  // namespace

int main(int argc, char** argv) {
    Args a;
    std::vector<std::string> positional;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--set" && i + 1 < argc) a.set.push_back(argv[++i]);
        else if (arg.rfind("--repeat=", 0) == 0) a.repeat = std::max(1, std::atoi(arg.c_str() + 9));
        else positional.push_back(arg);
    }
    if (positional.size() != 3) {
        std::fprintf(stderr, "usage: bench_generate tonemap|hdr|bitdepth DISPLAY.json|default INPUT "
                             "[--set PATH=VALUE]... [--repeat=N]\n");
        return 2;
    }
    a.family = positional[0], a.display = positional[1], a.input = positional[2];
    try {
        double ms = 0;
        if (a.family == "tonemap") ms = best_ms<tonemap::Family>(a);
        else if (a.family == "hdr") ms = best_ms<hdr::Family>(a);
        else if (a.family == "bitdepth") ms = best_ms<bitdepth::Family>(a);
        else {
            std::fprintf(stderr, "bench_generate: unknown family %s (tonemap, hdr, bitdepth)\n", a.family.c_str());
            return 2;
        }
        std::printf("%.3f\n", ms);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_generate: %s\n", e.what());
        return 1;
    }
    return 0;
}
