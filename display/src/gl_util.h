#pragma once
// Internal: RAII names for GL ES objects and shader compilation with the info log in the error.
// All of these must be created and destroyed with the owning context current.

#include <string>
#include <utility>

#include <GLES3/gl3.h>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/result.h"

namespace headbooth::display::detail {

template <void (*Delete)(GLuint)>
class GlName {
  public:
    GlName() = default;
    explicit GlName(GLuint n) : name_(n) {}
    ~GlName() { reset(); }
    GlName(GlName&& o) noexcept : name_(std::exchange(o.name_, 0)) {}
    GlName& operator=(GlName&& o) noexcept {
        if (this != &o) {
            reset();
            name_ = std::exchange(o.name_, 0);
        }
        return *this;
    }
    GLuint get() const { return name_; }
    explicit operator bool() const { return name_ != 0; }
    void reset() {
        if (name_) Delete(name_);
        name_ = 0;
    }

  private:
    GLuint name_ = 0;
};

inline void deleteBuffer(GLuint n) {
    glDeleteBuffers(1, &n);
}
inline void deleteTexture(GLuint n) {
    glDeleteTextures(1, &n);
}
inline void deleteFramebuffer(GLuint n) {
    glDeleteFramebuffers(1, &n);
}
inline void deleteRenderbuffer(GLuint n) {
    glDeleteRenderbuffers(1, &n);
}
inline void deleteVertexArray(GLuint n) {
    glDeleteVertexArrays(1, &n);
}
inline void deleteProgram(GLuint n) {
    glDeleteProgram(n);
}

using GlBuffer = GlName<deleteBuffer>;
using GlTexture = GlName<deleteTexture>;
using GlFramebuffer = GlName<deleteFramebuffer>;
using GlRenderbuffer = GlName<deleteRenderbuffer>;
using GlVertexArray = GlName<deleteVertexArray>;
using GlProgram = GlName<deleteProgram>;

GlBuffer genBuffer();
GlTexture genTexture();
GlFramebuffer genFramebuffer();
GlRenderbuffer genRenderbuffer();
GlVertexArray genVertexArray();

/// Compiles and links a program; the error carries the shader's info log and the program name.
Result<GlProgram> buildProgram(const std::string& name, const char* vertexSource,
                               const char* fragmentSource);

/// "GL_INVAL_ENUM"... for glGetError(), empty when there is none (drains the error queue).
std::string glErrors();

/// Uploads an RGB or grey Image8 as an RGBA8/R8 texture with mipmaps. Rows are flipped so that
/// GL texture coordinate t equals headbooth's v (image row 0 = v 1 = top of the GL texture).
GlTexture uploadImage(const pipeline::core::Image8& image, bool mipmaps, bool flipRows = true);

/// Reads the bound read framebuffer's w×h colour as RGB, row 0 at the top.
pipeline::core::Image8 readPixelsRgb(int width, int height);

}  // namespace headbooth::display::detail
