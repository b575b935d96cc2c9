// One headless GL context per test program (EGL display set-up is slow on
// llvmpipe, and one context keeps the sanitizer runs short).
#pragma once

#include <memory>

#include "render/context.h"

namespace compdisp::test_util {

inline render::GlContext& gl_context() {
    static std::unique_ptr<render::GlContext> ctx = render::create_headless_context();
    ctx->make_current();
    return *ctx;
}

}  // namespace compdisp::test_util
