// Field table of [pipeline.fit] (headbooth/config/pipeline_fit.h).
#include "schema.h"

namespace headbooth::config::detail {

void describe(Schema<PipelineFitConfig>& s) {
    s.field("global_scale", &PipelineFitConfig::globalScale, "Global scale step (Kán eqs. 1-2).");
    s.field("local_transforms", &PipelineFitConfig::localTransforms,
            "Per-feature transforms (Kán eq. 3).");
    s.field("rbf", &PipelineFitConfig::rbf, "Multi-stage RBF deformation (Lempitsky et al. §2.2).");
    s.field("contour", &PipelineFitConfig::contour, "Contour adjustment (Lempitsky et al. §2.2).");
    s.field("min_scale", &PipelineFitConfig::minScale,
            "Smallest global scale relative to the template.")
        .range(0.1, 10.0);
    s.field("max_scale", &PipelineFitConfig::maxScale,
            "Largest global scale relative to the template.")
        .range(0.1, 10.0);
    s.field("rig_file", &PipelineFitConfig::rigFile,
            "Calibrated camera rig (pinhole cameras) written by `headbooth calibrate rig`; empty = "
            "<storage.state_dir>/rig/rig.json.");
    s.field("use_rig", &PipelineFitConfig::useRig,
            "Register with the rig's pinhole cameras when the rig file exists; false = always the "
            "orthographic registration.");
    s.removed("rbf_stages", "the RBF deformation always runs two stages");
    s.removed("max_displacement",
              "displacements are bounded by the contour search range and the un-flip pass");
    s.validate([](const PipelineFitConfig& c, Checker& check) {
        if (c.minScale >= c.maxScale) check.fail("min_scale", "must be less than max_scale");
    });
}

}  // namespace headbooth::config::detail
