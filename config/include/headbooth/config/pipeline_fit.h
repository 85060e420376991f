#pragma once
// [pipeline.fit]: the template fitting steps (DESIGN.md §5.3), each switchable, and its bounds.

namespace headbooth::config {

struct PipelineFitConfig {
    bool globalScale = true;      ///< seed 2 eqs. (1)-(2)
    bool localTransforms = true;  ///< seed 2 eq. (3)
    bool rbf = true;              ///< multi-stage RBF (seed 1 §2.2)
    bool contour = true;          ///< contour adjustment (seed 1 §2.2)
    int rbfStages = 3;
    double minScale = 0.6;  ///< global scale bounds relative to the template
    double maxScale = 1.6;
    double maxDisplacement = 40.0;  ///< mm, per vertex
};

}  // namespace headbooth::config
