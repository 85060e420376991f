#pragma once
// Reading a photo pair from a directory: the JSON file of a fixture (fixture.json,
// docs/architecture.md §12.1) or of a stored session (capture.json, docs/report.md). Shared by
// `process` and `gallery`.
#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "headbooth/pipeline/pipeline.h"
#include "headbooth/result.h"

namespace headbooth::cli {

/// Reads a JSON file; nullopt with `problem` set when missing or malformed.
std::optional<nlohmann::json> readJson(const std::filesystem::path& path, std::string& problem);

/// Fills the inputs from a directory whose JSON file `file` names the images under "images"
/// ("front", "profile", optional "profile_alt", "front_ambient", "profile_ambient") and the
/// side under "profile_side". Error "BadInput" naming the file when it is missing, malformed
/// or incomplete.
std::optional<Error> inputsFromDirectory(const std::filesystem::path& dir, const char* file,
                                         pipeline::PipelineInputs& in);

}  // namespace headbooth::cli
