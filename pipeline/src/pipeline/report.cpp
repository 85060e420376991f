// report.json (docs/report.md): the parts built from the stages' results, the file's atomic
// write and the report of a run that failed before the pipeline ran.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "headbooth/config/version.h"
#include "headbooth/pipeline/core/view_json.h"
#include "headbooth/pipeline/pipeline.h"
#include "headbooth/utc_time.h"
#include "pipeline_internal.h"

namespace headbooth::pipeline {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

json pointOrNull(const detect::Landmark& l) {
    if (!l.found()) return nullptr;
    return json::array({l.position.x(), l.position.y()});
}

json boxJson(const detect::Box& b) {
    return json::array({b.x, b.y, b.width, b.height});
}

json silhouetteJson(const detect::Silhouette& s) {
    return {{"method", detect::toString(s.method)},
            {"confidence", s.confidence},
            {"box", boxJson(s.box)},
            {"neck_line_y", s.neckLineY >= 0 ? json(s.neckLineY) : json(nullptr)}};
}

}  // namespace

void detail::addTextureMetrics(const texture::TextureResult& tex, json& m, json& warnings) {
    m["seam_step"] = tex.metrics.seam.step255;
    m["detail_retention"] = tex.metrics.detailRetention;
    m["blank_fraction"] = tex.metrics.blankFraction;
    m["blank_beyond_frame_fraction"] = tex.metrics.blankBeyondFrameFraction;
    m["texture_method"] = texture::toString(tex.method);
    m["texture_size"] = tex.texture.width;  // the atlas edge this capture used
    if (tex.metrics.groundTruth) {
        m["texture_psnr_db"] = tex.metrics.groundTruth->psnr;
        m["texture_ssim"] = tex.metrics.groundTruth->ssim;
    }
    m["texture_cpu_ms"] = tex.timings.cpu;
    const texture::TextureTimings& t = tex.timings;
    m["texture_steps_ms"] = {{"surface", t.surface}, {"mapping", t.mapping},
                             {"lighting", t.lighting}, {"lines", t.lines},
                             {"merge", t.merge},       {"compensation", t.compensation},
                             {"blank", t.blank},       {"normal", t.normal},
                             {"metrics", t.metrics}};
    if (tex.metrics.blankFraction > kBlankFilledWarnFraction) {
        std::ostringstream msg;
        msg.precision(1);
        msg << std::fixed << "no photograph saw " << 100.0 * tex.metrics.blankFraction
            << " % of the head's texture (limit " << 100.0 * kBlankFilledWarnFraction
            << " %): that part is filled from the colours around it";
        if (tex.metrics.blankBeyondFrameFraction > 0.5 * tex.metrics.blankFraction)
            msg << "; " << 100.0 * tex.metrics.blankBeyondFrameFraction
                << " % lies outside the photographs' frames (widen the cameras' framing)";
        warnings.push_back(
            {{"code", Errc::TextureFilled}, {"message", msg.str()}, {"stage", "texture"}});
    }
}

json detail::detectionJson(const detect::DetectionResult& r) {
    json front = json::object(), profile = json::object();
    json lm = json::array(), conf = json::array();
    for (const auto& l : r.front.landmarks) {
        lm.push_back(pointOrNull(l));
        conf.push_back(l.confidence);
    }
    front = {{"box", boxJson(r.front.faceBox)},
             {"confidence", r.front.faceConfidence},
             {"landmarks", lm},
             {"landmark_confidence", conf},
             {"faces_found", r.front.facesFound},
             {"face_height_px", r.front.faceHeightPx},
             {"silhouette", silhouetteJson(r.frontSilhouette)}};
    if (r.front.detector == "dlib") front["yaw_deg"] = r.front.yawDeg;
    json plm = json::object(), pconf = json::object();
    double minConf = 1.0;
    for (const auto& [name, l] : r.profile.landmarks) {
        if (!l.found()) continue;
        plm[name] = json::array({l.position.x(), l.position.y()});
        pconf[name] = l.confidence;
        minConf = std::min(minConf, l.confidence);
    }
    profile = {{"box", boxJson(r.profile.headBox)},
               {"confidence", plm.empty() ? 0.0 : r.profileSilhouette.confidence},
               {"side", core::toString(r.profile.side)},
               {"landmarks", plm},
               {"landmark_confidence", pconf},
               {"head_height_px", r.profile.headHeightPx},
               {"silhouette", silhouetteJson(r.profileSilhouette)}};
    return {{"detector", r.front.detector}, {"front", front}, {"profile", profile}};
}

json detail::viewJson(const core::View& v, const registration::CorrectionWarp* warp) {
    const auto P = v.projectionMatrix();
    json rows = json::array();
    for (int i = 0; i < 3; ++i) rows.push_back({P(i, 0), P(i, 1), P(i, 2), P(i, 3)});
    json j = {
        {"P", rows},
        {"width", v.width},
        {"height", v.height},
        {"projection", v.projection == core::Projection::Pinhole ? "pinhole" : "orthographic"},
        {"correction_warp_centres", warp ? warp->size() : 0},
        {"camera", core::toJson(v)}};
    if (warp && warp->size() > 0) {
        json centres = json::array(), weights = json::array();
        for (int i = 0; i < warp->size(); ++i) {
            centres.push_back({warp->centres[i].x(), warp->centres[i].y()});
            weights.push_back({warp->weights[i].x(), warp->weights[i].y()});
        }
        j["correction_warp"] = {{"kernel", "wendland_c2"},
                                {"radius_px", warp->radiusPx},
                                {"max_offset_px", warp->maxOffsetPx()},
                                {"centres", centres},
                                {"weights", weights}};
    }
    return j;
}

json detail::inputJson(const std::string& path, const core::Image8* img) {
    json j = {{"path", path}};
    if (img && img->width > 0) {
        j["width"] = img->width;
        j["height"] = img->height;
    }
    return j;
}

std::string pipelineVersion() {
    return std::string(versionString()) + "+" + gitRevision();
}

Result<void> writeReport(const std::string& dir, const nlohmann::json& report) {
    const fs::path path = fs::path(dir) / "report.json";
    const fs::path tmp = fs::path(dir) / ".report.json.tmp";
    {
        std::ofstream f(tmp);
        f << report.dump(2) << "\n";
        f.close();
        if (!f) {
            std::error_code ec;
            fs::remove(tmp, ec);
            return makeError(Errc::WriteFailed, path.string() + ": cannot write");
        }
    }
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) return makeError(Errc::WriteFailed, path.string() + ": " + ec.message());
    return {};
}

nlohmann::json failureReport(const Error& error, const std::string& stage, const std::string& hash,
                             const PipelineInputs& inputs, const std::string& sessionId) {
    json in = json::object();
    if (!inputs.front.empty()) in["front"] = {{"path", inputs.front}};
    if (!inputs.profile.empty()) in["profile"] = {{"path", inputs.profile}};
    if (!inputs.profileAlt.empty()) in["profile_alt"] = {{"path", inputs.profileAlt}};
    if (inputs.profileSide) in["profile_side"] = core::toString(*inputs.profileSide);
    return {{"format", "headbooth-report/1"},
            {"pipeline_version", pipelineVersion()},
            {"config_hash", hash.empty() ? std::string(16, '0') : hash},
            {"session_id", sessionId.empty() ? json(nullptr) : json(sessionId)},
            {"started", utcTimestamp()},
            {"inputs", in},
            {"timings_ms", {{"total", 0.0}}},
            {"warnings", json::array()},
            {"error", {{"code", error.code}, {"message", error.message}, {"stage", stage}}}};
}

}  // namespace headbooth::pipeline
