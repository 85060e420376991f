#pragma once
// A synthetic rig-calibration target (`headbooth fixtures calibration-target`): a printed
// chessboard held at several poses in the empty booth, photographed by a fixture's two pinhole
// cameras — the same cameras (intrinsics and extrinsics, head frame of that seed's person) as
// `headbooth fixtures synth --camera pinhole --seed S` — so that `headbooth calibrate rig` can be
// checked against ground truth.
//
// Board frame: origin at inner corner (0, 0), x along a row of inner corners, y down the
// columns, z = x × y into the board (the printed side faces −z); square (0, 0) of the full
// board, next to inner corner (0, 0), is dark (registration::BoardSpec). The board faces between
// the two cameras (about 45° to each), with seeded yaw, pitch, in-plane turn and position.
//
// Output: DIR/front_NN.png, DIR/profile_NN.png (NN = 00, 01, ...) and DIR/target.json:
//   {"format": "headbooth-calibration-target/1", "seed": S, "width": W, "height": H,
//    "profile_side": "left"|"right",
//    "board": {"type": "chessboard", "inner_corners": [nx, ny], "square_mm": s},
//    "views": {"front": <View JSON>, "profile": <View JSON>},   (head frame, as fixture.json)
//    "poses": [{"front": "front_00.png", "profile": "profile_00.png",
//               "R": [[3×3]], "t": [x, y, z]}, ...]}   (board frame → head frame: X = R·b + t)

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/view.h"
#include "headbooth/pipeline/register/rig.h"
#include "headbooth/pipeline/synth/person.h"
#include "headbooth/result.h"

namespace headbooth::pipeline::synth {

struct CalibrationTargetOptions {
    std::uint64_t seed = 1;  ///< the fixture seed whose cameras photograph the board
    int width = 1600;
    int height = 1200;
    core::ProfileSide profileSide = core::ProfileSide::Left;
    int poses = 10;
    registration::BoardSpec board;
    int supersample = 3;  ///< samples per pixel along each axis
    int threads = 0;
};

struct CalibrationTarget {
    core::View front, profile;             ///< ground truth, head frame
    std::vector<Eigen::Isometry3d> poses;  ///< board frame → head frame
    std::vector<core::Image8> frontImages, profileImages;
};

/// Renders the target (no files). Errors: "BadSize" (as fixtures synth), "BadInput" (poses
/// outside 1..50, a board smaller than 3×3 inner corners or square ≤ 0).
Result<CalibrationTarget> renderCalibrationTarget(const TemplateSource& source,
                                                  const CalibrationTargetOptions& options);

/// Renders and writes the target into `dir` (created; must be empty unless `force`). Errors as
/// renderCalibrationTarget, "OutputNotEmpty", "WriteFailed". Returns the target.json content.
Result<nlohmann::json> writeCalibrationTarget(const TemplateSource& source,
                                              const CalibrationTargetOptions& options,
                                              const std::string& dir, bool force = false);

}  // namespace headbooth::pipeline::synth
