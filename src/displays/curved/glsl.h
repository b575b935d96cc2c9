// The GLSL twins of surface.h (intersection, parameters, points) and of the
// texture mappings, shared by the generation and simulation programs. Uniforms
// are set by set_surface_uniforms.
#pragma once

#include <string>

#include "displays/curved/params.h"
#include "render/shader.h"

namespace compdisp::curved {

const std::string& surface_glsl();
void set_surface_uniforms(const render::ShaderProgram& p, const CurvedDisplay& d, const Vec3& eye);

}  // namespace compdisp::curved
