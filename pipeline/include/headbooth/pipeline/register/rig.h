#pragma once
// A calibrated camera rig (`headbooth calibrate rig`): the front and profile cameras as pinhole
// core::Views in one *rig frame* (mm, the front camera's frame: origin at the front camera's
// centre, x right, y down, z along its optical axis, OpenCV convention), from a chessboard seen by
// both cameras (OpenCV calib3d: Zhang's method per camera, then the stereo extrinsics with the
// intrinsics fixed).
//
// The View model has no lens distortion, so the calibration fits none (k1..k3, p1, p2 fixed at
// 0): a lens with visible distortion shows as a large reprojection error, which the report gives
// per camera.
//
// File (docs/fit.md "Rig file"), written atomically (temp file + rename):
//   {"format": "headbooth-rig/1", "created": "<ISO 8601 UTC>",
//    "board": {"type": "chessboard", "inner_corners": [9, 6], "square_mm": 30},
//    "cameras": {"front": <View JSON>, "profile": <View JSON>},   (core/view_json.h, rig frame)
//    "profile_side": "left" | "right",
//    "reprojection_rms_px": {"front": .., "profile": .., "stereo": ..},
//    "pairs": {"used": N, "files": [[front, profile], ...]}}

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "headbooth/config/config.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/view.h"
#include "headbooth/result.h"

namespace headbooth::pipeline::registration {

/// A chessboard target: inner corner counts along its rows (x) and columns (y) and the side of a
/// square. One count odd and one even keeps the corner order unambiguous (a 180° turn changes
/// the colour of the board's corner squares, which calibrateRig checks).
struct BoardSpec {
    int cornersX = 9;
    int cornersY = 6;
    double squareMm = 30.0;
    /// Board-frame position (mm, z = 0 on the board) of inner corner (i, j), row-major from the
    /// corner next to the dark corner square.
    Eigen::Vector3d corner(int i, int j) const { return {i * squareMm, j * squareMm, 0.0}; }
};

struct Rig {
    core::View front;    ///< pinhole, rig frame = this camera's frame (R = I, t = 0)
    core::View profile;  ///< pinhole, rig frame → profile camera
    core::ProfileSide side = core::ProfileSide::Left;
    BoardSpec board;
    double frontRmsPx = 0, profileRmsPx = 0;  ///< reprojection RMS of the per-camera calibration
    double stereoRmsPx = 0;                   ///< of the joint (stereo) fit, both cameras
    int pairsUsed = 0;
    std::vector<std::pair<std::string, std::string>> files;  ///< the pairs used (names)
    std::string created;                                     ///< ISO 8601 UTC
};

/// One image pair of the target, seen at the same moment by both cameras; names (file paths or
/// "capture N") appear in the error messages.
struct BoardPair {
    std::string frontName, profileName;
    core::Image8 front, profile;  ///< RGB or grey
};

struct CalibrateParams {
    BoardSpec board;
    core::ProfileSide side = core::ProfileSide::Left;
    int minPairs = 4;  ///< pairs in which both cameras saw the whole board
};

/// Estimates both cameras' intrinsics and the profile camera's pose in the rig frame.
/// Errors: "BadInput" (no pairs, mixed image sizes within a camera), "BoardNotFound" (fewer than
/// minPairs pairs with the board found in both images — the message names the files where it was
/// not found), "CalibrationFailed" (OpenCV could not solve, or a degenerate result).
Result<Rig> calibrateRig(const std::vector<BoardPair>& pairs, const CalibrateParams& params = {});

/// Board corners found in one image (sub-pixel, row-major as BoardSpec::corner), or nullopt.
std::optional<std::vector<Eigen::Vector2d>> findBoard(const core::Image8& image,
                                                      const BoardSpec& board);

nlohmann::json toJson(const Rig& rig);
/// Errors: "BadRig" naming the field that is missing or wrong.
Result<Rig> rigFromJson(const nlohmann::json& json);

/// pipeline.fit.rig_file, or <storage.state_dir>/rig/rig.json when it is empty ("" when both
/// are empty).
std::string rigFilePath(const config::Config& config);

/// The rig the pipeline registers with: nullopt when use_rig is false, rig_file is empty or no
/// file exists there (the orthographic path, Lempitsky et al. §2.1); an error when the file exists
/// but cannot be read ("BadRig"). (config::load fills an empty rig_file in from storage.state_dir.)
Result<std::optional<Rig>> rigFromConfig(const config::PipelineFitConfig& fit);

/// Writes `path` atomically (parent directories created). Errors: "NotWritable".
Result<void> storeRig(const std::string& path, const Rig& rig);
/// Errors: "NotFound", "BadRig" (not JSON or not a rig file; the message names the path).
Result<Rig> loadRig(const std::string& path);

}  // namespace headbooth::pipeline::registration
