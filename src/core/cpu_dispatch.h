// The one place that decides which vector forms run. Hot loops keep an AVX2 and
// an AVX-512 form beside the portable one (docs/architecture.md, "Vector forms");
// each asks simd_level() here instead of reading the CPU or the environment.
//
// What each level means, read once from the CPU:
//   avx2:   AVX2 + FMA + BMI1 + BMI2 (every form compiled for "avx2,fma" or with BMI2)
//   avx512: the avx2 set + AVX-512 F, BW, VL, DQ
// A form that needs more (the error-diffusion lane kernel: AVX-512 VBMI) asks
// cpu_has(CpuFeature::...) besides the level.
//
// Environment (read once, at the first query; set it before the process starts):
//   COMPDISP_NO_AVX2    set (to any value, even empty) -> portable forms only
//                       (turns AVX-512 off too: the AVX-512 forms are checked against AVX2 ones)
//   COMPDISP_NO_AVX512  set -> at most the AVX2 forms
// Tests lower the level in-process with ScopedSimdLimit instead of setenv.
#pragma once

namespace compdisp::core {

enum class SimdLevel { portable = 0, avx2 = 1, avx512 = 2 };  // ordered: a higher level includes the lower

enum class CpuFeature { avx2, fma, bmi1, bmi2, avx512f, avx512bw, avx512vl, avx512dq, avx512vbmi };
bool cpu_has(CpuFeature f);  // what the CPU reports (no environment, no limit); false off x86

SimdLevel cpu_simd_level();  // the highest level the CPU has
// cpu limited by the two variables' presence (the rule above); pure, for tests.
SimdLevel limit_by_environment(SimdLevel cpu, bool no_avx2, bool no_avx512);
SimdLevel environment_simd_level();  // cpu_simd_level() limited by the environment as read once
// The level the vector forms use now: environment_simd_level(), lowered by any
// live ScopedSimdLimit. Cheap (one atomic load), so callers ask at each call
// rather than caching it: a cached answer would ignore the scoped limit.
SimdLevel simd_level();
inline bool simd_enabled(SimdLevel l) { return simd_level() >= l; }

const char* simd_level_name(SimdLevel l);  // "portable", "avx2", "avx512"

// Caps simd_level() for the whole process while it lives (nested limits only
// lower it further); the destructor restores the previous cap. For tests that
// run every form in one process. Not for use while other threads query the level
// for work that must be consistent across a call.
class ScopedSimdLimit {
public:
    explicit ScopedSimdLimit(SimdLevel cap);
    ~ScopedSimdLimit();
    ScopedSimdLimit(const ScopedSimdLimit&) = delete;
    ScopedSimdLimit& operator=(const ScopedSimdLimit&) = delete;

private:
    int previous_;
};

}  // namespace compdisp::core
