// Field table of [pipeline.detect] (headbooth/config/pipeline_detect.h).
#include "schema.h"

namespace headbooth::config::detail {

void describe(Schema<PipelineDetectConfig>& s) {
    s.field("detector", &PipelineDetectConfig::detector,
            "Front landmark detector; auto = dlib, falling back to classic (Haar + skin tone).")
        .names(kDetectors);
    s.field("shape_predictor", &PipelineDetectConfig::shapePredictor,
            "dlib 68-landmark model (Debian libdlib-data).");
    s.field("haar_dir", &PipelineDetectConfig::haarDir,
            "Directory of the OpenCV Haar cascades (Debian opencv-data).");
    s.field("background_dir", &PipelineDetectConfig::backgroundDir,
            "Background plates front.png / profile.png written by `headbooth calibrate "
            "background`, used for the plate-difference silhouette; empty = "
            "<storage.state_dir>/background.");
}

}  // namespace headbooth::config::detail
