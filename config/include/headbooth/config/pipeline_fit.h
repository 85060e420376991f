#pragma once
// [pipeline.fit]: the template fitting steps (docs/architecture.md §5.3), each switchable, and its
// bounds.

#include <string>

namespace headbooth::config {

struct PipelineFitConfig {
    bool globalScale = true;      ///< Kán eqs. (1)-(2)
    bool localTransforms = true;  ///< Kán eq. (3)
    bool rbf = true;              ///< multi-stage RBF (Lempitsky et al. §2.2)
    bool contour = true;          ///< contour adjustment (Lempitsky et al. §2.2)
    double minScale = 0.6;  ///< global scale bounds relative to the template
    double maxScale = 1.6;
    /// Calibrated camera rig written by `headbooth calibrate rig`; empty =
    /// <storage.state_dir>/rig/rig.json (registration::rigFilePath).
    std::string rigFile;
    /// Register with the rig's pinhole cameras when the rig file exists (otherwise, and when
    /// false, the orthographic registration of Lempitsky et al. §2.1).
    bool useRig = true;
};

}  // namespace headbooth::config
