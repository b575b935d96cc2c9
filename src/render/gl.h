// The OpenGL 4.5 core entry points. compdisp links glvnd's libOpenGL (the
// window-system-neutral GL library) and takes the prototypes straight from
// glext.h: the core 4.5 functions are exported by libOpenGL, so no loader is
// needed, and a context from EGL (headless) or a window system binds them.
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/gl.h>
#include <GL/glext.h>

#include <initializer_list>
#include <string>

namespace compdisp::render {

// Throws InternalError naming `where` when glGetError reports an error; GL
// errors are compdisp bugs (bad input is checked before it reaches GL).
void check_gl(const char* where);

std::string gl_error_name(GLenum e);

// One float attribute of an interleaved vertex: its component count and byte
// offset in the vertex.
struct FloatAttrib {
    GLint size;
    GLuint offset;
};
// Attributes 0, 1, ... of `vao` as `attribs` (in that order), all read from
// buffer binding `binding`.
void set_float_attribs(GLuint vao, std::initializer_list<FloatAttrib> attribs, GLuint binding = 0);

}  // namespace compdisp::render
