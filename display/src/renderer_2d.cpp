#include "renderer_impl.h"

namespace headbooth::display {

void Renderer::Impl::quad(float x0, float y0, float x1, float y1, float u0, float v0, float u1,
                          float v1) {
    const float d[24] = {x0, y0, u0, v0, x1, y0, u1, v0, x1, y1, u1, v1,
                         x0, y0, u0, v0, x1, y1, u1, v1, x0, y1, u0, v1};
    glBindVertexArray(spriteVao.get());
    glBindBuffer(GL_ARRAY_BUFFER, spriteVbo.get());
    glBufferData(GL_ARRAY_BUFFER, sizeof d, d, GL_STREAM_DRAW);
    glDrawArrays(GL_TRIANGLES, 0, 6);
}

void Renderer::Impl::rect(int w, int h, float x0, float y0, float x1, float y1,
                          const Eigen::Vector4f& c) {
    glUseProgram(sprite.get());
    glUniform2f(spriteViewport, float(w), float(h));
    glUniform4f(spriteColor, c[0], c[1], c[2], c[3]);
    glUniform1i(spriteMode, 0);
    quad(x0, y0, x1, y1);
}

void Renderer::Impl::image(int w, int h, GLuint tex, float x0, float y0, float x1, float y1,
                           bool mirror, float dim) {
    glUseProgram(sprite.get());
    glUniform2f(spriteViewport, float(w), float(h));
    glUniform4f(spriteColor, dim, dim, dim, 1.0f);
    glUniform1i(spriteMode, 1);
    glUniform1i(glGetUniformLocation(sprite.get(), "uTex"), 0);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, tex);
    if (mirror)
        quad(x0, y0, x1, y1, 1, 0, 0, 1);
    else
        quad(x0, y0, x1, y1, 0, 0, 1, 1);
}

void Renderer::Impl::text(int w, int h, Font& f, const std::string& s, int px, float cx,
                          float baseline, const Eigen::Vector4f& c) {
    std::vector<GlyphQuad> quads;
    const float x = cx - 0.5f * f.measure(s, px);
    const GLuint atlas = f.layout(s, px, x, baseline, quads);
    if (quads.empty()) return;
    std::vector<float> d;
    d.reserve(quads.size() * 24);
    for (const auto& q : quads) {
        const float a[24] = {q.x0, q.y0, q.u0, q.v0, q.x1, q.y0, q.u1, q.v0,
                             q.x1, q.y1, q.u1, q.v1, q.x0, q.y0, q.u0, q.v0,
                             q.x1, q.y1, q.u1, q.v1, q.x0, q.y1, q.u0, q.v1};
        d.insert(d.end(), a, a + 24);
    }
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glUseProgram(sprite.get());
    glUniform2f(spriteViewport, float(w), float(h));
    glUniform4f(spriteColor, c[0], c[1], c[2], c[3]);
    glUniform1i(spriteMode, 2);
    glUniform1i(glGetUniformLocation(sprite.get(), "uTex"), 0);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, atlas);
    glBindVertexArray(spriteVao.get());
    glBindBuffer(GL_ARRAY_BUFFER, spriteVbo.get());
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(d.size() * sizeof(float)), d.data(), GL_STREAM_DRAW);
    glDrawArrays(GL_TRIANGLES, 0, GLsizei(quads.size() * 6));
    glDisable(GL_BLEND);
}

float Renderer::Impl::textBlock(int w, int h, Font& f, const std::string& s, int px, float top,
                                float maxW, const Eigen::Vector4f& c) {
    float y = top + f.ascender(px);
    for (const auto& line : f.wrap(s, px, maxW)) {
        text(w, h, f, line, px, 0.5f * w, y, c);
        y += f.lineHeight(px);
    }
    return y - f.ascender(px);  // top of the next line
}

}  // namespace headbooth::display
