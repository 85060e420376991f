// JSON form of detection results (detect.json, report.json "detection").
#include "headbooth/pipeline/detect/detect.h"

namespace headbooth::pipeline::detect {

namespace {

nlohmann::json boxJson(const Box& b) {
    return {{"x", b.x}, {"y", b.y}, {"width", b.width}, {"height", b.height}};
}

nlohmann::json pointJson(const Eigen::Vector2d& p) {
    return nlohmann::json::array({p.x(), p.y()});
}

}  // namespace

nlohmann::json toJson(const Warning& w) {
    return {{"code", w.code}, {"message", w.message}};
}

nlohmann::json toJson(const FrontDetection& f) {
    nlohmann::json lm = nlohmann::json::array();
    nlohmann::json conf = nlohmann::json::array();
    for (const auto& l : f.landmarks) {
        lm.push_back(l.found() ? pointJson(l.position) : nlohmann::json(nullptr));
        conf.push_back(l.confidence);
    }
    nlohmann::json j = {{"detector", f.detector},
                        {"face_box", boxJson(f.faceBox)},
                        {"face_confidence", f.faceConfidence},
                        {"faces_found", f.facesFound},
                        {"landmarks", lm},
                        {"landmark_confidence", conf},
                        {"face_height_px", f.faceHeightPx}};
    if (f.detector == "dlib") {
        j["yaw_deg"] = f.yawDeg;
        j["eye_aspect"] = f.eyeAspect;
        j["open_eyes"] = f.openEyes < 0 ? nlohmann::json() : nlohmann::json(f.openEyes);
    } else {
        j["yaw_deg"] = nullptr;  // the classic detector does not estimate yaw
        j["eye_aspect"] = nullptr;
        j["open_eyes"] = nullptr;
    }
    return j;
}

nlohmann::json toJson(const ProfileDetection& p) {
    nlohmann::json lm = nlohmann::json::object();
    for (const auto& [name, l] : p.landmarks)
        lm[name] = {{"position", pointJson(l.position)}, {"confidence", l.confidence}};
    nlohmann::json probes = nlohmann::json::array();
    for (const auto& e : p.probeEnds) probes.push_back(pointJson(e));
    return {{"side", core::toString(p.side)},
            {"head_centre", pointJson(p.headCentre)},
            {"head_box", boxJson(p.headBox)},
            {"probe_ends", probes},
            {"landmarks", lm},
            {"head_height_px", p.headHeightPx},
            {"facial_contour_points", p.facialContour.size()},
            {"back_contour_points", p.backContour.size()}};
}

nlohmann::json toJson(const Silhouette& s) {
    return {
        {"method", toString(s.method)},
        {"confidence", s.confidence},
        {"box", boxJson(s.box)},
        {"neck_line_y", s.neckLineY >= 0 ? nlohmann::json(s.neckLineY) : nlohmann::json(nullptr)},
        {"contour_points", s.contour.size()}};
}

nlohmann::json toJson(const DetectionResult& r) {
    nlohmann::json w = nlohmann::json::array();
    for (const auto& x : r.warnings) w.push_back(toJson(x));
    return {{"format", "headbooth-detect/1"},
            {"front", toJson(r.front)},
            {"front_silhouette", toJson(r.frontSilhouette)},
            {"profile", toJson(r.profile)},
            {"profile_silhouette", toJson(r.profileSilhouette)},
            {"warnings", w}};
}

}  // namespace headbooth::pipeline::detect
