#include "renderer_impl.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>

namespace headbooth::display {

namespace detail {

namespace {

/// A triangle's position derivatives along the texture axes, dP/du and dP/dv (from its edges
/// and their UV differences), and the UV-space determinant; nullopt for a triangle with no UV
/// area.
struct UvDerivatives {
    Eigen::Vector3f dPdu, dPdv;
    float det;
};
std::optional<UvDerivatives> uvDerivatives(const Mesh& mesh, const pipeline::core::Triangle& t) {
    const Eigen::Vector3f e1 = mesh.positions[t[1]] - mesh.positions[t[0]];
    const Eigen::Vector3f e2 = mesh.positions[t[2]] - mesh.positions[t[0]];
    const Eigen::Vector2f d1 = mesh.uvs[t[1]] - mesh.uvs[t[0]];
    const Eigen::Vector2f d2 = mesh.uvs[t[2]] - mesh.uvs[t[0]];
    const float det = d1.x() * d2.y() - d2.x() * d1.y();
    if (std::abs(det) < 1e-12f) return std::nullopt;
    return UvDerivatives{(e1 * d2.y() - e2 * d1.y()) / det, (e2 * d1.x() - e1 * d2.x()) / det, det};
}

}  // namespace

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
        const auto d = uvDerivatives(mesh, t);
        if (!d) continue;
        for (int k = 0; k < 3; ++k) {
            tan[t[k]] += d->dPdu;
            bit[t[k]] += d->dPdv;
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
        const auto d = uvDerivatives(mesh, t);
        if (!d) continue;
        const double area = std::abs(d->det) * 0.5;
        su += area * d->dPdu.norm();
        sv += area * d->dPdv.norm();
        wsum += area;
    }
    if (wsum <= 0) return {1, 1};
    return {float(su / wsum), float(sv / wsum)};
}

}  // namespace detail

}  // namespace headbooth::display
