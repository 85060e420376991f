#include "renderer_impl.h"

#include <algorithm>
#include <cmath>

namespace headbooth::display {

void Renderer::Impl::setLights(const Uniforms& u) const {
    // Camera frame (x right, y down, z forward): key light upper left in front of the face, a
    // weaker fill from the right, a cool rim light from behind above.
    Eigen::Vector3f dirs[3] = {Eigen::Vector3f(-0.55f, -0.55f, -0.63f),
                               Eigen::Vector3f(0.75f, -0.1f, -0.65f),
                               Eigen::Vector3f(0.2f, -0.7f, 0.7f)};
    const float colours[9] = {0.95f, 0.92f, 0.88f, 0.32f, 0.34f, 0.38f, 0.25f, 0.27f, 0.32f};
    float d[9];
    for (int i = 0; i < 3; ++i) {
        dirs[i].normalize();
        for (int k = 0; k < 3; ++k) d[i * 3 + k] = dirs[i][k];
    }
    glUniform3fv(u.lightDir, 3, d);
    glUniform3fv(u.lightColor, 3, colours);
    glUniform3f(u.ambient, 0.10f, 0.10f, 0.11f);
    glUniform1f(u.specular, 0.12f);
}

void Renderer::Impl::drawModel(const Program& p, const Eigen::Matrix4f& model,
                               const Eigen::Matrix4f& proj, bool eyesToo) {
    glUseProgram(p.program.get());
    glUniformMatrix4fv(p.u.model, 1, GL_FALSE, model.data());
    glUniformMatrix4fv(p.u.proj, 1, GL_FALSE, proj.data());
    setLights(p.u);
    glUniform1f(p.u.irrScale, kIrradianceScale);
    const Eigen::Vector3f scatter = options.tsd.scatter.cwiseMax(0.0f).cwiseMin(1.0f);
    glUniform3f(p.u.scatter, scatter.x(), scatter.y(), scatter.z());
    glUniform1i(p.u.albedo, 0);
    glUniform1i(p.u.normalMap, 1);
    glUniform1i(p.u.irradiance, 2);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, albedo.get());
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, normalMap.get());
    glActiveTexture(GL_TEXTURE2);
    glBindTexture(GL_TEXTURE_2D, blurred.tex.get());
    glBindVertexArray(head.vao.get());
    glDrawElements(GL_TRIANGLES, head.indexCount, GL_UNSIGNED_INT, nullptr);
    if (eyesToo && !eyes.empty()) {
        // Eyes are not skin: plain Phong with their own texture and a flat normal.
        const Program& e = p.program.get() == unlit.program.get() ? unlit : phong;
        glUseProgram(e.program.get());
        glUniformMatrix4fv(e.u.model, 1, GL_FALSE, model.data());
        glUniformMatrix4fv(e.u.proj, 1, GL_FALSE, proj.data());
        setLights(e.u);
        glUniform1i(e.u.albedo, 0);
        for (std::size_t i = 0; i < eyes.size(); ++i) {
            glActiveTexture(GL_TEXTURE0);
            glBindTexture(GL_TEXTURE_2D, i < eyeTextures.size() && eyeTextures[i]
                                             ? eyeTextures[i].get()
                                             : white.get());
            glBindVertexArray(eyes[i].vao.get());
            glDrawElements(GL_TRIANGLES, eyes[i].indexCount, GL_UNSIGNED_INT, nullptr);
        }
    }
    glBindVertexArray(0);
}

namespace {
/// OpenGL clip matrix for a pinhole View (OpenCV pixel convention, integer coordinates at pixel
/// centres): x_ndc = 2 (u + 0.5) / W − 1, y_ndc = 1 − 2 (v + 0.5) / H, depth in [near, far].
Eigen::Matrix4f projection(const View& v, float nearMm, float farMm) {
    Eigen::Matrix4f P = Eigen::Matrix4f::Zero();
    const float W = float(v.width), H = float(v.height);
    P(0, 0) = float(2 * v.fx / W);
    P(0, 2) = float(2 * (v.cx + 0.5) / W - 1);
    P(1, 1) = float(-2 * v.fy / H);
    P(1, 2) = float(1 - 2 * (v.cy + 0.5) / H);
    P(2, 2) = (farMm + nearMm) / (farMm - nearMm);
    P(2, 3) = -2 * farMm * nearMm / (farMm - nearMm);
    P(3, 2) = 1;
    return P;
}

/// GL window rectangle (x0, y0, x1, y1; origin bottom left) that holds every pixel of the
/// triangles over `points` (head frame, mm) seen through `v` and drawn into `band`, plus a
/// margin of 3 pixels for FXAA's blend across the silhouette. The projection of a triangle lies
/// within its projected corners' box when they are in front of the camera; otherwise the band.
Eigen::Vector4i screenRect(const View& v, const std::vector<Eigen::Vector3f>& points,
                           const Band& band, int width) {
    const Eigen::Vector4i whole(0, band.y, width, band.y + band.height);
    const Eigen::Matrix3f R = v.R.cast<float>();
    const Eigen::Vector3f t = v.t.cast<float>();
    float u0 = 1e30f, u1 = -1e30f, v0 = 1e30f, v1 = -1e30f;
    for (const Eigen::Vector3f& X : points) {
        const Eigen::Vector3f c = R * X + t;  // camera frame
        if (c.z() <= 1e-3f) return whole;
        const float iz = 1.0f / c.z(), px = c.x() * iz, py = c.y() * iz;
        u0 = std::min(u0, px);
        u1 = std::max(u1, px);
        v0 = std::min(v0, py);
        v1 = std::max(v1, py);
    }
    if (points.empty()) return whole;
    // Pixel coordinates: integers at pixel centres, row 0 at the top (pinhole View).
    const float pu0 = float(v.fx) * u0 + float(v.cx), pu1 = float(v.fx) * u1 + float(v.cx);
    const float pv0 = float(v.fy) * v0 + float(v.cy), pv1 = float(v.fy) * v1 + float(v.cy);
    u0 = std::min(pu0, pu1);
    u1 = std::max(pu0, pu1);
    v0 = std::min(pv0, pv1);
    v1 = std::max(pv0, pv1);
    constexpr int kMargin = 3;
    const int x0 = std::max(0, int(std::floor(u0)) - kMargin);
    const int x1 = std::min(width, int(std::ceil(u1)) + 1 + kMargin);
    // Image row r covers GL rows band.y + band.height - 1 - r.
    const int top = band.y + band.height;
    const int y0 = std::max(band.y, top - 1 - int(std::ceil(v1)) - kMargin);
    const int y1 = std::min(top, top - int(std::floor(v0)) + kMargin);
    return {x0, y0, x1, y1};
}

Eigen::Matrix4f rigid(const View& v) {
    Eigen::Matrix4f M = Eigen::Matrix4f::Identity();
    M.topLeftCorner<3, 3>() = v.R.cast<float>();
    M.topRightCorner<3, 1>() = v.t.cast<float>();
    return M;
}
}  // namespace

View Renderer::Impl::headView(int w, int h, double angleDeg) const {
    if (framing.width != w || framing.height != h)
        framing = frameEnvelope(envelope, options.turntable, w, h);
    return turntableView(envelope, framing, options.turntable.tiltDegrees, angleDeg);
}

Result<void> Renderer::Impl::drawHead(const RenderTarget& t, double angle, const Band& band) {
    const int w = t.width, h = t.height;
    const Band b = band.height > 0 ? band : Band{0, h};
    const View v = headView(w, b.height, angle);
    const Eigen::Matrix4f model = rigid(v);
    const double dist = (v.t + v.R * bounds.centre().cast<double>()).z();
    const double r = 0.5 * bounds.size().norm();
    const Eigen::Matrix4f proj =
        projection(v, float(std::max(1.0, dist - 1.5 * r)), float(dist + 1.5 * r));
    const Shading s = options.shading;
    if (s == Shading::Tsd) {
        if (auto res = ensureTsdTargets(); !res) return res;
        tsdPasses(model);
    }
    if (auto r = beginFrame(t, true); !r) return r;
    glViewport(0, b.y, w, b.height);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    glFrontFace(GL_CCW);
    const Program& p = s == Shading::Unlit       ? unlit
                       : s == Shading::Phong     ? phong
                       : s == Shading::Normalmap ? normalmap
                                                 : tsdComposite;
    drawModel(p, model, proj, true);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glViewport(0, 0, w, h);
    if (aa == Antialias::Fxaa) fxaaResolve(t, screenRect(v, outline, b, w));
    return {};
}

}  // namespace headbooth::display
