#include "render/shader.h"

#include <utility>

#include "core/error.h"

namespace compdisp::render {

std::string to_string(ShaderStage s) {
    switch (s) {
        case ShaderStage::vertex: return "vertex shader";
        case ShaderStage::tess_control: return "tessellation control shader";
        case ShaderStage::tess_evaluation: return "tessellation evaluation shader";
        case ShaderStage::geometry: return "geometry shader";
        case ShaderStage::fragment: return "fragment shader";
        case ShaderStage::compute: return "compute shader";
    }
    return "shader";
}

namespace {
GLenum gl_stage(ShaderStage s) {
    switch (s) {
        case ShaderStage::vertex: return GL_VERTEX_SHADER;
        case ShaderStage::tess_control: return GL_TESS_CONTROL_SHADER;
        case ShaderStage::tess_evaluation: return GL_TESS_EVALUATION_SHADER;
        case ShaderStage::geometry: return GL_GEOMETRY_SHADER;
        case ShaderStage::fragment: return GL_FRAGMENT_SHADER;
        case ShaderStage::compute: return GL_COMPUTE_SHADER;
    }
    return GL_VERTEX_SHADER;
}

std::string renderer_name() {
    const auto* r = glGetString(GL_RENDERER);
    return r ? reinterpret_cast<const char*>(r) : "this driver";
}
}  // namespace

std::string one_line_log(std::string log) {
    std::string out;
    for (char c : log) {
        if (c == '\n' || c == '\r') {
            if (!out.empty() && out.substr(out.size() >= 3 ? out.size() - 3 : 0) != " | ") out += " | ";
        } else {
            out += c;
        }
    }
    while (!out.empty() && (out.back() == ' ' || out.back() == '|')) out.pop_back();
    return out.empty() ? "(the driver gave no log)" : out;
}

ShaderProgram::ShaderProgram(std::string name, const std::vector<ShaderSource>& sources) : name_(std::move(name)) {
    std::vector<GLuint> shaders;
    auto cleanup = [&] {
        for (GLuint s : shaders) glDeleteShader(s);
        if (program_) glDeleteProgram(program_);
        program_ = 0;
    };
    for (const auto& src : sources) {
        const GLuint sh = glCreateShader(gl_stage(src.stage));
        shaders.push_back(sh);
        const char* text = src.code.c_str();
        const GLint length = static_cast<GLint>(src.code.size());
        glShaderSource(sh, 1, &text, &length);
        glCompileShader(sh);
        GLint ok = 0;
        glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
        if (!ok) {
            GLint n = 0;
            glGetShaderiv(sh, GL_INFO_LOG_LENGTH, &n);
            std::string log(static_cast<std::size_t>(n > 0 ? n : 1), '\0');
            glGetShaderInfoLog(sh, n, nullptr, log.data());
            cleanup();
            throw_user_error(name_, to_string(src.stage), "GLSL 4.50 core that " + renderer_name() + " compiles",
                             one_line_log(log.c_str()), "the " + to_string(src.stage) + " does not compile");
        }
    }
    program_ = glCreateProgram();
    for (GLuint s : shaders) glAttachShader(program_, s);
    glLinkProgram(program_);
    GLint ok = 0;
    glGetProgramiv(program_, GL_LINK_STATUS, &ok);
    if (!ok) {
        GLint n = 0;
        glGetProgramiv(program_, GL_INFO_LOG_LENGTH, &n);
        std::string log(static_cast<std::size_t>(n > 0 ? n : 1), '\0');
        glGetProgramInfoLog(program_, n, nullptr, log.data());
        cleanup();
        throw_user_error(name_, "program link", "stages whose interfaces match (GLSL 4.50 core)",
                         one_line_log(log.c_str()), "the shader program does not link");
    }
    for (GLuint s : shaders) {
        glDetachShader(program_, s);
        glDeleteShader(s);
    }
}

ShaderProgram::~ShaderProgram() {
    if (program_) glDeleteProgram(program_);
}
ShaderProgram::ShaderProgram(ShaderProgram&& o) noexcept
    : name_(std::move(o.name_)), program_(std::exchange(o.program_, 0)) {}
ShaderProgram& ShaderProgram::operator=(ShaderProgram&& o) noexcept {
    if (this != &o) {
        if (program_) glDeleteProgram(program_);
        name_ = std::move(o.name_);
        program_ = std::exchange(o.program_, 0);
    }
    return *this;
}

}  // namespace compdisp::render
