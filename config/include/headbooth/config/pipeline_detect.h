#pragma once
// [pipeline.detect]: face / landmark / silhouette detection (pipeline/detect).

#include <string>

#include "headbooth/config/enum_names.h"

namespace headbooth::config {

enum class Detector { Auto, Dlib, Classic };
inline constexpr EnumTable<Detector, 3> kDetectors{
    {{Detector::Auto, "auto"}, {Detector::Dlib, "dlib"}, {Detector::Classic, "classic"}}};
constexpr std::string_view toString(Detector v) {
    return nameOf(kDetectors, v);
}

struct PipelineDetectConfig {
    Detector detector = Detector::Auto;  ///< auto: dlib, falling back to classic
    std::string shapePredictor = "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";
    std::string haarDir = "/usr/share/opencv4/haarcascades";
    /// Background plates <camera>.png (`headbooth calibrate background`); empty in a file means
    /// <storage.state_dir>/background, filled in by the loader.
    std::string backgroundDir;
};

}  // namespace headbooth::config
