#include "gl_util.h"

#include <cstring>
#include <vector>

namespace headbooth::display::detail {

namespace {
// glGen* all share one signature; each handle type owns what its generator made.
template <typename Handle>
Handle genOne(void (*gen)(GLsizei, GLuint*)) {
    GLuint n = 0;
    gen(1, &n);
    return Handle(n);
}
}  // namespace

GlBuffer genBuffer() {
    return genOne<GlBuffer>(glGenBuffers);
}
GlTexture genTexture() {
    return genOne<GlTexture>(glGenTextures);
}
GlFramebuffer genFramebuffer() {
    return genOne<GlFramebuffer>(glGenFramebuffers);
}
GlRenderbuffer genRenderbuffer() {
    return genOne<GlRenderbuffer>(glGenRenderbuffers);
}
GlVertexArray genVertexArray() {
    return genOne<GlVertexArray>(glGenVertexArrays);
}

namespace {
std::string shaderLog(GLuint shader) {
    GLint len = 0;
    glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &len);
    std::string log(static_cast<std::size_t>(len > 1 ? len : 1), '\0');
    glGetShaderInfoLog(shader, len, nullptr, log.data());
    log.resize(std::strlen(log.c_str()));
    return log;
}

Result<GLuint> compile(const std::string& name, GLenum type, const char* source) {
    GLuint s = glCreateShader(type);
    glShaderSource(s, 1, &source, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        std::string log = shaderLog(s);
        glDeleteShader(s);
        return makeError(Errc::ShaderError, "shader '" + name + "' (" +
                                                (type == GL_VERTEX_SHADER ? "vertex" : "fragment") +
                                                ") failed to compile:\n" + log);
    }
    return s;
}
}  // namespace

Result<GlProgram> buildProgram(const std::string& name, const char* vs, const char* fs) {
    auto v = compile(name, GL_VERTEX_SHADER, vs);
    if (!v) return v.error();
    auto f = compile(name, GL_FRAGMENT_SHADER, fs);
    if (!f) {
        glDeleteShader(*v);
        return f.error();
    }
    GlProgram p(glCreateProgram());
    glAttachShader(p.get(), *v);
    glAttachShader(p.get(), *f);
    glLinkProgram(p.get());
    glDeleteShader(*v);
    glDeleteShader(*f);
    GLint ok = 0;
    glGetProgramiv(p.get(), GL_LINK_STATUS, &ok);
    if (!ok) {
        GLint len = 0;
        glGetProgramiv(p.get(), GL_INFO_LOG_LENGTH, &len);
        std::string log(static_cast<std::size_t>(len > 1 ? len : 1), '\0');
        glGetProgramInfoLog(p.get(), len, nullptr, log.data());
        return makeError(Errc::ShaderError, "program '" + name + "' failed to link:\n" + log);
    }
    return p;
}

std::string glErrors() {
    std::string out;
    for (GLenum e; (e = glGetError()) != GL_NO_ERROR;) {
        if (!out.empty()) out += ", ";
        switch (e) {
            case GL_INVALID_ENUM:
                out += "GL_INVALID_ENUM";
                break;
            case GL_INVALID_VALUE:
                out += "GL_INVALID_VALUE";
                break;
            case GL_INVALID_OPERATION:
                out += "GL_INVALID_OPERATION";
                break;
            case GL_OUT_OF_MEMORY:
                out += "GL_OUT_OF_MEMORY";
                break;
            case GL_INVALID_FRAMEBUFFER_OPERATION:
                out += "GL_INVALID_FRAMEBUFFER_OPERATION";
                break;
            default:
                out += "GL error " + std::to_string(e);
        }
    }
    return out;
}

GlTexture uploadImage(const pipeline::core::Image8& image, bool mipmaps, bool flipRows) {
    const int w = image.width, h = image.height, c = image.channels;
    std::vector<std::uint8_t> px(static_cast<std::size_t>(w) * h * (c == 1 ? 1 : 4));
    const int outC = c == 1 ? 1 : 4;
    for (int y = 0; y < h; ++y) {
        const std::uint8_t* src = image.row(flipRows ? h - 1 - y : y);
        std::uint8_t* dst = px.data() + static_cast<std::size_t>(y) * w * outC;
        for (int x = 0; x < w; ++x) {
            if (outC == 1) {
                dst[x] = src[x];
            } else {
                for (int k = 0; k < 3; ++k) dst[x * 4 + k] = src[x * c + (c >= 3 ? k : 0)];
                dst[x * 4 + 3] = c == 4 ? src[x * c + 3] : 255;
            }
        }
    }
    GlTexture t = genTexture();
    glBindTexture(GL_TEXTURE_2D, t.get());
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, outC == 1 ? GL_R8 : GL_RGBA8, w, h, 0,
                 outC == 1 ? GL_RED : GL_RGBA, GL_UNSIGNED_BYTE, px.data());
    // Bilinear from the nearest mip level, not trilinear: half the texel reads, 4–5 ms of CPU
    // per 1280×720 head frame on llvmpipe; the head is drawn near level 0–1, where the switch
    // between levels does not show (docs/display.md, texture filtering).
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER,
                    mipmaps ? GL_LINEAR_MIPMAP_NEAREST : GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    if (mipmaps) glGenerateMipmap(GL_TEXTURE_2D);
    return t;
}

pipeline::core::Image8 readPixelsRgb(int width, int height) {
    std::vector<std::uint8_t> rgba(static_cast<std::size_t>(width) * height * 4);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    pipeline::core::Image8 out(width, height, 3);
    for (int y = 0; y < height; ++y) {
        // GL rows start at the bottom; images at the top.
        const std::uint8_t* src =
            rgba.data() + static_cast<std::size_t>(height - 1 - y) * width * 4;
        std::uint8_t* dst = out.row(y);
        for (int x = 0; x < width; ++x)
            for (int k = 0; k < 3; ++k) dst[x * 3 + k] = src[x * 4 + k];
    }
    return out;
}

}  // namespace headbooth::display::detail
