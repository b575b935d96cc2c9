// One headless GL context per test program (EGL display set-up is slow on
// llvmpipe, and one context keeps the sanitizer runs short).
#pragma once

#include <memory>
#include <numeric>

#include "core/image.h"
#include "render/context.h"

namespace compdisp::test_util {

inline render::GlContext& gl_context() {
    static std::unique_ptr<render::GlContext> ctx = render::create_headless_context();
    ctx->make_current();
    return *ctx;
}

// The same context as a shared_ptr that does not own it (for a family's
// Content, which holds its run's context that way).
inline std::shared_ptr<render::GlContext> shared_gl_context() {
    return std::shared_ptr<render::GlContext>(&gl_context(), [](render::GlContext*) {});
}

// The mean of every value of every channel.
inline double mean_value(const Image& img) {
    const auto v = img.values();
    return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
}

}  // namespace compdisp::test_util
