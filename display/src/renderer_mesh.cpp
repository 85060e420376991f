#include "renderer_impl.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace headbooth::display {

namespace detail {

/// Tangent-space normal map from the albedo (Kán §3.3): grey (0..255) as height, x and y
/// differences with the next texel scaled by 0.01, normal = normalize(-dh/du, -dh/dv, 1),
/// stored as RGB = n * 0.5 + 0.5. Rows go down in the image, so +v is the previous row. The
/// texture stage has the same routine (pipeline/texture/steps.h normalMap); display links only
/// pipeline_core, so it keeps this small copy for head models that come without a normal map.
Image8 normalMapFromAlbedo(const Image8& albedo) {
    const int w = albedo.width, h = albedo.height;
    std::vector<float> grey(static_cast<std::size_t>(w) * h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const auto* p = &albedo.at(x, y);
            grey[std::size_t(y) * w + x] =
                albedo.channels >= 3 ? 0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2] : p[0];
        }
    Image8 out(w, h, 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float c = grey[std::size_t(y) * w + x];
            const float du = (grey[std::size_t(y) * w + std::min(x + 1, w - 1)] - c) * 0.01f;
            const float dv = (grey[std::size_t(std::max(y - 1, 0)) * w + x] - c) * 0.01f;
            Eigen::Vector3f n(-du, -dv, 1.0f);
            n.normalize();
            for (int k = 0; k < 3; ++k)
                out.at(x, y, k) =
                    static_cast<std::uint8_t>(std::lround((n[k] * 0.5f + 0.5f) * 255));
        }
    return out;
}

/// Interleaved position, normal, uv, tangent (xyz + handedness); tangents from the UV layout
/// (dP/du accumulated per vertex, Gram–Schmidt against the normal).
Result<GpuMesh> uploadMesh(const Mesh& input, const std::string& what) {
    if (auto r = input.validate(); !r)
        return makeError(Errc::BadModel, what + ": " + r.error().message);
    if (input.uvs.size() != input.vertexCount())
        return makeError(Errc::BadModel,
                         what + " has no UVs (the renderer needs a texture layout)");
    Mesh mesh = input;
    if (mesh.normals.size() != mesh.vertexCount()) mesh.recomputeNormals();
    const std::size_t n = mesh.vertexCount();
    std::vector<Eigen::Vector3f> tan(n, Eigen::Vector3f::Zero()), bit(n, Eigen::Vector3f::Zero());
    for (const auto& t : mesh.triangles) {
        const Eigen::Vector3f e1 = mesh.positions[t[1]] - mesh.positions[t[0]];
        const Eigen::Vector3f e2 = mesh.positions[t[2]] - mesh.positions[t[0]];
        const Eigen::Vector2f d1 = mesh.uvs[t[1]] - mesh.uvs[t[0]];
        const Eigen::Vector2f d2 = mesh.uvs[t[2]] - mesh.uvs[t[0]];
        const float det = d1.x() * d2.y() - d2.x() * d1.y();
        if (std::abs(det) < 1e-12f) continue;
        const Eigen::Vector3f dPdu = (e1 * d2.y() - e2 * d1.y()) / det;
        const Eigen::Vector3f dPdv = (e2 * d1.x() - e1 * d2.x()) / det;
        for (int k = 0; k < 3; ++k) {
            tan[t[k]] += dPdu;
            bit[t[k]] += dPdv;
        }
    }
    std::vector<float> v;
    v.reserve(n * 12);
    for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Vector3f& nn = mesh.normals[i];
        Eigen::Vector3f t = tan[i] - nn * nn.dot(tan[i]);
        if (t.squaredNorm() < 1e-20f) t = nn.unitOrthogonal();
        t.normalize();
        const float w = nn.cross(t).dot(bit[i]) < 0 ? -1.0f : 1.0f;
        const float a[12] = {mesh.positions[i].x(),
                             mesh.positions[i].y(),
                             mesh.positions[i].z(),
                             nn.x(),
                             nn.y(),
                             nn.z(),
                             mesh.uvs[i].x(),
                             mesh.uvs[i].y(),
                             t.x(),
                             t.y(),
                             t.z(),
                             w};
        v.insert(v.end(), a, a + 12);
    }
    std::vector<std::uint32_t> idx;
    idx.reserve(mesh.triangleCount() * 3);
    for (const auto& t : mesh.triangles)
        for (int k = 0; k < 3; ++k) idx.push_back(static_cast<std::uint32_t>(t[k]));
    GpuMesh g;
    g.vao = genVertexArray();
    g.vbo = genBuffer();
    g.ibo = genBuffer();
    glBindVertexArray(g.vao.get());
    glBindBuffer(GL_ARRAY_BUFFER, g.vbo.get());
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(v.size() * sizeof(float)), v.data(), GL_STATIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ibo.get());
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(idx.size() * 4), idx.data(), GL_STATIC_DRAW);
    const GLsizei stride = 12 * sizeof(float);
    const int sizes[4] = {3, 3, 2, 4}, offsets[4] = {0, 3, 6, 8};
    for (GLuint a = 0; a < 4; ++a) {
        glEnableVertexAttribArray(a);
        glVertexAttribPointer(a, sizes[a], GL_FLOAT, GL_FALSE, stride,
                              reinterpret_cast<const void*>(std::uintptr_t(offsets[a] * 4)));
    }
    glBindVertexArray(0);
    g.indexCount = GLsizei(idx.size());
    return g;
}

/// Mean millimetres per UV unit along u and along v (UV-area weighted |dP/du|, |dP/dv|), used
/// to turn the tsd blur widths from mm on the skin into UV offsets (a global stretch factor in
/// the spirit of GPU Gems 3 ch. 14's stretch map).
Eigen::Vector2f mmPerUv(const Mesh& mesh) {
    double su = 0, sv = 0, wsum = 0;
    for (const auto& t : mesh.triangles) {
        const Eigen::Vector3f e1 = mesh.positions[t[1]] - mesh.positions[t[0]];
        const Eigen::Vector3f e2 = mesh.positions[t[2]] - mesh.positions[t[0]];
        const Eigen::Vector2f d1 = mesh.uvs[t[1]] - mesh.uvs[t[0]];
        const Eigen::Vector2f d2 = mesh.uvs[t[2]] - mesh.uvs[t[0]];
        const float det = d1.x() * d2.y() - d2.x() * d1.y();
        if (std::abs(det) < 1e-12f) continue;
        const double area = std::abs(det) * 0.5;
        su += area * ((e1 * d2.y() - e2 * d1.y()) / det).norm();
        sv += area * ((e2 * d1.x() - e1 * d2.x()) / det).norm();
        wsum += area;
    }
    if (wsum <= 0) return {1, 1};
    return {float(su / wsum), float(sv / wsum)};
}

}  // namespace detail

}  // namespace headbooth::display
