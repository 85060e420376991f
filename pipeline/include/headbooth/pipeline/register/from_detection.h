#pragma once
// Adapter: a detect::DetectionResult (pixels of each view, docs/architecture.md §5.1) as the
// detector-independent registration::Observations that registerViews and fit::fitHead take.

#include <optional>

#include "headbooth/pipeline/detect/detect.h"
#include "headbooth/pipeline/register/observations.h"
#include "headbooth/result.h"

namespace headbooth::pipeline::registration {

/// Copies the 68 front landmarks, the found (confidence > 0) named profile landmarks and both
/// silhouette masks; image sizes come from the masks. `frontPxPerMm` / `profilePxPerMm` are the
/// calibrated image scales when known (orthographic rig), otherwise the template sets the scale.
/// Errors: "WeakDetection" when a front landmark the fit needs (all 68: 0–16 drive the jaw
/// contour, 17–67 are fit targets) was not found (e.g. the classic fallback detector), or a
/// silhouette mask is missing — the message lists the indices.
Result<Observations> observationsFrom(const detect::DetectionResult& det,
                                      std::optional<double> frontPxPerMm = std::nullopt,
                                      std::optional<double> profilePxPerMm = std::nullopt);

}  // namespace headbooth::pipeline::registration
