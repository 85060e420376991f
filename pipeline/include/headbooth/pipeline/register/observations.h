#pragma once
// What registration and fitting need from the photographs, independent of which detector (or a
// fixture's ground truth) produced it. Pixel coordinates: origin top-left, integer coordinates at
// pixel centres (core/view.h).

#include <array>
#include <map>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/view.h"

namespace headbooth::pipeline::registration {

struct Observations {
    int frontWidth = 0, frontHeight = 0;
    int profileWidth = 0, profileHeight = 0;
    /// The 68 dlib/iBUG points in the front image (0–16 is the visible jaw outline).
    std::array<Eigen::Vector2d, 68> front{};
    /// Named profile points (docs/architecture.md §12.4 names) found in the profile image.
    std::map<std::string, Eigen::Vector2d> profile;
    core::Image8 frontMask;    ///< 1 channel, 255 = head (hair, ears, neck)
    core::Image8 profileMask;  ///< 1 channel, 255 = head
    core::ProfileSide side = core::ProfileSide::Left;
    /// Image scale at the subject (px/mm) when the rig is calibrated; without it the template's
    /// head width sets the scale (Kán: "we don't change head model width").
    std::optional<double> frontPxPerMm;
    std::optional<double> profilePxPerMm;
};

}  // namespace headbooth::pipeline::registration
