#include "renderer_impl.h"

namespace headbooth::display {

void Renderer::Impl::ensureFrameTarget(int w, int h) {
    if (msFbo && msWidth == w && msHeight == h) return;
    msFbo = genFramebuffer();
    msColour = genRenderbuffer();
    msDepth = genRenderbuffer();
    glBindRenderbuffer(GL_RENDERBUFFER, msColour.get());
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, w, h);
    glBindRenderbuffer(GL_RENDERBUFFER, msDepth.get());
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT24, w, h);
    glBindFramebuffer(GL_FRAMEBUFFER, msFbo.get());
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                              msColour.get());
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, msDepth.get());
    msWidth = w;
    msHeight = h;
}

Result<void> Renderer::Impl::ensureFxaaTarget(int w, int h) {
    if (aaFbo && aaWidth == w && aaHeight == h) return {};
    aaFbo = genFramebuffer();
    aaColour = genTexture();
    aaDepth = genRenderbuffer();
    glBindTexture(GL_TEXTURE_2D, aaColour.get());
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glBindRenderbuffer(GL_RENDERBUFFER, aaDepth.get());
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, w, h);
    glBindFramebuffer(GL_FRAMEBUFFER, aaFbo.get());
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, aaColour.get(), 0);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, aaDepth.get());
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
        aaFbo.reset();
        return makeError("GlError", "FXAA frame target " + std::to_string(w) + "x" +
                                        std::to_string(h) + " incomplete");
    }
    aaWidth = w;
    aaHeight = h;
    return {};
}

void Renderer::Impl::fxaaResolve(const RenderTarget& t, const Eigen::Vector4i& rect) {
    glBindFramebuffer(GL_FRAMEBUFFER, t.framebuffer);
    glViewport(0, 0, t.width, t.height);
    const Eigen::Vector3f& b = options.background;
    glClearColor(b.x(), b.y(), b.z(), 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);  // colour only: nothing drawn later tests depth
    if (rect[2] > rect[0] && rect[3] > rect[1]) {
        glEnable(GL_SCISSOR_TEST);
        glScissor(rect[0], rect[1], rect[2] - rect[0], rect[3] - rect[1]);
        glUseProgram(fxaa.get());
        glUniform1i(fxaaFrame, 0);
        glUniform2f(fxaaTexel, 1.0f / float(aaWidth), 1.0f / float(aaHeight));
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, aaColour.get());
        glBindVertexArray(emptyVao.get());
        glDrawArrays(GL_TRIANGLES, 0, 3);
        glBindVertexArray(0);
        glDisable(GL_SCISSOR_TEST);
    }
    frameFbo = t.framebuffer;  // overlays (text) go straight into the target, unfiltered
}

Result<void> Renderer::Impl::beginFrame(const RenderTarget& t, bool head) {
    const int w = t.width, h = t.height;
    if (aa == Antialias::Fxaa) {
        if (head) {
            if (auto r = ensureFxaaTarget(w, h); !r) return r;
            frameFbo = aaFbo.get();
        } else {
            frameFbo = t.framebuffer;  // 2D only: glyphs are anti-aliased by their coverage
        }
    } else {
        bool direct = false;
        if (samples == 0) {
            glBindFramebuffer(GL_FRAMEBUFFER, t.framebuffer);
            GLint type = GL_NONE;
            glGetFramebufferAttachmentParameteriv(GL_FRAMEBUFFER,
                                                  t.framebuffer ? GL_DEPTH_ATTACHMENT : GL_DEPTH,
                                                  GL_FRAMEBUFFER_ATTACHMENT_OBJECT_TYPE, &type);
            direct = type != GL_NONE;
        }
        if (direct) {
            frameFbo = t.framebuffer;
        } else {
            ensureFrameTarget(w, h);
            frameFbo = msFbo.get();
        }
    }
    glBindFramebuffer(GL_FRAMEBUFFER, frameFbo);
    glViewport(0, 0, w, h);
    const Eigen::Vector3f& b = options.background;
    glClearColor(b.x(), b.y(), b.z(), 1.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    return {};
}

Result<void> Renderer::Impl::endFrame(const RenderTarget& t) {
    if (frameFbo != t.framebuffer) {
        glBindFramebuffer(GL_READ_FRAMEBUFFER, frameFbo);
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, t.framebuffer);
        glBlitFramebuffer(0, 0, msWidth, msHeight, 0, 0, t.width, t.height, GL_COLOR_BUFFER_BIT,
                          GL_NEAREST);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, t.framebuffer);
    if (auto e = glErrors(); !e.empty()) return makeError("GlError", "drawing a frame: " + e);
    return {};
}

}  // namespace headbooth::display
