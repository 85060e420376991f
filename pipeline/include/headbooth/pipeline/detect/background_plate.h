#pragma once
// Background plates: one photograph of the empty booth per camera, taken with the flash like
// the photos themselves, for the plate-difference silhouette (detect.h, segmentHead). They are
// stored by `headbooth calibrate background --camera front|profile` as
//   <dir>/<camera>.png        camera = front | profile
// where dir is config pipeline.detect.background_dir (default <storage.state_dir>/background),
// and picked up by the pipeline for every later capture of that camera.

#include <optional>
#include <string>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/result.h"

namespace headbooth::pipeline::detect {

/// Cameras that can have a plate.
bool isPlateCamera(const std::string& camera);

/// `<dir>/<camera>.png`.
std::string platePath(const std::string& dir, const std::string& camera);

/// Stores `image` as the plate of `camera`, creating `dir` when needed. The file is replaced
/// atomically (temp file + rename), so a reader sees the old or the new plate, never half of
/// one. Errors: "BadInput" (camera name, empty image), "NotWritable" (the directory cannot be
/// created or written; the message names it).
Result<void> storePlate(const std::string& dir, const std::string& camera,
                        const core::Image8& image);

/// The stored plate of `camera`, or nullopt when there is none (or `dir` is empty). Errors:
/// core::readImage's ("CorruptImage", ...) with the file named.
Result<std::optional<core::Image8>> loadPlate(const std::string& dir, const std::string& camera);

/// The stored plate of `camera` for `photo`: loadPlate's, nullopt when there is none. A plate
/// that cannot be read or is not the photo's size is "PlateUnusable", its message ending in
/// "not used" and the remedy: callers that go on without it (process, fit) report it as a
/// warning and take the silhouette from GrabCut.
Result<std::optional<core::Image8>> loadPlateFor(const std::string& dir, const std::string& camera,
                                                 const core::Image8& photo);

}  // namespace headbooth::pipeline::detect
