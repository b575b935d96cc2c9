// Error diffusion against a plain textbook implementation, for every vector form
// of the library (portable, AVX2, AVX-512 lanes: each where the CPU has it, chosen
// with core::ScopedSimdLimit), every kernel, raster and serpentine order.
//
// The reference follows error_diffusion.h's definition: linear light, the target
// clamped to [levels.front(), levels.back()] first (NaN -> front), the nearest
// level with ties going down, error leaving the image dropped, row 0 left to right
// (serpentine: odd rows right to left, the kernel mirrored). It is written in the
// "pull" form (a pixel sums the shares its visited neighbours sent it), which is
// the textbook "push" form with the additions in an order fixed by the pixel
// instead of by the scan; float addition is not associative, so to compare bits
// the reference adds in the library's order (target, then the taps onto later
// rows in table order, then the same-row share w1·e[x-1] + w2·e[x-2]) and with a
// fused multiply-add where the form has one (AVX2 and AVX-512; the portable form
// has none). With that, the promise is the same codes, and equality is exact
// (on images this small another order would rarely move a code, but exactness
// should not rest on that).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "core/cpu_dispatch.h"
#include "displays/bitdepth/error_diffusion.h"

namespace compdisp::bitdepth {
namespace {

// The published kernels for a left-to-right row: num/den of the error goes to
// (x + dx, y + dy). Atkinson spreads 6/8 (the rest is dropped by design).
struct Tap {
    int dx, dy, num;
};
struct Kernel {
    DiffusionKernel id;
    int den;
    std::vector<Tap> taps;
};
const std::vector<Kernel> kKernels = {
    {DiffusionKernel::floyd_steinberg, 16, {{1, 0, 7}, {-1, 1, 3}, {0, 1, 5}, {1, 1, 1}}},
    {DiffusionKernel::sierra_lite, 4, {{1, 0, 2}, {-1, 1, 1}, {0, 1, 1}}},
    {DiffusionKernel::jarvis_judice_ninke, 48, {{1, 0, 7}, {2, 0, 5}, {-2, 1, 3}, {-1, 1, 5}, {0, 1, 7}, {1, 1, 5},
                                                {2, 1, 3}, {-2, 2, 1}, {-1, 2, 3}, {0, 2, 5}, {1, 2, 3}, {2, 2, 1}}},
    {DiffusionKernel::stucki, 42, {{1, 0, 8}, {2, 0, 4}, {-2, 1, 2}, {-1, 1, 4}, {0, 1, 8}, {1, 1, 4},
                                   {2, 1, 2}, {-2, 2, 1}, {-1, 2, 2}, {0, 2, 4}, {1, 2, 2}, {2, 2, 1}}},
    {DiffusionKernel::atkinson, 8, {{1, 0, 1}, {2, 0, 1}, {-1, 1, 1}, {0, 1, 1}, {1, 1, 1}, {0, 2, 1}}},
};

// The float weights as the library rounds them: num/den for the same row, num·(1/den)
// for later rows. They differ by one ulp for 5/48 and 7/48 (Jarvis–Judice–Ninke).
float same_row_w(const Kernel& k, int dx) {
    for (const Tap& t : k.taps)
        if (t.dy == 0 && t.dx == dx) return float(t.num) / float(k.den);
    return 0.0f;
}
float later_row_w(const Kernel& k, const Tap& t) { return float(t.num) * (1.0f / float(k.den)); }

template <bool Fma>
CodeImage reference(const Image& t, const std::vector<float>& lv, const Kernel& k, bool serpentine) {
    const int w = t.width(), h = t.height(), nc = t.channels();
    CodeImage out(w, h, nc, std::countr_zero(lv.size()));
    std::vector<float> err(std::size_t(w) * std::size_t(h) * std::size_t(nc), 0.0f);  // error left at each value
    const auto madd = [](float a, float b, float c) { return Fma ? std::fma(a, b, c) : a * b + c; };
    const auto dir = [&](int y) { return serpentine && (y & 1) ? -1 : 1; };
    const auto e = [&](int x, int y, int c) {
        return x < 0 || x >= w || y < 0 ? 0.0f : err[(std::size_t(y) * std::size_t(w) + std::size_t(x)) * std::size_t(nc) + std::size_t(c)];
    };
    const float w1 = same_row_w(k, 1), w2 = same_row_w(k, 2);
    for (int y = 0; y < h; ++y)
        for (int i = 0; i < w; ++i) {
            const int d = dir(y), x = d > 0 ? i : w - 1 - i;
            for (int c = 0; c < nc; ++c) {
                float v = t.at(x, y, c);
                v = v > lv.front() ? v : lv.front();  // NaN -> front
                v = v < lv.back() ? v : lv.back();
                for (const Tap& tp : k.taps)  // a neighbour (x', y - dy) sent to x' + dx·(its row's direction)
                    if (tp.dy > 0) v = madd(later_row_w(k, tp), e(x - tp.dx * dir(y - tp.dy), y - tp.dy, c), v);
                v = v + madd(w1, e(x - d, y, c), w2 * e(x - 2 * d, y, c));
                std::size_t b = 0;  // nearest level, ties down: midpoints (in float, as the library) below v
                while (b + 1 < lv.size() && v > 0.5f * (lv[b] + lv[b + 1])) ++b;
                err[(std::size_t(y) * std::size_t(w) + std::size_t(x)) * std::size_t(nc) + std::size_t(c)] = v - lv[b];
                out.data()[(std::size_t(y) * std::size_t(w) + std::size_t(x)) * std::size_t(nc) + std::size_t(c)] =
                    static_cast<std::uint16_t>(b);
            }
        }
    return out;
}

std::vector<float> gamma_levels(int bits, double gamma) {
    std::vector<float> l(std::size_t(1) << bits);
    for (std::size_t i = 0; i < l.size(); ++i) l[i] = float(std::pow(double(i) / double(l.size() - 1), gamma));
    return l;
}

// Ramps (a horizontal one per channel, offset), uniform noise with values outside
// [0, 1] and NaN (the clamp), on odd shapes: 1 and 3 channels (4 too), widths and
// heights that are not multiples of the vector steps (16 rows per AVX-512 vector).
std::vector<Image> images() {
    std::vector<Image> v;
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-0.05f, 1.05f);
    for (const auto& [w, h, c] : std::vector<std::array<int, 3>>{{37, 19, 1}, {37, 19, 3}, {1, 9, 3}, {9, 1, 1}, {67, 33, 4}}) {
        Image ramp(w, h, c), noise(w, h, c);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                for (int ch = 0; ch < c; ++ch) {
                    ramp.at(x, y, ch) = std::fmod(float(x + 5 * ch) / float(w) + 0.01f * float(y), 1.0f);
                    noise.at(x, y, ch) = (x * 7 + y * 3 + ch) % 97 == 0 ? std::numeric_limits<float>::quiet_NaN() : u(rng);
                }
        v.push_back(ramp);
        v.push_back(noise);
    }
    return v;
}

// The kernels above are the library's (positions and weights).
TEST(ErrorDiffusionReference, KernelsAreThePublishedOnes) {
    for (const Kernel& k : kKernels) {
        const std::vector<DiffusionTap> lib = diffusion_kernel_taps(k.id);
        ASSERT_EQ(lib.size(), k.taps.size());
        for (std::size_t i = 0; i < lib.size(); ++i) {
            EXPECT_EQ(lib[i].dx, k.taps[i].dx);
            EXPECT_EQ(lib[i].dy, k.taps[i].dy);
            EXPECT_EQ(lib[i].weight, float(k.taps[i].num) / float(k.den));
        }
    }
}

// Every form the machine can run, against the reference, code for code.
TEST(ErrorDiffusionReference, EveryFormGivesTheReferenceCodes) {
    using core::SimdLevel;
    const std::vector<Image> imgs = images();
    std::vector<std::string> ran;
    // Panel depths 8, 4 and 6 bits; raster order takes the AVX-512 lane kernel where it runs.
    for (const std::vector<float>& lv : {gamma_levels(8, 2.2), gamma_levels(4, 2.2), gamma_levels(6, 1.0)})
        for (const bool serpentine : {false, true})
            for (const SimdLevel level : {SimdLevel::portable, SimdLevel::avx2, SimdLevel::avx512}) {
                const core::ScopedSimdLimit limit(level);
                if (core::simd_level() != level) continue;           // the CPU (or COMPDISP_NO_AVX*) lacks it
                if (serpentine && level == SimdLevel::avx512) continue;  // serpentine has no lane form: the AVX2 one ran
                const std::string path = error_diffusion_path(lv, serpentine);
                ran.push_back(path);
                const bool fma = path != "baseline";  // AVX2 and the AVX-512 lanes fuse their multiply-adds
                for (const Kernel& k : kKernels)
                    for (std::size_t n = 0; n < imgs.size(); ++n) {
                        const Image& img = imgs[n];
                        CodeImage got(img.width(), img.height(), img.channels(), std::countr_zero(lv.size()));
                        error_diffuse(img, lv, {k.id, serpentine}, got);
                        const CodeImage want = fma ? reference<true>(img, lv, k, serpentine) : reference<false>(img, lv, k, serpentine);
                        std::size_t differ = 0;
                        for (std::size_t i = 0; i < got.value_count(); ++i) differ += got.data()[i] != want.data()[i];
                        EXPECT_EQ(differ, 0u) << path << ", " << lv.size() << " levels, " << (serpentine ? "serpentine" : "raster")
                                              << ", kernel " << int(k.id) << ", image " << n << " (" << img.width() << "x"
                                              << img.height() << "x" << img.channels() << ")";
                    }
            }
    // The portable form always runs; say which others did.
    EXPECT_NE(std::find(ran.begin(), ran.end(), "baseline"), ran.end());
    std::string seen;
    for (const std::string& p : ran) seen += p + " ";
    RecordProperty("forms", seen);
    std::cout << "[ forms    ] " << seen << "\n";
}

}  // namespace
}  // namespace compdisp::bitdepth
