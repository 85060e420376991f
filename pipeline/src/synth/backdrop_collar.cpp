// FixtureOptions::collar: a garment under the head of the profile views. In the real profile
// photographs (docs/detection.md "real photographs") hoods, collars and shirts join the neck;
// they are neither backdrop- nor head-coloured, and an outline that only separates head from
// backdrop runs on over them. Painted into the backdrop albedo, so the head in front of it
// stays the ground truth: a saturated red band from just under the chin to the bottom
// of the frame, across the back of the neck to the border behind it and past the throat in front,
// rising behind the neck as a collar does.
#include <algorithm>
#include <cmath>
#include <limits>

#include "headbooth/pipeline/synth/fixture.h"

namespace headbooth::pipeline::synth {

void dressCollar(core::ImageF& wall, const core::Mesh& mesh, const core::View& view,
                 core::ProfileSide side) {
    double minX = std::numeric_limits<double>::max(), maxX = std::numeric_limits<double>::lowest();
    double minY = minX, maxY = maxX;
    for (const auto& p : mesh.positions) {
        const Eigen::Vector2d q = view.project(p.cast<double>());
        if (!std::isfinite(q.x()) || !std::isfinite(q.y())) continue;
        minX = std::min(minX, q.x());
        maxX = std::max(maxX, q.x());
        minY = std::min(minY, q.y());
        maxY = std::max(maxY, q.y());
    }
    if (!(maxX > minX) || !(maxY > minY)) return;
    const double w = maxX - minX, h = maxY - minY;
    // The nose points to image-left for a left profile: the back of the neck is on the right.
    const bool backRight = side == core::ProfileSide::Left;
    const double front = backRight ? minX + 0.2 * w : maxX - 0.2 * w;  // past the throat
    const double top = minY + 0.8 * h;  // just under the chin (the mesh ends at the neck cut)
    const float colour[3] = {0.7f, 0.07f, 0.09f};
    for (int y = 0; y < wall.height; ++y)
        for (int x = 0; x < wall.width; ++x) {
            const double d = backRight ? x - front : front - x;  // towards the back
            if (d < 0) continue;
            // The collar rises by up to 0.15 head heights behind the neck.
            const double rise = 0.15 * h * std::min(1.0, d / std::max(1.0, 0.6 * w));
            if (y < top - rise) continue;
            for (int k = 0; k < 3; ++k) wall.at(x, y, k) = colour[k];
        }
}

}  // namespace headbooth::pipeline::synth
