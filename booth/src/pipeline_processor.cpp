// PipelineSessionProcessor: a stored session through the pipeline facade.
#include "headbooth/booth/pipeline_processor.h"

#include <chrono>
#include <stdexcept>

#include "headbooth/display/contact_sheet.h"

namespace headbooth::booth {

namespace {

using json = nlohmann::json;

/// The session's images from capture.json, checked against its "files" list.
Result<pipeline::PipelineInputs> sessionInputs(const SessionInfo& s) {
    const json& c = s.capture;
    const std::string where = (s.path / "capture.json").string();
    if (!c.is_object() || !c.contains("images") || !c["images"].is_object())
        return makeError(Errc::BadInput, where +
                                             ": no \"images\" object naming the front and "
                                             "profile files");
    std::vector<std::string> listed;
    if (c.contains("files") && c["files"].is_array())
        for (const auto& f : c["files"])
            if (f.is_object() && f.contains("name") && f["name"].is_string())
                listed.push_back(f["name"].get<std::string>());
    pipeline::PipelineInputs in;
    const json& im = c["images"];
    for (const auto& [key, target] : std::initializer_list<std::pair<const char*, std::string*>>{
             {"front", &in.front},
             {"profile", &in.profile},
             {"profile_alt", &in.profileAlt},
             {"front_ambient", &in.frontAmbient},
             {"profile_ambient", &in.profileAmbient}}) {
        if (!im.contains(key)) continue;
        if (!im[key].is_string())
            return makeError(Errc::BadInput, where + ": images." + key + " is not a file name");
        const std::string name = im[key].get<std::string>();
        if (name.find('/') != std::string::npos || name.empty() || name[0] == '.')
            return makeError(Errc::BadInput, where + ": images." + key + " '" + name +
                                                 "' is not a plain file name of the session");
        if (std::find(listed.begin(), listed.end(), name) == listed.end())
            return makeError(Errc::BadInput, where + ": images." + key + " '" + name +
                                                 "' is not among the capture's files");
        *target = (s.path / name).string();
    }
    if (in.front.empty() || in.profile.empty())
        return makeError(Errc::BadInput, where + ": images must name both front and profile");
    if (c.contains("profile_side")) {
        if (c["profile_side"] == "left")
            in.profileSide = pipeline::core::ProfileSide::Left;
        else if (c["profile_side"] == "right")
            in.profileSide = pipeline::core::ProfileSide::Right;
        else
            return makeError(Errc::BadInput,
                             where + ": profile_side must be \"left\" or \"right\"");
    }
    return in;
}

}  // namespace

Result<std::unique_ptr<PipelineSessionProcessor>> PipelineSessionProcessor::create(
    const config::PipelineConfig& cfg, const ProcessorOptions& options) {
    auto p = pipeline::Pipeline::create(cfg);
    if (!p) return p.error();
    return std::unique_ptr<PipelineSessionProcessor>(
        new PipelineSessionProcessor(std::move(*p), options));
}

Result<void> PipelineSessionProcessor::process(const SessionInfo& session,
                                               const fs::path& outputDir,
                                               const CancelToken& cancel) {
    auto in = sessionInputs(session);
    if (!in) {
        lastReport_ = pipeline::failureReport(in.error(), "input", pipeline_->pipelineConfigHash(),
                                              {}, session.id);
        if (auto w = pipeline::writeReport(outputDir.string(), lastReport_); !w) return w;
        return in.error();
    }
    pipeline::RunOptions opt;
    opt.sessionId = session.id;
    opt.cancelled = [&cancel] { return cancel.cancelled(); };
    auto out = pipeline_->run(*in, opt, outputDir.string());
    lastReport_ = out.report;
    if (!out.ok) {
        // Staged files of a failed run must not be published with the error report.
        std::error_code ec;
        for (const auto& e : fs::directory_iterator(outputDir, ec)) fs::remove_all(e.path(), ec);
    }
    if (out.ok && options_.contactSheet) {
        // A missing preview is a warning: the head itself is complete.
        const auto t0 = std::chrono::steady_clock::now();
        const fs::path file = outputDir / "preview.png";
        auto sheet = display::renderContactSheet(out.model, 640, 480);
        auto written =
            sheet ? pipeline::core::writeImage(file.string(), *sheet) : Result<void>(sheet.error());
        if (written) {
            lastReport_["outputs"]["preview"] = "preview.png";
            lastReport_["timings_ms"]["preview"] =
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                    .count();
        } else {
            lastReport_["warnings"].push_back(
                {{"code", Errc::PreviewFailed},
                 {"message", "no contact sheet: " + errcName(written.error().code) + ": " +
                                 written.error().message},
                 {"stage", "preview"}});
        }
    }
    if (auto w = pipeline::writeReport(outputDir.string(), lastReport_); !w) return w;
    if (!out.ok) return *out.error;
    return {};
}

ProcessorFactory pipelineProcessorFactory(const config::PipelineConfig& cfg,
                                          const ProcessorOptions& options) {
    return [cfg, options]() -> std::unique_ptr<SessionProcessor> {
        auto p = PipelineSessionProcessor::create(cfg, options);
        if (!p) throw std::runtime_error(errcName(p.error().code) + ": " + p.error().message);
        return std::move(*p);
    };
}

}  // namespace headbooth::booth
