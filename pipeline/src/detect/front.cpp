// Front view: face box + 68 landmarks (dlib), with the classic detector as fallback, and the
// checks on the result (several faces, face cut by the border, yaw, closed eyes).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <optional>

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

// Face width (px) of the second, finer HOG pass (refineBox).
constexpr int kRefineFaceWidth = 160;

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

// A finer face box: HOG's 8-pixel cells on the coarse copy quantise the box to ~1/12 of the face
// width, and the shape predictor's result depends on where the box sits. A second HOG pass on a
// crop of two box widths around the coarse box, scaled so the face is `faceWidth` pixels
// wide (twice dlib's 80-pixel window), places it more precisely; the coarse box stays
// when that pass finds nothing (docs/detection.md has the figures).
cv::Rect refineBox(const cv::Mat& grey, const cv::Rect& coarse, int faceWidth) {
    const cv::Rect crop = cv::Rect(coarse.x - coarse.width / 2, coarse.y - coarse.height / 2,
                                   2 * coarse.width, 2 * coarse.height) &
                          cv::Rect(0, 0, grey.cols, grey.rows);
    if (crop.width < 2 || crop.height < 2 || coarse.width <= 0) return coarse;
    const double s = static_cast<double>(faceWidth) / coarse.width;
    cv::Mat small;
    cv::resize(grey(crop), small, cv::Size(), s, s, s < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
    const cv::Point2d centre(coarse.x + 0.5 * coarse.width, coarse.y + 0.5 * coarse.height);
    cv::Rect best;
    double bestD = 1e18;
    for (const auto& f : dlibwrap::detectFaces(small)) {
        const cv::Rect r(crop.x + cvRound(f.box.x / s), crop.y + cvRound(f.box.y / s),
                         cvRound(f.box.width / s), cvRound(f.box.height / s));
        const double d = cv::norm(cv::Point2d(r.x + 0.5 * r.width, r.y + 0.5 * r.height) - centre);
        // The same face: centre within half the coarse box, similar size.
        if (d < 0.5 * coarse.width && r.width > 0.7 * coarse.width &&
            r.width < 1.4 * coarse.width && d < bestD)
            bestD = d, best = r;
    }
    return best.empty() ? coarse : best;
}

// iBUG-68 index of each point's mirror image (left–right swap of the face).
constexpr std::array<int, 68> kMirror = [] {
    std::array<int, 68> m{};
    for (int k = 0; k < 68; ++k) m[k] = k;
    for (int k = 0; k <= 16; ++k) m[k] = 16 - k;   // jaw
    for (int k = 17; k <= 26; ++k) m[k] = 43 - k;  // brows 17–21 ↔ 26–22
    const int pairs[][2] = {{31, 35}, {32, 34}, {36, 45}, {37, 44}, {38, 43}, {39, 42},
                            {40, 47}, {41, 46}, {48, 54}, {49, 53}, {50, 52}, {55, 59},
                            {56, 58}, {60, 64}, {61, 63}, {65, 67}};
    for (const auto& p : pairs) m[p[0]] = p[1], m[p[1]] = p[0];
    return m;
}();

// Mirror test-time averaging: the shape predictor runs on the face and on its horizontally
// flipped copy (with the mirrored box); the flipped result is mapped back (x → width − 1 − x,
// indices through kMirror) and the two are averaged. The regression trees' errors are not
// mirror-symmetric, so the average cancels part of them. The flip covers only the face's
// neighbourhood (the predictor samples pixels near the shape).
Result<std::array<cv::Point2f, 68>> mirroredLandmarks(const cv::Mat& grey, const cv::Rect& box,
                                                      const std::string& model) {
    auto direct = dlibwrap::landmarks68(grey, box, model);
    if (!direct) return direct;
    const cv::Rect crop =
        cv::Rect(box.x - box.width, box.y - box.height, 3 * box.width, 3 * box.height) &
        cv::Rect(0, 0, grey.cols, grey.rows);
    cv::Mat flipped;
    cv::flip(grey(crop), flipped, 1);
    const cv::Rect fbox(crop.width - (box.x - crop.x) - box.width, box.y - crop.y, box.width,
                        box.height);
    auto mirrored = dlibwrap::landmarks68(flipped, fbox, model);
    if (!mirrored) return mirrored;
    std::array<cv::Point2f, 68> out;
    for (int i = 0; i < 68; ++i) {
        const cv::Point2f q = (*mirrored)[kMirror[i]];
        const cv::Point2f back(static_cast<float>(crop.x + crop.width - 1) - q.x, crop.y + q.y);
        out[i] = 0.5f * ((*direct)[i] + back);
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

bool boxCut(const cv::Rect& box, cv::Size size, int margin) {
    return box.x < margin || box.y < margin || box.x + box.width > size.width - margin ||
           box.y + box.height > size.height - margin;
}

Result<FrontDetection> dlibFront(const cv::Mat& bgr, const cv::Mat& grey,
                                 const DetectParams& params, std::vector<Warning>& warnings,
                                 bool& noFace) {
    noFace = false;
    std::vector<Candidate> faces = hogFaces(grey, params.detectWidth);
    if (faces.empty() && grey.cols > params.detectWidth)
        faces = hogFaces(grey, std::min(grey.cols, 2 * params.detectWidth));
    if (faces.empty()) {
        noFace = true;
        return makeError(Errc::NoFace,
                         "front camera: no face found; the subject should face the front camera "
                         "with the whole face in the frame, eyes open and hair off the face");
    }
    std::sort(faces.begin(), faces.end(),
              [](const Candidate& a, const Candidate& b) { return a.rank > b.rank; });
    if (faces.size() > 1) {
        if (faces[1].rank >= params.ambiguousFaceRatio * faces[0].rank)
            return makeError(Errc::AmbiguousFace,
                             "front camera: " + std::to_string(faces.size()) +
                                 " faces of similar size found; only one person may stand in "
                                 "front of the camera");
        warnings.push_back({Errc::SeveralFaces, "front camera: " + std::to_string(faces.size()) +
                                                    " faces found; using the largest, most central "
                                                    "one (ask others to step out of the picture)"});
    }
    const Candidate& face = faces[0];
    if (boxCut(face.box, grey.size(), params.borderMarginPx))
        return makeError(Errc::FaceCut,
                         "front camera: the face is cut by the image border; the subject should "
                         "move to the centre of the frame (or the camera be re-aimed)");
    const cv::Rect box = refineBox(grey, face.box, kRefineFaceWidth);
    auto pts = mirroredLandmarks(grey, box, params.shapePredictor);
    if (!pts) return pts.error();
    // Box-jitter averaging: the predictor's result moves with the box (above), and neither box
    // is the better one on every face — on the synthetic suite the refined box alone put the
    // eyes of two seeds 4–5 % of the face height too narrow (EyesClosed, texture PSNR 22 dB).
    // The mean of the two boxes' (mirror-averaged) shapes has the lower error over all 68
    // points (docs/detection.md); it costs two more predictor runs (a few ms).
    if (box != face.box) {
        auto coarsePts = mirroredLandmarks(grey, face.box, params.shapePredictor);
        if (!coarsePts) return coarsePts.error();
        for (int i = 0; i < 68; ++i) (*pts)[i] = 0.5f * ((*pts)[i] + (*coarsePts)[i]);
    }
    internal::refineCheeks(grey, *pts);
    if (params.refineEyes) internal::refineEyes(bgr, *pts);
    if (params.templateOffsets) internal::applyTemplateOffsets(*pts);

    FrontDetection det;
    det.detector = "dlib";
    det.faceBox = internal::toBox(box);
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
            return makeError(Errc::FaceCut,
                             "front camera: the jaw line runs outside the image; the subject "
                             "should move to the centre of the frame");
    det.faceHeightPx = (det.landmarks[27].position - det.landmarks[8].position).norm();
    det.eyeAspect = 0.5 * (eyeAspect(det.landmarks, 36) + eyeAspect(det.landmarks, 42));
    if (params.checkEyesOpen) det.openEyes = internal::openEyeCount(grey, det, params.haarDir);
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

    Result<FrontDetection> det = makeError(Errc::NoFace, "");
    if (params.detector != FrontDetector::Classic) {
        std::vector<Warning> dlibWarnings;
        bool noFace = false;
        det = dlibFront(bgr, grey, params, dlibWarnings, noFace);
        const bool fallback = params.detector == FrontDetector::Auto &&
                              (noFace || (!det && det.error().code == Errc::ModelMissing));
        if (fallback) {
            warnings.push_back({Errc::DlibFallback,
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
                {Errc::FaceTurned, "front camera: the face is turned about " +
                                   fmt1(std::abs(det->yawDeg)) + "° to the subject's " +
                                   (det->yawDeg > 0 ? "left" : "right") + " (more than " +
                                   fmt1(params.maxYawDeg) +
                                   "°); ask the subject to look straight into the front camera"});
        if (det->openEyes == 0)
            warnings.push_back({Errc::EyesClosed,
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
