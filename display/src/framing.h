#pragma once
// Internal: framing the turning head. The turntable turns the model about the vertical axis
// (head +Y) through its bounding box's centre, so over a whole turn it sweeps a solid of
// revolution. The framing is computed once from that solid, not per angle: the camera stays put
// while the head turns, and the whole model (skull, hair, neck, eyes) is inside the viewport at
// every angle.
//
// The solid is bounded by stacked slabs, each a cylinder about the axis that holds every part
// of every triangle between its two heights (its radius is the largest distance from the axis
// of any vertex of a triangle that reaches into the slab: a triangle lies within the cylinder
// of its farthest vertex). Each cylinder lies inside the convex hull of its two rims, taken as
// regular polygons circumscribing the circles, so the projections of the rim corners bound the
// projection of the whole swept model through any pinhole camera in front of it.
//
// No GL: the renderer (renderer_head.cpp) and the tests use it.

#include <vector>

#include <Eigen/Core>

#include "headbooth/display/renderer.h"
#include "headbooth/pipeline/core/mesh.h"
#include "headbooth/pipeline/core/view.h"

namespace headbooth::display::detail {

struct TurningEnvelope {
    /// The look-at point: on the turning axis, at the middle of the model's height (mm).
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    /// Rim corners of the slabs relative to `centre` (head frame, mm), before any turn.
    std::vector<Eigen::Vector3d> corners;
    double radius = 0;  ///< largest distance of a corner from `centre`, mm
    bool empty() const { return corners.empty(); }
};

/// The envelope of `meshes` turning about the vertical axis through `axis` (only its x and z
/// matter). `slabs` horizontal slabs over the meshes' height, rims as `sides`-gons.
TurningEnvelope turningEnvelope(const std::vector<const pipeline::core::Mesh*>& meshes,
                                const Eigen::Vector3f& axis, int slabs = 40, int sides = 32);

/// Where the camera stands for a viewport: distance from the envelope's centre along the optical
/// axis and the principal point that centres the envelope's projection.
struct Framing {
    int width = 0, height = 0;  ///< the viewport it was computed for
    double focal = 1;           ///< px, from TurntableOptions::fovYDegrees and the height
    double distance = 0;        ///< mm
    double cx = 0, cy = 0;      ///< principal point, px (row 0 at the top)
};

/// The rotation from the head frame to the turntable camera: the front camera's, raised by the
/// tilt (looking down), the head turned by `angleDegrees` about +Y (positive turns +Z to +X).
Eigen::Matrix3d turntableRotation(double tiltDegrees, double angleDegrees);

/// The closest camera (never closer than `o.distanceMm`) at which the envelope's projection
/// spans at most `o.fill` of the viewport's width and of its height, and the principal point
/// that centres it. An empty envelope gets the look-at point in the middle at `o.distanceMm`
/// (or 1 m).
Framing frameEnvelope(const TurningEnvelope& envelope, const TurntableOptions& o, int width,
                      int height);

/// The turntable camera of `framing` with the head turned by `angleDegrees`.
pipeline::core::View turntableView(const TurningEnvelope& envelope, const Framing& framing,
                                   double tiltDegrees, double angleDegrees);

}  // namespace headbooth::display::detail
