// Front view: face box + 68 landmarks (dlib), with the classic detector as fallback, and the
// checks on the result (several faces, face cut by the border, yaw, closed eyes).
#include <algorithm>
#include <cmath>
#include <cstdio>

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

// Head yaw from the nose tip's offset between the face outline points (landmarks 1 and 15,
// at the cheekbones). Model: the head turns about a vertical axis near the tragi; the outline
// points stay on the silhouette (≈ ±W/2 from the axis, W the face width), the nose tip is
// about 0.7·W in front of the axis, so its offset from the outline midpoint is
// 0.7·W·sin(yaw) and yaw = asin(offset / (0.7·W)). + = subject turned towards their left
// (nose towards image right).
double estimateYaw(const std::array<Landmark, 68>& l) {
    const Eigen::Vector2d a = l[1].position, b = l[15].position, nose = l[30].position;
    const Eigen::Vector2d axis = b - a;
    const double w = axis.norm();
    if (w <= 0) return 0.0;
    const double offset = (nose - 0.5 * (a + b)).dot(axis / w);
    return std::asin(std::clamp(offset / (0.7 * w), -1.0, 1.0)) * 180.0 / M_PI;
}

// Open-eye contrast: the interquartile grey range inside the eye outline (landmarks
// first..first+5) relative to the median. An open eye shows dark iris and bright sclera
// (≈ 0.5–1); a closed lid is skin (≈ 0.1). dlib's shape model tends to keep the lids apart on a
// closed eye, so the eye aspect ratio alone misses many closed eyes.
double eyeContrast(const cv::Mat& grey, const std::array<Landmark, 68>& l, int first) {
    std::vector<cv::Point> poly;
    for (int i = first; i < first + 6; ++i)
        poly.emplace_back(cvRound(l[i].position.x()), cvRound(l[i].position.y()));
    const cv::Rect box = cv::boundingRect(poly) & cv::Rect(0, 0, grey.cols, grey.rows);
    if (box.width < 3 || box.height < 2) return 1.0;
    cv::Mat m = cv::Mat::zeros(box.size(), CV_8UC1);
    for (auto& q : poly) q -= box.tl();
    cv::fillConvexPoly(m, poly, cv::Scalar(255));
    std::vector<int> v;
    for (int y = 0; y < box.height; ++y)
        for (int x = 0; x < box.width; ++x)
            if (m.at<std::uint8_t>(y, x)) v.push_back(grey.at<std::uint8_t>(box.y + y, box.x + x));
    if (v.size() < 6) return 1.0;
    std::sort(v.begin(), v.end());
    const double q1 = v[v.size() / 4], q2 = v[v.size() / 2], q3 = v[v.size() * 3 / 4];
    return (q3 - q1) / std::max(1.0, q2);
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
    auto pts = dlibwrap::landmarks68(grey, face.box, params.shapePredictor);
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
    det.eyeContrast =
        0.5 * (eyeContrast(grey, det.landmarks, 36) + eyeContrast(grey, det.landmarks, 42));
    det.yawDeg = estimateYaw(det.landmarks);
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
            warnings.push_back({"DlibFallback",
                                std::string("front camera: ") +
                                    (noFace ? "dlib found no face (" : "dlib cannot be used (") +
                                    det.error().message + "); the classic Haar detector was used"});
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
        if (det->eyeAspect < params.minEyeAspect || det->eyeContrast < params.minEyeContrast)
            warnings.push_back({"EyesClosed",
                                "front camera: the eyes look closed; retake the photo with the "
                                "subject's eyes open (the flash may have made them blink)"});
    }
    return det;
}

Result<void> preloadModels(const DetectParams& params) {
    if (params.detector != FrontDetector::Classic) {
        auto r = dlibwrap::preload(params.shapePredictor);
        // auto falls back to classic (with a DlibFallback warning naming the model) per photo.
        if (!r && params.detector == FrontDetector::Dlib) return r;
    }
    return internal::preloadHaar(params.haarDir);
}

Result<void> preloadModels(FrontDetector detector) {
    DetectParams p;
    p.detector = detector;
    return preloadModels(p);
}

}  // namespace headbooth::pipeline::detect
