#pragma once
// `headbooth gallery`: the pairs of a folder (layout in docs/cli.md "Gallery"), their outcomes,
// and the summary.json + index.html written for them.
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "headbooth/pipeline/pipeline.h"

namespace headbooth::cli::gallery {

/// One front + profile pair found in the folder.
struct Pair {
    std::string id;    ///< "<folder>/<front stem>+<profile stem>", e.g. "021/front_high+left_high"
    std::string slug;  ///< file-name-safe id: its output folder under pairs/
    std::string sideFrom;  ///< where the profile side came from: "name", "pair.json", ...
    pipeline::PipelineInputs inputs;
    std::string problem;  ///< set when the folder names a pair it cannot run (BadInput)
};

/// The pairs of `root`: `root` itself and each of its sub-folders (not deeper), in name order,
/// each folder by the first rule that applies:
///  - fixture.json or capture.json: the one pair it names, with its profile side;
///  - else every front<S>.{jpg,jpeg,png} with each left<S>.* (profile side left), right<S>.*
///    (right) and profile<S>.* (the side from pair.json's "profile_side", else unset: the
///    command line or pipeline.profile_side), for any suffix S ("", "_high", ...).
std::vector<Pair> findPairs(const std::filesystem::path& root);

/// What running one pair gave.
struct Outcome {
    const Pair* pair = nullptr;
    bool ok = false;
    std::string errorCode, errorMessage, errorStage;    ///< errorCode: the Errc name
    nlohmann::json warnings = nlohmann::json::array();  ///< [{code, message, stage}]
    nlohmann::json timings = nlohmann::json::object();  ///< report.json "timings_ms"
    std::string profileSide;                            ///< the side the run assumed
    /// Files written under pairs/<slug>/, relative to the gallery folder (empty: none).
    std::string overlayFront, overlayProfile, turntable, report;
};

struct RunInfo {
    std::string mode;  ///< "detect" or "process"
    std::string pairsDir;
    bool wrongSide = false;
    int jobs = 1;
    double seconds = 0;
};

/// summary.json: the run and, per pair, outcome, codes, messages, timings and files.
nlohmann::json summaryJson(const RunInfo& info, const std::vector<Outcome>& outcomes);

/// index.html: counts per outcome and error code, then one card per pair (failures first, by
/// error code, then by id) with the reason, the warnings, both overlays and the turntable. Every
/// image is referenced relative to `dir` (opens offline).
Result<void> writeHtml(const std::filesystem::path& dir, const RunInfo& info,
                       const std::vector<Outcome>& outcomes);

/// Writes `text` to `path` through a temporary file and a rename.
Result<void> writeText(const std::filesystem::path& path, const std::string& text);

}  // namespace headbooth::cli::gallery
