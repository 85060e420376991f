// FixtureOptions::profilePanel: the side panel of a booth seen behind a profile. In real
// profile photographs (docs/detection.md "real photographs") a lighter, cool-coloured panel
// fills the image behind the back of the head while the face is in front of the darker main
// backdrop; the head overlaps the panel's edge, so the outline behind the head runs against a
// different background than in front of the face — the case a single backdrop model gets wrong.
#include <algorithm>
#include <cmath>
#include <limits>

#include "headbooth/pipeline/synth/fixture.h"

namespace headbooth::pipeline::synth {

void hangProfilePanel(core::ImageF& wall, const core::Mesh& mesh, const core::View& view,
                      core::ProfileSide side) {
    // Horizontal extent of the projected head (vertices above the chin's level).
    double minX = std::numeric_limits<double>::max(), maxX = std::numeric_limits<double>::lowest();
    for (const auto& p : mesh.positions) {
        const Eigen::Vector2d q = view.project(p.cast<double>());
        if (!std::isfinite(q.x())) continue;
        minX = std::min(minX, q.x());
        maxX = std::max(maxX, q.x());
    }
    if (!(maxX > minX)) return;
    // The nose points to image-left for a left profile: the back of the head is on the right.
    const bool backRight = side == core::ProfileSide::Left;
    const double edge = backRight ? minX + 0.7 * (maxX - minX) : maxX - 0.7 * (maxX - minX);
    // Lighter than the wall and bluish, with a soft fold shading across it.
    const float gain[3] = {1.45f, 1.45f, 1.75f};
    const double width = std::abs(backRight ? wall.width - edge : edge);
    for (int y = 0; y < wall.height; ++y)
        for (int x = 0; x < wall.width; ++x) {
            const double d = backRight ? x - edge : edge - x;  // distance into the panel
            if (d < 0) continue;
            const float fold =
                static_cast<float>(0.92 + 0.08 * std::cos(2 * M_PI * d / std::max(1.0, width)));
            for (int k = 0; k < 3; ++k)
                wall.at(x, y, k) = std::min(0.95f, wall.at(x, y, k) * gain[k] * fold);
        }
}

}  // namespace headbooth::pipeline::synth
