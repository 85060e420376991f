#include "headbooth/pipeline/model/template_preview.h"

#include <algorithm>
#include <cmath>

#include "headbooth/pipeline/core/rasterizer.h"
#include "headbooth/pipeline/core/shading.h"

namespace headbooth::pipeline::model {

std::vector<std::pair<std::string, core::Image8>> renderPreviews(const core::Mesh& mesh,
                                                                 const PreviewOptions& options) {
    using core::View;
    const core::Bounds3 b = core::bounds(mesh);
    const Eigen::Vector3d centre = b.centre().cast<double>();
    const double extent = std::max({b.size().x(), b.size().y(), b.size().z()}) * 1.1;
    const double scale = std::min(options.width, options.height) / std::max(1.0, extent);
    core::Mesh shaded = mesh;
    if (shaded.normals.size() != shaded.positions.size()) shaded.recomputeNormals();

    const double yaw34 = 35.0 * M_PI / 180.0;
    Eigen::Matrix3d threeQuarter =
        View::frontRotation() *
        Eigen::AngleAxisd(-yaw34, Eigen::Vector3d::UnitY()).toRotationMatrix();
    Eigen::Matrix3d back = View::frontRotation() *
                           Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const std::pair<std::string, Eigen::Matrix3d> views[] = {
        {"front", View::frontRotation()},
        {"profile", View::profileRotation(core::ProfileSide::Left)},
        {"three_quarter", threeQuarter},
        {"back", back}};
    std::vector<std::pair<std::string, core::Image8>> out;
    for (const auto& [name, R] : views) {
        const View v = View::orthographic(name, options.width, options.height, R, scale, centre,
                                          options.width / 2.0, options.height / 2.0);
        const core::ViewBuffer buf = core::rasterizeView(shaded, v);
        core::LambertParams lp;
        // Key light above and to the camera's left, so relief reads.
        const Eigen::Vector3d toCam = v.directionToCamera(centre);
        const Eigen::Vector3d up(0, 1, 0);
        const Eigen::Vector3d left = up.cross(toCam).normalized();
        lp.lightDirection = (toCam + 0.35 * up + 0.3 * left).normalized().cast<float>();
        core::Image8 img = core::shadeLambert(shaded, v, buf, lp);
        if (options.markLandmarks)
            for (std::int32_t id : options.landmarks) {
                if (id < 0 || std::size_t(id) >= mesh.positions.size()) continue;
                const Eigen::Vector3d p = mesh.positions[id].cast<double>();
                const Eigen::Vector2d px = v.project(p);
                const int cx = int(std::lround(px.x())), cy = int(std::lround(px.y()));
                if (cx < 0 || cy < 0 || cx >= v.width || cy >= v.height) continue;
                // Only where the vertex is visible (its depth matches the buffer).
                if (buf.depthAt(cx, cy) + 1.0 < v.depth(p)) continue;
                for (int dy = -2; dy <= 2; ++dy)
                    for (int dx = -2; dx <= 2; ++dx) {
                        const int x = cx + dx, y = cy + dy;
                        if (x < 0 || y < 0 || x >= v.width || y >= v.height) continue;
                        img.at(x, y, 0) = 255;
                        img.at(x, y, 1) = 0;
                        img.at(x, y, 2) = 0;
                    }
            }
        out.emplace_back(name, std::move(img));
    }
    return out;
}

}  // namespace headbooth::pipeline::model
