// Helpers shared by the bitdepth tests: a display description in one call,
// and the three verbs in a row.
#pragma once

#include "displays/bitdepth/family.h"

namespace compdisp::bitdepth::test_util {

inline BitDepthDisplay display(Method m, int panel = 8, int content = 10, double refresh = 240) {
    BitDepthDisplay d;
    d.panel_bits = panel;
    d.content_bits = content;
    d.refresh_hz = refresh;
    d.content_hz = 60;
    d.method.method = m;
    return d;
}

// generate -> simulate -> evaluate, as the runner does.
inline Metrics run_verbs(const BitDepthDisplay& d, const Content& content, EvalMode mode = EvalMode::full) {
    return Family::evaluate(Family::simulate(Family::generate(content, d), d), content, d, mode);
}

}  // namespace compdisp::bitdepth::test_util
