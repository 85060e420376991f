// Kán §3.2 "classic" front detector: Haar cascade face and eyes (Viola–Jones with the
// extended Haar feature set, OpenCV's cascades from Debian opencv-data), YCrCb skin-tone
// segmentation in the CrCb plane, and geometric priors for nose and mouth (Debian ships no nose
// or mouth cascade), refined by the dark lip line and the lips' redness.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>

#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "internal.h"

namespace headbooth::pipeline::detect::internal {

namespace {

struct Cascades {
    cv::CascadeClassifier face, eye, eyeGlasses;
    std::string error;
};

// Cascades are loaded once; CascadeClassifier::detectMultiScale is not safe to call on one
// object from two threads, so detection holds this mutex (the classic path is the fallback and
// is fast enough serialised).
std::mutex& cascadeMutex() {
    static std::mutex m;
    return m;
}

// One set of cascades per directory (config pipeline.detect.haar_dir), loaded on first use and
// kept; callers hold cascadeMutex().
Cascades& cascades(const std::string& dir) {
    static std::map<std::string, std::unique_ptr<Cascades>> loaded;
    auto& slot = loaded[dir];
    if (slot) return *slot;
    slot = std::make_unique<Cascades>();
    Cascades& k = *slot;
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec)) {
        k.error = "Haar cascade directory " + (dir.empty() ? std::string("\"\"") : dir) +
                  " does not exist (pipeline.detect.haar_dir; the default comes with the Debian "
                  "package opencv-data)";
        return k;
    }
    auto load = [&](cv::CascadeClassifier& cc, const char* name) {
        const std::string path = dir + "/" + name;
        bool ok = false;
        try {
            ok = cc.load(path);
        } catch (const cv::Exception&) {
            ok = false;
        }
        if (!ok && k.error.empty())
            k.error = "Haar cascade " + path +
                      " cannot be loaded (pipeline.detect.haar_dir; install opencv-data)";
    };
    load(k.face, "haarcascade_frontalface_alt2.xml");
    load(k.eye, "haarcascade_eye.xml");
    load(k.eyeGlasses, "haarcascade_eye_tree_eyeglasses.xml");
    return k;
}

struct EyeGuess {
    cv::Point2d centre;
    double width;  // eye corner-to-corner width estimate
    double confidence;
};

// Dark-weighted centroid inside an eye box: the iris and pupil are the darkest part of the eye
// region; brows lie in the box's top third and are excluded.
cv::Point2d irisCentre(const cv::Mat& grey, const cv::Rect& eyeBox) {
    cv::Rect inner(eyeBox.x + eyeBox.width / 6, eyeBox.y + eyeBox.height / 3, eyeBox.width * 2 / 3,
                   eyeBox.height / 2);
    inner &= cv::Rect(0, 0, grey.cols, grey.rows);
    if (inner.empty()) return {eyeBox.x + eyeBox.width * 0.5, eyeBox.y + eyeBox.height * 0.55};
    cv::Mat roi;
    cv::GaussianBlur(grey(inner), roi, cv::Size(0, 0), std::max(1.0, inner.width / 25.0));
    double minV, maxV;
    cv::minMaxLoc(roi, &minV, &maxV);
    const double thr = minV + 0.35 * (maxV - minV);
    double sx = 0, sy = 0, sw = 0;
    for (int y = 0; y < roi.rows; ++y)
        for (int x = 0; x < roi.cols; ++x) {
            const double v = roi.at<std::uint8_t>(y, x);
            if (v < thr) {
                const double w = thr - v;
                sx += w * x, sy += w * y, sw += w;
            }
        }
    if (sw <= 0) return {eyeBox.x + eyeBox.width * 0.5, eyeBox.y + eyeBox.height * 0.55};
    return {inner.x + sx / sw, inner.y + sy / sw};
}

// Picks one eye in each half of the face's upper part, preferring pairs at a similar height.
bool pickEyes(const std::vector<cv::Rect>& eyes, const cv::Rect& face, cv::Rect& left,
              cv::Rect& right) {
    double best = -1;
    const double midX = face.x + face.width * 0.5;
    for (const auto& a : eyes)
        for (const auto& b : eyes) {
            const double ax = a.x + a.width * 0.5, bx = b.x + b.width * 0.5;
            if (!(ax < midX && bx > midX)) continue;
            const double ay = a.y + a.height * 0.5, by = b.y + b.height * 0.5;
            const double dy = std::abs(ay - by) / face.height;
            const double sep = (bx - ax) / face.width;
            if (dy > 0.12 || sep < 0.25 || sep > 0.75) continue;
            const double sizeSim = std::min(a.width, b.width) / double(std::max(a.width, b.width));
            const double score = sizeSim - 2.0 * dy - std::abs(sep - 0.42);
            if (score > best) best = score, left = a, right = b;
        }
    return best > -1;
}

void setPoint(FrontDetection& d, int i, cv::Point2d p, double c) {
    d.landmarks[i].position = {p.x, p.y};
    d.landmarks[i].confidence = c;
}

}  // namespace

Result<void> preloadHaar(const std::string& dir) {
    std::lock_guard lock(cascadeMutex());
    const Cascades& cc = cascades(dir);
    if (!cc.error.empty()) return makeError(Errc::ModelMissing, cc.error);
    return {};
}

int openEyeCount(const cv::Mat& grey, const FrontDetection& det, const std::string& haarDir) {
    std::lock_guard lock(cascadeMutex());
    Cascades& cc = cascades(haarDir);
    if (!cc.error.empty()) return -1;
    int open = 0;
    for (const int first : {36, 42}) {
        Eigen::Vector2d c = Eigen::Vector2d::Zero();
        for (int i = first; i < first + 6; ++i) c += det.landmarks[i].position / 6.0;
        const double w = (det.landmarks[first].position - det.landmarks[first + 3].position).norm();
        if (w < 4) continue;
        // The eye with its brow and lids, scaled so the eye is 40 px wide (the cascades' 20 px
        // window then sees it at about twice its training size, found at scales 24–80 px).
        const cv::Rect win = cv::Rect(cvRound(c.x() - w), cvRound(c.y() - 0.9 * w), cvRound(2 * w),
                                      cvRound(1.8 * w)) &
                             cv::Rect(0, 0, grey.cols, grey.rows);
        if (win.width < 4 || win.height < 4) continue;
        cv::Mat roi;
        const double s = 40.0 / w;
        cv::resize(grey(win), roi, cv::Size(), s, s, s < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
        std::vector<cv::Rect> found;
        cc.eye.detectMultiScale(roi, found, 1.05, 3, 0, cv::Size(24, 24), cv::Size(80, 80));
        if (found.empty())
            cc.eyeGlasses.detectMultiScale(roi, found, 1.05, 3, 0, cv::Size(24, 24),
                                           cv::Size(80, 80));
        if (!found.empty()) ++open;
    }
    return open;
}

Result<FrontDetection> classicFront(const cv::Mat& bgr, const cv::Mat& grey,
                                    const DetectParams& params, std::vector<Warning>& warnings) {
    std::lock_guard lock(cascadeMutex());
    Cascades& cc = cascades(params.haarDir);
    if (!cc.error.empty()) return makeError(Errc::ModelMissing, "front camera: " + cc.error);

    // Face: Haar on a downscaled, equalised copy.
    const double s = std::min(1.0, static_cast<double>(params.detectWidth) / grey.cols);
    cv::Mat small;
    cv::resize(grey, small, cv::Size(), s, s, cv::INTER_AREA);
    cv::equalizeHist(small, small);
    std::vector<cv::Rect> faces;
    std::vector<int> rejectLevels;
    std::vector<double> weights;
    const int minSide = std::max(24, small.cols / 10);
    cc.face.detectMultiScale(small, faces, rejectLevels, weights, 1.08, 4, 0,
                             cv::Size(minSide, minSide), cv::Size(), true);
    struct Cand {
        cv::Rect box;
        double weight, rank;
    };
    std::vector<Cand> cands;
    for (std::size_t i = 0; i < faces.size(); ++i) {
        const cv::Rect& f = faces[i];
        cv::Rect r(cvRound(f.x / s), cvRound(f.y / s), cvRound(f.width / s), cvRound(f.height / s));
        cands.push_back({r, i < weights.size() ? weights[i] : 1.0, faceRank(r, grey.size())});
    }
    if (cands.empty())
        return makeError(Errc::NoFace,
                         "front camera: no face found; the subject should face the front camera "
                         "with the whole face in the frame, eyes open and hair off the face");
    std::sort(cands.begin(), cands.end(),
              [](const Cand& a, const Cand& b) { return a.rank > b.rank; });
    if (cands.size() > 1) {
        if (cands[1].rank >= params.ambiguousFaceRatio * cands[0].rank)
            return makeError(Errc::AmbiguousFace,
                             "front camera: " + std::to_string(cands.size()) +
                                 " faces of similar size found; only one person may stand in "
                                 "front of the camera");
        warnings.push_back({Errc::SeveralFaces, "front camera: " + std::to_string(cands.size()) +
                                                    " faces found; using the largest, most central "
                                                    "one (ask others to step out of the picture)"});
    }
    const cv::Rect face = cands[0].box;
    const int m = params.borderMarginPx;
    if (face.x < m || face.y < m || face.br().x > grey.cols - m || face.br().y > grey.rows - m)
        return makeError(Errc::FaceCut,
                         "front camera: the face is cut by the image border; the subject should "
                         "move to the centre of the frame (or the camera be re-aimed)");

    FrontDetection det;
    det.detector = "classic";
    det.faceBox = toBox(face);
    det.facesFound = static_cast<int>(cands.size());
    det.faceConfidence = 1.0 / (1.0 + std::exp(-0.5 * cands[0].weight));

    // Eyes: Haar in the upper part of the face, on a copy where the face is ~240 px wide.
    const cv::Rect upper = cv::Rect(face.x, face.y + face.height / 6, face.width, face.height / 2) &
                           cv::Rect(0, 0, grey.cols, grey.rows);
    const double es = std::min(1.0, 240.0 / face.width);
    cv::Mat eyeRoi;
    cv::resize(grey(upper), eyeRoi, cv::Size(), es, es, cv::INTER_AREA);
    cv::equalizeHist(eyeRoi, eyeRoi);
    std::vector<cv::Rect> eyes;
    const int minEye = std::max(10, static_cast<int>(face.width * es * 0.12));
    const int maxEye = static_cast<int>(face.width * es * 0.4);
    cc.eye.detectMultiScale(eyeRoi, eyes, 1.05, 3, 0, cv::Size(minEye, minEye),
                            cv::Size(maxEye, maxEye));
    auto toFull = [&](const cv::Rect& r) {
        return cv::Rect(upper.x + cvRound(r.x / es), upper.y + cvRound(r.y / es),
                        cvRound(r.width / es), cvRound(r.height / es));
    };
    for (auto& e : eyes) e = toFull(e);
    cv::Rect le, re;
    bool eyesFound = pickEyes(eyes, face, le, re);
    if (!eyesFound) {
        std::vector<cv::Rect> g;
        cc.eyeGlasses.detectMultiScale(eyeRoi, g, 1.05, 3, 0, cv::Size(minEye, minEye),
                                       cv::Size(maxEye, maxEye));
        for (auto& e : g) e = toFull(e);
        eyesFound = pickEyes(g, face, le, re);
    }
    EyeGuess eye[2];  // [0] image-left (subject's right), [1] image-right
    if (eyesFound) {
        const cv::Rect boxes[2] = {le, re};
        for (int k = 0; k < 2; ++k) {
            eye[k].centre = irisCentre(grey, boxes[k]);
            eye[k].width = 0.55 * boxes[k].width;
            eye[k].confidence = 0.8;
        }
    } else {
        // Prior of the Haar face box geometry (OpenCV's frontal cascades put the eyes at about
        // 30% / 70% of the width and 38% of the height).
        for (int k = 0; k < 2; ++k) {
            eye[k].centre = {face.x + face.width * (k == 0 ? 0.31 : 0.69),
                             face.y + face.height * 0.39};
            eye[k].width = 0.16 * face.width;
            eye[k].confidence = 0.3;
        }
        warnings.push_back({Errc::ClassicApprox,
                            "front camera: the eyes were not found by the classic detector; eye "
                            "positions are estimated from the face box"});
    }
    // Eye landmark rings (iBUG order: 36/42 leftmost corner, then upper lid, 39/45 rightmost,
    // lower lid), an almond of height 1/3 of the width about the eye centre.
    for (int k = 0; k < 2; ++k) {
        const int b = k == 0 ? 36 : 42;
        const double w = eye[k].width, h = w / 3.0;
        const cv::Point2d c = eye[k].centre;
        const cv::Point2d off[6] = {{-w / 2, 0}, {-w / 6, -h / 2}, {w / 6, -h / 2},
                                    {w / 2, 0},  {w / 6, h / 2},   {-w / 6, h / 2}};
        for (int i = 0; i < 6; ++i) setPoint(det, b + i, c + off[i], eye[k].confidence);
    }

    // Nose and mouth from anthropometric proportions of the interocular vector d (Farkas):
    // nose tip ≈ 0.72·|d| below the eye line, stomion ≈ 1.15·|d|, mouth width ≈ 0.80·|d|.
    const cv::Point2d mid = 0.5 * (eye[0].centre + eye[1].centre);
    const cv::Point2d d = eye[1].centre - eye[0].centre;
    const double iod = std::hypot(d.x, d.y);
    const cv::Point2d ux = d / iod, uy(-ux.y, ux.x);  // uy points down the face
    cv::Point2d noseTip = mid + 0.72 * iod * uy;      // prior, refined below
    cv::Point2d stomion = mid + 1.15 * iod * uy;
    double halfMouth = 0.40 * iod;

    // Refinement: the lip line is the darkest row of a band around the prior, and the lips are
    // redder (higher Cr) than the surrounding skin, which gives the corners.
    {
        const cv::Rect band =
            cv::Rect(cvRound(stomion.x - 0.35 * iod), cvRound(stomion.y - 0.22 * iod),
                     cvRound(0.7 * iod), cvRound(0.44 * iod)) &
            cv::Rect(0, 0, grey.cols, grey.rows);
        if (band.height > 4 && band.width > 4) {
            cv::Mat rows;
            cv::Mat blurred;
            cv::GaussianBlur(grey(band), blurred, cv::Size(0, 0), std::max(1.0, iod / 60.0));
            cv::reduce(blurred, rows, 1, cv::REDUCE_AVG, CV_64F);
            cv::Point minLoc;
            cv::minMaxLoc(rows, nullptr, nullptr, &minLoc, nullptr);
            stomion.y = band.y + minLoc.y;
        }
        cv::Mat ycrcb;
        const cv::Rect mw =
            cv::Rect(cvRound(stomion.x - 0.6 * iod), cvRound(stomion.y - 0.18 * iod),
                     cvRound(1.2 * iod), cvRound(0.36 * iod)) &
            cv::Rect(0, 0, grey.cols, grey.rows);
        if (mw.width > 8 && mw.height > 4) {
            cv::cvtColor(bgr(mw), ycrcb, cv::COLOR_BGR2YCrCb);
            cv::Mat cr;
            cv::extractChannel(ycrcb, cr, 1);
            cv::GaussianBlur(cr, cr, cv::Size(0, 0), std::max(1.0, iod / 80.0));
            cv::Mat lips;
            cv::threshold(cr, lips, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
            const cv::Mat blob =
                componentAt(lips, cv::Point(cvRound(stomion.x - mw.x), cvRound(stomion.y - mw.y)));
            std::vector<cv::Point> pts;
            cv::findNonZero(blob, pts);
            if (!pts.empty()) {
                int minX = mw.width, maxX = -1;
                for (const auto& p : pts) minX = std::min(minX, p.x), maxX = std::max(maxX, p.x);
                const double w = maxX - minX;
                // Accept only a plausible mouth width (0.6–1.1 of the interocular distance).
                if (w > 0.6 * iod && w < 1.1 * iod) {
                    halfMouth = 0.5 * w;
                    stomion.x = mw.x + 0.5 * (minX + maxX);
                }
            }
        }
    }
    // Nose tip from the image: on the face's midline, the underside of the nose (nostrils,
    // columella) is the darkest row between the eyes and the upper lip, and the tip is the
    // brightness maximum just above it (it faces the camera and its flash). The midline grey
    // profile is a band of ±0.12·|d| about the eye midpoint's column, smoothed along it.
    {
        const double hw = std::max(1.0, 0.12 * iod);
        const int y0 = cvRound(mid.y + 0.3 * iod), y1 = cvRound(stomion.y - 0.25 * iod);
        const cv::Rect band = cv::Rect(cvRound(mid.x - hw), y0, cvRound(2 * hw + 1), y1 - y0) &
                              cv::Rect(0, 0, grey.cols, grey.rows);
        if (band.height > 8 && band.width > 0 && band.y == y0) {
            cv::Mat rows;
            cv::reduce(grey(band), rows, 1, cv::REDUCE_AVG, CV_64F);
            cv::GaussianBlur(rows, rows, cv::Size(1, 0), 1.0, std::max(0.5, 0.02 * iod));
            const auto v = [&](int i) { return rows.at<double>(i, 0); };
            int dark = 0;
            for (int i = 1; i < rows.rows; ++i)
                if (v(i) < v(dark)) dark = i;
            int tip = dark;
            while (tip > 0 && v(tip - 1) >= v(tip)) --tip;
            // Accept a clear shadow only (15 % darker than the tip) that is not at the band's
            // ends (there the profile is cut, not at an extremum).
            if (dark > 0 && dark < rows.rows - 1 && tip > 0 && v(dark) < 0.85 * v(tip))
                noseTip = mid + (band.y + tip - mid.y) * uy;
        }
    }
    const double cNose = 0.4 * eye[0].confidence, cMouth = 0.5 * eye[0].confidence;
    setPoint(det, 30, noseTip, cNose);
    setPoint(det, 33, mid + 0.86 * iod * uy, cNose);
    setPoint(det, 31, mid + 0.82 * iod * uy - 0.28 * iod * ux, cNose);
    setPoint(det, 35, mid + 0.82 * iod * uy + 0.28 * iod * ux, cNose);
    setPoint(det, 48, stomion - halfMouth * ux, cMouth);
    setPoint(det, 54, stomion + halfMouth * ux, cMouth);
    setPoint(det, 62, stomion, cMouth);
    setPoint(det, 66, stomion, cMouth);
    setPoint(det, 51, stomion - 0.17 * iod * uy, cMouth * 0.8);
    setPoint(det, 57, stomion + 0.22 * iod * uy, cMouth * 0.8);
    // Face height (landmark 27 to 8) ≈ 1.95 interocular distances for adult proportions.
    det.faceHeightPx = 1.95 * iod;
    det.eyeAspect = 0.0;
    det.yawDeg = 0.0;
    return det;
}

}  // namespace headbooth::pipeline::detect::internal
