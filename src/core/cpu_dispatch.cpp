#include "core/cpu_dispatch.h"

#include <algorithm>
#include <atomic>
#include <cstdlib>

namespace compdisp::core {
namespace {

#if defined(__x86_64__) || defined(__i386__)
#define COMPDISP_DISPATCH_X86 1
#endif

constexpr int kFeatures = static_cast<int>(CpuFeature::avx512vbmi) + 1;

struct Cpu {
    bool has[kFeatures] = {};
    SimdLevel level = SimdLevel::portable;
};

// Read once. __builtin_cpu_init first: this may run from another file's static
// initializer, before the runtime has read the CPU model.
const Cpu& cpu() {
    static const Cpu c = [] {
        Cpu r;
#ifdef COMPDISP_DISPATCH_X86
        __builtin_cpu_init();
        const bool v[kFeatures] = {bool(__builtin_cpu_supports("avx2")),     bool(__builtin_cpu_supports("fma")),
                           bool(__builtin_cpu_supports("bmi")),      bool(__builtin_cpu_supports("bmi2")),
                           bool(__builtin_cpu_supports("avx512f")),  bool(__builtin_cpu_supports("avx512bw")),
                           bool(__builtin_cpu_supports("avx512vl")), bool(__builtin_cpu_supports("avx512dq")),
                           bool(__builtin_cpu_supports("avx512vbmi"))};
        std::copy(std::begin(v), std::end(v), r.has);
        const bool avx2 = v[0] && v[1] && v[2] && v[3];
        const bool avx512 = avx2 && v[4] && v[5] && v[6] && v[7];
        r.level = avx512 ? SimdLevel::avx512 : avx2 ? SimdLevel::avx2 : SimdLevel::portable;
#endif
        return r;
    }();
    return c;
}

// The cap of the live ScopedSimdLimit objects (avx512 = none).
std::atomic<int> g_cap{static_cast<int>(SimdLevel::avx512)};

}  // namespace

bool cpu_has(CpuFeature f) { return cpu().has[static_cast<int>(f)]; }

SimdLevel cpu_simd_level() { return cpu().level; }

SimdLevel limit_by_environment(SimdLevel cpu_level, bool no_avx2, bool no_avx512) {
    SimdLevel cap = no_avx2 ? SimdLevel::portable : no_avx512 ? SimdLevel::avx2 : SimdLevel::avx512;
    return std::min(cpu_level, cap);
}

SimdLevel environment_simd_level() {
    // Read once: the level must not change under a running program (kernels
    // chosen per call would otherwise mix forms if the environment changed).
    static const SimdLevel level = limit_by_environment(cpu_simd_level(), std::getenv("COMPDISP_NO_AVX2") != nullptr,
                                                        std::getenv("COMPDISP_NO_AVX512") != nullptr);
    return level;
}

SimdLevel simd_level() {
    return std::min(environment_simd_level(), static_cast<SimdLevel>(g_cap.load(std::memory_order_relaxed)));
}

const char* simd_level_name(SimdLevel l) {
    switch (l) {
        case SimdLevel::portable: return "portable";
        case SimdLevel::avx2: return "avx2";
        case SimdLevel::avx512: return "avx512";
    }
    return "?";
}

ScopedSimdLimit::ScopedSimdLimit(SimdLevel cap) : previous_(g_cap.load()) {
    g_cap.store(std::min(previous_, static_cast<int>(cap)));
}

ScopedSimdLimit::~ScopedSimdLimit() { g_cap.store(previous_); }

}  // namespace compdisp::core
