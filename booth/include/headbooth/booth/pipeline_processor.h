#pragma once
// SessionProcessor backed by the pipeline facade (pipeline/pipeline.h): what `headbooth batch`
// and the daemon's processing queue run for each stored session.
//
// A session's capture.json names its images (docs/report.md, "Session input"):
//   "images": {"front": "front.jpg", "profile": "profile.jpg",
//              "front_ambient"?: ..., "profile_ambient"?: ..., "profile_alt"?: ...},
//   "profile_side"?: "left" | "right"     (default: pipeline.profile_side)
// Each named file must be listed in capture.json "files". Outputs (head.glb, ..., texture.png,
// normal.png) go into the staging directory, report.json last, with the session id.
#include <memory>

#include "headbooth/booth/batch.h"
#include "headbooth/config/pipeline.h"
#include "headbooth/pipeline/pipeline.h"

namespace headbooth::booth {

struct ProcessorOptions {
    /// Also render preview.png: an 8-view turntable contact sheet (640×480 frames, tsd, headless
    /// EGL) — what the batch gallery shows. Off for the daemon, whose screen shows the head.
    bool contactSheet = false;
};

class PipelineSessionProcessor : public SessionProcessor {
  public:
    /// Loads the models once (Pipeline::create). Errors: the pipeline's ("ModelMissing", ...).
    static Result<std::unique_ptr<PipelineSessionProcessor>> create(
        const config::PipelineConfig& cfg, const ProcessorOptions& options = {});

    Result<void> process(const SessionInfo& session, const fs::path& outputDir,
                         const CancelToken& cancel) override;

    const std::string& pipelineConfigHash() const { return pipeline_->pipelineConfigHash(); }
    /// The report of the last process() call (also written as report.json).
    const nlohmann::json& lastReport() const { return lastReport_; }

  private:
    PipelineSessionProcessor(std::unique_ptr<pipeline::Pipeline> p, const ProcessorOptions& o)
        : pipeline_(std::move(p)), options_(o) {}
    std::unique_ptr<pipeline::Pipeline> pipeline_;
    ProcessorOptions options_;
    nlohmann::json lastReport_;
};

/// Factory for BatchRunner: one processor (and one set of loaded models) per worker. Throws
/// std::runtime_error with the pipeline's message when the models cannot be loaded.
ProcessorFactory pipelineProcessorFactory(const config::PipelineConfig& cfg,
                                          const ProcessorOptions& options = {});

}  // namespace headbooth::booth
