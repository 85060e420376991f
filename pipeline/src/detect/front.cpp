// Front view: face box + 68 landmarks (dlib), with the classic detector as fallback, and the
// checks on the result (several faces, face cut by the border, yaw, closed eyes).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "dlib_backend.h"
#include "headbooth/pipeline/core/image_cv.h"
#include "internal.h"

namespace headbooth::pipeline::detect {

using internal::faceRank;

namespace {

std::string fmt1(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
}

struct Candidate {
    cv::Rect box;  // full-resolution pixels
    double score;
    double rank;
};

// Runs HOG on a copy about `width` pixels wide; boxes scaled back to full resolution.
std::vector<Candidate> hogFaces(const cv::Mat& grey, int width) {
    const double s = std::min(1.0, static_cast<double>(width) / grey.cols);
    cv::Mat small;
    if (s < 1.0)
        cv::resize(grey, small, cv::Size(), s, s, cv::INTER_AREA);
    else
        small = grey;
    std::vector<Candidate> out;
    for (const auto& f : dlibwrap::detectFaces(small)) {
        cv::Rect r(cvRound(f.box.x / s), cvRound(f.box.y / s), cvRound(f.box.width / s),
                   cvRound(f.box.height / s));
        out.push_back({r, f.score, faceRank(r, grey.size())});
    }
    return out;
}

// Eye aspect ratio (Soukupová & Čech 2016): mean vertical lid distance over corner distance.
double eyeAspect(const std::array<Landmark, 68>& l, int first) {
    auto p = [&](int i) { return l[first + i].position; };
    const double w = (p(0) - p(3)).norm();
    if (w <= 0) return 0.0;
    return ((p(1) - p(5)).norm() + (p(2) - p(4)).norm()) / (2.0 * w);
}

// Head yaw from six landmarks and a generic 3D face (nose tip, chin, outer eye corners, mouth
// corners; mm, x towards the subject's left, y up, z towards the camera) with solvePnP under a
// pinhole of focal length = image width. + = subject turned towards their left (nose towards
// image right).
double estimateYaw(const std::array<Landmark, 68>& l, cv::Size size) {
    const std::vector<cv::Point3d> model = {
        {0.0, 0.0, 0.0},        // 30 nose tip
        {0.0, -63.6, -12.5},    // 8 chin
        {-43.3, 32.7, -26.0},   // 36 subject's right eye outer corner (image left)
        {43.3, 32.7, -26.0},    // 45 left eye outer corner
        {-28.9, -28.9, -24.1},  // 48 right mouth corner
        {28.9, -28.9, -24.1}};  // 54 left mouth corner
    const int idx[6] = {30, 8, 36, 45, 48, 54};
    std::vector<cv::Point2d> image;
    for (int i : idx) image.emplace_back(l[i].position.x(), l[i].position.y());
    // Model frame → camera frame (x right, y down, z forward): mirror x (the subject's left is
    // image right already, so x stays), flip y and z.
    std::vector<cv::Point3d> cam;
    for (const auto& p : model) cam.emplace_back(p.x, -p.y, -p.z);
    const double f = size.width;
    cv::Matx33d K(f, 0, size.width / 2.0, 0, f, size.height / 2.0, 0, 0, 1);
    cv::Vec3d rvec, tvec;
    if (!cv::solvePnP(cam, image, K, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_ITERATIVE))
        return 0.0;
    cv::Matx33d R;
    cv::Rodrigues(rvec, R);
    // The model's forward axis (towards the camera, -z in camera frame) after rotation; yaw is
    // its angle about the vertical axis.
    const cv::Vec3d fwd = R * cv::Vec3d(0, 0, -1);
    return std::atan2(fwd[0], -fwd[2]) * 180.0 / M_PI;
}

bool boxCut(const cv::Rect& box, cv::Size size, int margin) {
    return box.x < margin || box.y < margin || box.x + box.width > size.width - margin ||
           box.y + box.height > size.height - margin;
}

Result<FrontDetection> dlibFront(const cv::Mat& grey, const DetectParams& params,
                                 std::vector<Warning>& warnings, bool& noFace) {
    noFace = false;
    std::vector<Candidate> faces = hogFaces(grey, params.detectWidth);
    if (faces.empty() && grey.cols > params.detectWidth)
        faces = hogFaces(grey, std::min(grey.cols, 2 * params.detectWidth));
    if (faces.empty()) {
        noFace = true;
        return makeError("NoFace",
                         "front camera: no face found; the subject should face the front camera "
                         "with the whole face in the frame, eyes open and hair off the face");
    }
    std::sort(faces.begin(), faces.end(),
              [](const Candidate& a, const Candidate& b) { return a.rank > b.rank; });
    if (faces.size() > 1) {
        if (faces[1].rank >= params.ambiguousFaceRatio * faces[0].rank)
            return makeError("AmbiguousFace",
                             "front camera: " + std::to_string(faces.size()) +
                                 " faces of similar size found; only one person may stand in "
                                 "front of the camera");
        warnings.push_back({"SeveralFaces", "front camera: " + std::to_string(faces.size()) +
                                                " faces found; using the largest, most central "
                                                "one (ask others to step out of the picture)"});
    }
    const Candidate& face = faces[0];
    if (boxCut(face.box, grey.size(), params.borderMarginPx))
        return makeError("FaceCut",
                         "front camera: the face is cut by the image border; the subject should "
                         "move to the centre of the frame (or the camera be re-aimed)");
    auto pts = dlibwrap::landmarks68(grey, face.box);
    if (!pts) return pts.error();

    FrontDetection det;
    det.detector = "dlib";
    det.faceBox = internal::toBox(face.box);
    det.facesFound = static_cast<int>(faces.size());
    det.faceConfidence = 1.0 / (1.0 + std::exp(-2.0 * (face.score + 0.25)));
    for (int i = 0; i < 68; ++i) {
        const cv::Point2f p = (*pts)[i];
        det.landmarks[i].position = {p.x, p.y};
        const bool inside = p.x >= 0 && p.y >= 0 && p.x < grey.cols && p.y < grey.rows;
        det.landmarks[i].confidence = inside ? det.faceConfidence : 0.0;
    }
    for (int i = 0; i <= 16; ++i)
        if (!det.landmarks[i].found())
            return makeError("FaceCut",
                             "front camera: the jaw line runs outside the image; the subject "
                             "should move to the centre of the frame");
    det.faceHeightPx = (det.landmarks[27].position - det.landmarks[8].position).norm();
    det.eyeAspect = 0.5 * (eyeAspect(det.landmarks, 36) + eyeAspect(det.landmarks, 42));
    det.yawDeg = estimateYaw(det.landmarks, grey.size());
    return det;
}

}  // namespace

Result<FrontDetection> detectFront(const Image8& rgb, const DetectParams& params,
                                   std::vector<Warning>& warnings) {
    if (auto ok = internal::checkImage(rgb, "front", params); !ok) return ok.error();
    cv::Mat bgr = core::toMat(rgb);
    if (bgr.channels() == 1) cv::cvtColor(bgr, bgr, cv::COLOR_GRAY2BGR);
    cv::Mat grey;
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);

    Result<FrontDetection> det = makeError("NoFace", "");
    if (params.detector != FrontDetector::Classic) {
        std::vector<Warning> dlibWarnings;
        bool noFace = false;
        det = dlibFront(grey, params, dlibWarnings, noFace);
        const bool fallback = params.detector == FrontDetector::Auto &&
                              (noFace || (!det && det.error().code == "ModelMissing"));
        if (fallback) {
            warnings.push_back({"DlibFallback", "front camera: dlib found no face (" +
                                                    det.error().message +
                                                    "); the classic Haar detector was used"});
            det = internal::classicFront(bgr, grey, params, warnings);
        } else {
            warnings.insert(warnings.end(), dlibWarnings.begin(), dlibWarnings.end());
        }
    } else {
        det = internal::classicFront(bgr, grey, params, warnings);
    }
    if (!det) return det;

    if (det->detector == "dlib") {
        if (std::abs(det->yawDeg) > params.maxYawDeg)
            warnings.push_back(
                {"FaceTurned", "front camera: the face is turned about " +
                                   fmt1(std::abs(det->yawDeg)) + "° to the subject's " +
                                   (det->yawDeg > 0 ? "left" : "right") + " (more than " +
                                   fmt1(params.maxYawDeg) +
                                   "°); ask the subject to look straight into the front camera"});
        if (det->eyeAspect < params.minEyeAspect)
            warnings.push_back({"EyesClosed",
                                "front camera: the eyes look closed; retake the photo with the "
                                "subject's eyes open (the flash may have made them blink)"});
    }
    return det;
}

Result<void> preloadModels(FrontDetector detector) {
    if (detector != FrontDetector::Classic) {
        auto r = dlibwrap::preload();
        if (!r && detector == FrontDetector::Dlib) return r;
    }
    return internal::preloadHaar();
}

}  // namespace headbooth::pipeline::detect
