#include "renderer_impl.h"

#include <algorithm>
#include <cmath>

namespace headbooth::display {

Result<void> Renderer::Impl::ensureTsdTargets() {
    const int s = std::clamp(options.tsd.atlasSize, 64, 4096);
    if (tsdSize == s) return {};
    tsdValid = false;
    tsdModelValid = false;
    auto make = [&](Target& t, bool fp16) -> Result<void> {
        t.fbo = genFramebuffer();
        glBindFramebuffer(GL_FRAMEBUFFER, t.fbo.get());
        t.tex = genTexture();
        glBindTexture(GL_TEXTURE_2D, t.tex.get());
        if (fp16)
            glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA16F, s, s, 0, GL_RGBA, GL_HALF_FLOAT, nullptr);
        else
            glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, s, s, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, t.tex.get(), 0);
        if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
            return makeError("GlError", "tsd render target " + std::to_string(s) + "² incomplete");
        return {};
    };
    // RGBA8 for the intermediate targets: llvmpipe filters RGBA8 on its fast 8-bit path, far
    // cheaper than fp16 (measured: the UV passes cost ≈ 10 ms of CPU less per atlas); their
    // 8-bit steps are averaged away by the blur that follows. The normals (fetched once per
    // texel) and the blurred result (magnified on screen, where 8-bit steps showed as
    // contours) keep fp16 when the driver renders to it.
    if (auto r = make(normals, floatTargets); !r) return r;
    for (Target* t : {&den, &irr, &blurA})
        if (auto r = make(*t, false); !r) return r;
    if (auto r = make(blurred, floatTargets); !r) return r;
    tsdSize = s;
    return {};
}

float Renderer::Impl::blurWeights(float* weights) const {
    // Separable Gaussian, widths per channel in mm on the skin, tap spacing set by the widest
    // (red) channel so that ±taps spans 2.5 σ_red.
    const int taps = std::clamp(options.tsd.taps, 1, 16);
    const Eigen::Vector3f sigma = options.tsd.sigmaMm.cwiseMax(1e-3f);
    const float stepMm = 2.5f * sigma.maxCoeff() / float(taps);
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    for (int i = 0; i <= taps; ++i)
        for (int c = 0; c < 3; ++c) {
            const float d = i * stepMm;
            weights[i * 3 + c] = std::exp(-d * d / (2 * sigma[c] * sigma[c]));
            sum[c] += weights[i * 3 + c] * (i == 0 ? 1 : 2);
        }
    for (int i = 0; i <= taps; ++i)
        for (int c = 0; c < 3; ++c) weights[i * 3 + c] /= sum[c];
    return stepMm;
}

void Renderer::Impl::blurAxis(const BlurProgram& p, const Target& dst, GLuint src, bool alongU,
                              const float* weights, float stepMm) const {
    const int taps = std::clamp(options.tsd.taps, 1, 16);
    glBindFramebuffer(GL_FRAMEBUFFER, dst.fbo.get());
    glUseProgram(p.program.get());
    if (alongU)
        glUniform2f(p.step, stepMm / mmPerUnit.x(), 0.0f);
    else
        glUniform2f(p.step, 0.0f, stepMm / mmPerUnit.y());
    glUniform3fv(p.weights, taps + 1, weights);
    glUniform1i(p.src, 0);
    glUniform1i(p.den, 1);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, den.tex.get());
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, src);
    glDrawArrays(GL_TRIANGLES, 0, 3);
}

void Renderer::Impl::tsdModelPasses() {
    const int s = tsdSize;
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glViewport(0, 0, s, s);
    // Normal atlas: the mesh drawn in UV space in the head frame (identity model matrix), the
    // normal map applied; alpha 1 where a triangle covers the texel centre.
    glBindFramebuffer(GL_FRAMEBUFFER, normals.fbo.get());
    glClearColor(0, 0, 0, 0);
    glClear(GL_COLOR_BUFFER_BIT);
    glUseProgram(tsdNormals.program.get());
    const Eigen::Matrix4f identity = Eigen::Matrix4f::Identity();
    glUniformMatrix4fv(tsdNormals.u.model, 1, GL_FALSE, identity.data());
    glUniform1i(tsdNormals.u.normalMap, 1);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, normalMap.get());
    glBindVertexArray(head.vao.get());
    glDrawElements(GL_TRIANGLES, head.indexCount, GL_UNSIGNED_INT, nullptr);
    // Denominator of the normalised convolution: the coverage blurred like the irradiance.
    float weights[17 * 3] = {};
    const float stepMm = blurWeights(weights);
    glBindVertexArray(emptyVao.get());
    blurAxis(blurAlpha, blurA, normals.tex.get(), true, weights, stepMm);
    blurAxis(blur, den, blurA.tex.get(), false, weights, stepMm);
    glBindVertexArray(0);
    tsdModelValid = true;
}

void Renderer::Impl::tsdPasses(const Eigen::Matrix4f& model) {
    const Eigen::Matrix3f R = model.topLeftCorner<3, 3>();
    if (tsdValid && options.tsd.reuseDegrees > 0) {
        // Angle of the relative rotation: cos θ = (trace(Rᵀ R') − 1) / 2.
        const float c =
            std::clamp(0.5f * ((tsdRotation.transpose() * R).trace() - 1.0f), -1.0f, 1.0f);
        if (std::acos(c) * 180.0f / float(kPi) < options.tsd.reuseDegrees) return;
    }
    if (!tsdModelValid) tsdModelPasses();
    tsdRotation = R;
    tsdValid = true;
    const int s = tsdSize;
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glViewport(0, 0, s, s);
    glBindVertexArray(emptyVao.get());
    // 1. Irradiance in UV space from the normal atlas (premultiplied by coverage).
    glBindFramebuffer(GL_FRAMEBUFFER, irr.fbo.get());
    glUseProgram(tsdIrradiance.program.get());
    glUniformMatrix3fv(tsdIrradiance.u.model, 1, GL_FALSE, R.data());
    setLights(tsdIrradiance.u);
    glUniform1f(tsdIrradiance.u.irrScale, kIrradianceScale);
    glUniform1i(tsdIrradiance.u.normalMap, 0);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, normals.tex.get());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    // 2. Separable Gaussian along u, then along v divided by the blurred coverage.
    float weights[17 * 3] = {};
    const float stepMm = blurWeights(weights);
    blurAxis(blur, blurA, irr.tex.get(), true, weights, stepMm);
    blurAxis(blurDivide, blurred, blurA.tex.get(), false, weights, stepMm);
    glBindVertexArray(0);
}

}  // namespace headbooth::display
