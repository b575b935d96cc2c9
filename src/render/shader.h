// GLSL programs with clear errors: a stage that fails to compile, or a program
// that fails to link, throws UserError naming the shader, the stage and the
// driver's log (joined to one line), so a user-supplied shader that this driver
// rejects reads like any other bad input.
#pragma once

#include <string>
#include <vector>

#include "render/gl.h"

namespace compdisp::render {

enum class ShaderStage { vertex, tess_control, tess_evaluation, geometry, fragment, compute };

std::string to_string(ShaderStage s);

struct ShaderSource {
    ShaderStage stage;
    std::string code;
};

class ShaderProgram {
public:
    ShaderProgram() = default;
    // `name` identifies the program in errors (a file name or a built-in's name).
    ShaderProgram(std::string name, const std::vector<ShaderSource>& sources);
    ~ShaderProgram();
    ShaderProgram(ShaderProgram&& o) noexcept;
    ShaderProgram& operator=(ShaderProgram&& o) noexcept;
    ShaderProgram(const ShaderProgram&) = delete;
    ShaderProgram& operator=(const ShaderProgram&) = delete;

    GLuint id() const { return program_; }
    const std::string& name() const { return name_; }
    void use() const { glUseProgram(program_); }
    // -1 when the uniform is absent or optimised away (glUniform* ignores -1).
    GLint uniform(const char* name) const { return glGetUniformLocation(program_, name); }

private:
    std::string name_;
    GLuint program_ = 0;
};

// The driver's log as one line: newlines become " | ", trailing blanks go.
std::string one_line_log(std::string log);

}  // namespace compdisp::render
