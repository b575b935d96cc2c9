#include "core/cpu_dispatch.h"

#include <algorithm>
#include <cstdlib>

#include <gtest/gtest.h>

namespace compdisp::core {
namespace {

using L = SimdLevel;

// The environment rule: COMPDISP_NO_AVX2 turns off AVX2 and AVX-512,
// COMPDISP_NO_AVX512 only AVX-512; neither raises a level above the CPU's.
TEST(CpuDispatch, EnvironmentRule) {
    for (const L cpu : {L::portable, L::avx2, L::avx512}) {
        EXPECT_EQ(limit_by_environment(cpu, false, false), cpu);
        EXPECT_EQ(limit_by_environment(cpu, true, false), L::portable);
        EXPECT_EQ(limit_by_environment(cpu, true, true), L::portable);
        EXPECT_EQ(limit_by_environment(cpu, false, true), cpu == L::portable ? L::portable : L::avx2);
    }
}

// The level in use is the CPU's limited by the environment as the process found
// it; setting a variable later changes nothing (read once).
TEST(CpuDispatch, EnvironmentReadOnce) {
    const L at_start = limit_by_environment(cpu_simd_level(), std::getenv("COMPDISP_NO_AVX2") != nullptr,
                                            std::getenv("COMPDISP_NO_AVX512") != nullptr);
    EXPECT_EQ(environment_simd_level(), at_start);
    EXPECT_EQ(simd_level(), at_start);
    const bool had = std::getenv("COMPDISP_NO_AVX2") != nullptr;
    ::setenv("COMPDISP_NO_AVX2", "1", 1);
    EXPECT_EQ(simd_level(), at_start);
    if (!had) ::unsetenv("COMPDISP_NO_AVX2");
}

// The named sets: the avx2 level means AVX2 + FMA + BMI1/2, avx512 adds F/BW/VL/DQ.
TEST(CpuDispatch, LevelsFollowTheFeatureSets) {
    const bool avx2 = cpu_has(CpuFeature::avx2) && cpu_has(CpuFeature::fma) && cpu_has(CpuFeature::bmi1) &&
                      cpu_has(CpuFeature::bmi2);
    const bool avx512 = avx2 && cpu_has(CpuFeature::avx512f) && cpu_has(CpuFeature::avx512bw) &&
                        cpu_has(CpuFeature::avx512vl) && cpu_has(CpuFeature::avx512dq);
    EXPECT_EQ(cpu_simd_level(), avx512 ? L::avx512 : avx2 ? L::avx2 : L::portable);
    EXPECT_STREQ(simd_level_name(L::portable), "portable");
    EXPECT_STREQ(simd_level_name(L::avx2), "avx2");
    EXPECT_STREQ(simd_level_name(L::avx512), "avx512");
}

// A scoped limit caps the level while it lives, nested limits only lower it, and
// each destructor restores what was there before.
TEST(CpuDispatch, ScopedLimitCapsAndRestores) {
    const L full = simd_level();
    {
        const ScopedSimdLimit a(L::avx2);
        EXPECT_EQ(simd_level(), std::min(full, L::avx2));
        EXPECT_FALSE(simd_enabled(L::avx512));
        {
            const ScopedSimdLimit b(L::portable);
            EXPECT_EQ(simd_level(), L::portable);
            EXPECT_FALSE(simd_enabled(L::avx2));
            EXPECT_TRUE(simd_enabled(L::portable));
            {
                const ScopedSimdLimit c(L::avx512);  // does not raise the cap
                EXPECT_EQ(simd_level(), L::portable);
            }
            EXPECT_EQ(simd_level(), L::portable);
        }
        EXPECT_EQ(simd_level(), std::min(full, L::avx2));
    }
    EXPECT_EQ(simd_level(), full);
    {
        const ScopedSimdLimit none(L::avx512);
        EXPECT_EQ(simd_level(), full);
    }
    // The CPU's own answers ignore the limit (forms called directly by tests ask them).
    const ScopedSimdLimit p(L::portable);
    EXPECT_EQ(environment_simd_level(), full);
    EXPECT_GE(cpu_simd_level(), full);
}

}  // namespace
}  // namespace compdisp::core
