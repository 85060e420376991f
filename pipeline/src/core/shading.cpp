#include "headbooth/pipeline/core/shading.h"

#include <algorithm>
#include <cmath>

namespace headbooth::pipeline::core {

Image8 shadeLambert(const Mesh& mesh, const View& view, const ViewBuffer& buffer,
                    const LambertParams& params) {
    Image8 out(buffer.width, buffer.height, 3, 0);
    auto encode = [](float linear) {
        return std::uint8_t(
            std::lround(255.0f * std::pow(std::clamp(linear, 0.0f, 1.0f), 1 / 2.2f)));
    };
    const bool haveNormals = mesh.normals.size() == mesh.positions.size();
    const bool headlight = params.lightDirection.squaredNorm() == 0;
    const Eigen::Vector3f fixedLight =
        headlight ? Eigen::Vector3f(0, 0, 1) : Eigen::Vector3f(params.lightDirection.normalized());
    for (int y = 0; y < buffer.height; ++y)
        for (int x = 0; x < buffer.width; ++x) {
            const std::int32_t t = buffer.triangleAt(x, y);
            Eigen::Vector3f c = params.background;
            if (t != kNoTriangle) {
                const Triangle& tri = mesh.triangles[t];
                const Eigen::Vector2f& w = buffer.baryAt(x, y);
                const float w0 = 1 - w.x() - w.y();
                Eigen::Vector3f n;
                if (haveNormals)
                    n = (w0 * mesh.normals[tri[0]] + w.x() * mesh.normals[tri[1]] +
                         w.y() * mesh.normals[tri[2]])
                            .normalized();
                else
                    n = (mesh.positions[tri[1]] - mesh.positions[tri[0]])
                            .cross(mesh.positions[tri[2]] - mesh.positions[tri[0]])
                            .normalized();
                Eigen::Vector3f l = fixedLight;
                if (headlight) {
                    const Eigen::Vector3f p = w0 * mesh.positions[tri[0]] +
                                              w.x() * mesh.positions[tri[1]] +
                                              w.y() * mesh.positions[tri[2]];
                    l = view.directionToCamera(p.cast<double>()).cast<float>();
                }
                const float lambert = std::max(0.0f, n.dot(l));
                c = params.albedo * (params.ambient + params.diffuse * lambert);
            }
            for (int k = 0; k < 3; ++k) out.at(x, y, k) = encode(c[k]);
        }
    return out;
}

}  // namespace headbooth::pipeline::core
