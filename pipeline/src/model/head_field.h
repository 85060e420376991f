#pragma once
// Implicit description of the built-in head: a signed-distance-like field F (mm, < 0 inside)
// built from ellipsoids, capsules and spheres joined with smooth unions/subtractions. Every
// paired feature is evaluated at |x|, so F is exactly symmetric in X. Anthropometric targets
// (adult mean, mm): vertex–menton ≈ 230, breadth ≈ 150, length ≈ 190, interpupillary 63,
// mouth width 50, nose protrusion (pronasale − subnasale) ≈ 20.

#include <Eigen/Core>

namespace headbooth::pipeline::model::detail {

using V3 = Eigen::Vector3d;

/// The head field. Internal to pipeline/model.
double headField(const V3& p);

// Anatomical anchor values shared by the field and the landmark placement (head frame, mm).
inline constexpr double kEyeX = 31.5;      ///< pupil |x| (interpupillary 63)
inline constexpr double kEyeY = 0.0;       ///< pupil height
inline constexpr double kEyeZ = 63.0;      ///< eyeball centre z
inline constexpr double kEyeballR = 12.0;  ///< eyeball radius
inline constexpr double kLidR = 13.8;      ///< eyelid shell radius (lid thickness 1.8 mm)
inline constexpr double kEyeHalfWidth = 15.0;
inline constexpr double kEyeUpper = 5.0;  ///< upper lid margin height above the fissure axis
inline constexpr double kEyeLower = 4.2;  ///< lower lid margin depth below the axis
inline constexpr double kEyeTilt = 0.06;  ///< fissure slope, outer corner up (rad)
inline constexpr double kMouthY = -65.5;  ///< stomion height
inline constexpr double kMouthHalfWidth = 25.0;

/// Eye fissure: for the eye at +x, the lid-margin curve. `t` in [−1, 1] runs inner (−1) to outer
/// (+1) corner; `upper` chooses the margin. Returns (x, y) in the head frame.
Eigen::Vector2d eyeMargin(double t, bool upper);

}  // namespace headbooth::pipeline::model::detail
