#pragma once
// The whole pipeline in one call (docs/architecture.md §2): decode → detect → register + fit →
// texture → export, each stage timed, cancellable between stages, with one report.json
// (docs/report.md, docs/report.schema.json).
//
//   auto p = Pipeline::create(cfg.pipeline);             // loads dlib, cascades, template once
//   RunOutput out = (*p)->run(inputs, options, stagingDir);
//   // out.report is complete (error null or {code, message, stage}); write it last.
//
// One Pipeline may run many pairs in sequence (the daemon's worker, the batch runner); it is not
// meant to run two pairs at once on the same instance (each worker owns one).
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "headbooth/config/pipeline.h"
#include "headbooth/pipeline/core/head_model.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/view.h"
#include "headbooth/result.h"

namespace headbooth::pipeline {

/// The photographs of one capture. Paths are read with the configured pixel limit; an image
/// given in memory (`*Image`) is used instead of its path (the path is then only reported).
struct PipelineInputs {
    std::string front, profile;
    std::string profileAlt;                        ///< optional second profile camera (other side)
    std::string frontAmbient, profileAmbient;      ///< optional no-flash frames (lighting, §3.5)
    std::optional<core::ProfileSide> profileSide;  ///< overrides pipeline.profile_side
    const core::Image8* frontImage = nullptr;
    const core::Image8* profileImage = nullptr;
};

struct RunOptions {
    /// Called at the start of each stage (fraction 0) and at its end (fraction 1), from the
    /// calling thread. Stages: "decode", "detect", "fit", "texture", "export".
    std::function<void(std::string_view stage, double fraction)> progress;
    /// Polled between stages; true stops the run with error "Cancelled".
    std::function<bool()> cancelled;
    std::string sessionId;  ///< goes into report.json and the .glb extras
    /// Export formats; empty: pipeline.export.formats.
    std::optional<std::vector<config::ExportFormat>> formats;
    /// Also write texture.png and normal.png next to the model files (the .glb embeds both).
    bool writeTexturePngs = true;
    /// Ground-truth texture (same UV layout) for PSNR/SSIM in the report (eval, benchmarks).
    const core::Image8* groundTruthTexture = nullptr;
    /// Draw the detection overlays into RunOutput (overlayFront, overlayProfile).
    bool overlays = false;
    /// Stop after the detect stage (decode and detect only; ok when detection succeeded).
    bool detectOnly = false;
    /// Keep the texture stage's debug images (weight maps, merging lines, regions, sampled
    /// pixels; docs/texture.md "CLI") in RunOutput::textureDebug and, with an outputDir, write
    /// them into `<outputDir>/debug/`, listed in the report's "outputs".
    bool textureDebug = false;
};

struct RunOutput {
    bool ok = false;
    std::optional<Error> error;  ///< set when !ok
    std::string errorStage;      ///< stage that failed ("decode", "detect", ...)
    /// Usage/input error (a file or photo the operator must fix: exit 2) rather than a
    /// processing failure (exit 1).
    bool inputError = false;
    core::HeadModel model;  ///< the textured head (empty on failure)
    /// report.json content (always complete; "outputs" lists files written into outputDir).
    nlohmann::json report;
    /// With RunOptions::overlays: detect::drawOverlays of the pair, captioned with the outcome
    /// (the error of whichever stage failed, else the warnings). On a failure they show what
    /// detection found before it. Empty when the run stopped before detection (a photo that
    /// does not decode, the same photo twice).
    core::Image8 overlayFront, overlayProfile;
    /// With RunOptions::textureDebug: the texture stage's debug images (file stem, image), e.g.
    /// `sampled_front` (the front photo's pixels the texture read).
    std::vector<std::pair<std::string, core::Image8>> textureDebug;
};

/// Error codes that mean "fix the input" (exit 2) rather than "processing failed" (exit 1).
bool isInputError(Errc code);

/// 16 lowercase hex digits: FNV-1a 64 of config::dump of a Config holding only `pipeline`,
/// followed by the bytes of the calibration files it names (the rig file when `fit.use_rig`, the
/// background plates in `detect.background_dir`). Equal configs and calibrations give equal
/// hashes on every machine; any effective change, a recalibration included, alters it.
std::string pipelineConfigHash(const config::PipelineConfig& pipeline);
/// "<version>+<git revision>", e.g. "0.1.0+3f12d3f".
std::string pipelineVersion();

class Pipeline {
  public:
    /// Loads the models the config names (dlib shape predictor and/or Haar cascades, the head
    /// template) once. Errors: "ModelMissing", template load/validation errors.
    static Result<std::unique_ptr<Pipeline>> create(const config::PipelineConfig& cfg);
    ~Pipeline();
    Pipeline(const Pipeline&) = delete;
    Pipeline& operator=(const Pipeline&) = delete;

    /// Runs all stages. When `outputDir` is non-empty (an existing, empty staging directory)
    /// the export stage writes the model files, texture.png and normal.png into it; report.json
    /// is left to the caller, to be written last. Never throws for bad input.
    RunOutput run(const PipelineInputs& inputs, const RunOptions& options = {},
                  const std::string& outputDir = {}) const;

    const config::PipelineConfig& config() const;
    /// pipelineConfigHash(config()), computed once when the pipeline is made.
    const std::string& pipelineConfigHash() const;
    double modelLoadMs() const;

  private:
    struct Impl;
    explicit Pipeline(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

/// Writes `report` as `dir/report.json` (temp file + rename).
Result<void> writeReport(const std::string& dir, const nlohmann::json& report);

/// A failure report for errors before a Pipeline exists (bad config, bad arguments).
nlohmann::json failureReport(const Error& error, const std::string& stage,
                             const std::string& configHash, const PipelineInputs& inputs,
                             const std::string& sessionId = {});

}  // namespace headbooth::pipeline
