// A tile's image through the render core: the scene flattened to world space,
// drawn with the default scene shaders into a float framebuffer (EGL without
// a window: llvmpipe here, the vendor driver on a GPU).
#pragma once

#include "core/image.h"
#include "render/context.h"
#include "render/scene.h"
#include "render/shader.h"

namespace compdisp::wall {

class GlTileRenderer {
public:
    explicit GlTileRenderer(render::GlContext& gl);
    // Linear RGB, row 0 at the top; the scene's background where nothing is drawn.
    Image render(const render::Scene& scene, const render::Mat4& view_projection, int width, int height);

private:
    render::GlContext& gl_;
    render::ShaderProgram program_;
};

}  // namespace compdisp::wall
