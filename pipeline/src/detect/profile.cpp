// Profile analysis after seed 2 §3.2 / Fig. 8: the silhouette is median filtered, the head
// centre is the mean of the head pixels, moving probes leave it in every direction and stop at
// the first background pixel, and their end points give the head bounding box. The facial
// contour (the silhouette's face side, from the vertex down to the neck line — what seed 2's
// probes from the border give) is smoothed and its extrema give the profile landmarks; the back
// contour gives the opisthocranion.
//
// Frame: image pixels (x right, y down). "Anterior" a = −x when the nose points to image-left
// (left profile, DESIGN.md §3), a = +x when it points right.
#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/core/image_cv.h"
#include "internal.h"

namespace headbooth::pipeline::detect {

using namespace internal;

namespace {

using Vec = Eigen::Vector2d;

// Gaussian smoothing of an open polyline (index domain), ends clamped.
std::vector<Vec> smoothPolyline(const std::vector<Vec>& p, double sigma) {
    if (sigma <= 0 || p.size() < 3) return p;
    const int r = static_cast<int>(std::ceil(3 * sigma));
    std::vector<double> w(2 * r + 1);
    for (int k = -r; k <= r; ++k) w[k + r] = std::exp(-0.5 * k * k / (sigma * sigma));
    std::vector<Vec> out(p.size());
    const int n = static_cast<int>(p.size());
    for (int i = 0; i < n; ++i) {
        Vec s = Vec::Zero();
        double ws = 0;
        for (int k = -r; k <= r; ++k) {
            const int j = std::clamp(i + k, 0, n - 1);
            s += w[k + r] * p[j];
            ws += w[k + r];
        }
        out[i] = s / ws;
    }
    return out;
}

// Index of the extremum of f over contour indices [from, to) whose y lies in [y0, y1].
template <typename F>
int argBest(const std::vector<Vec>& c, int from, int to, double y0, double y1, F score) {
    int best = -1;
    double bestV = -std::numeric_limits<double>::infinity();
    for (int i = std::max(0, from); i < std::min<int>(to, c.size()); ++i) {
        if (c[i].y() < y0 || c[i].y() > y1) continue;
        const double v = score(c[i]);
        if (v > bestV) bestV = v, best = i;
    }
    return best;
}

// Prominence of an extremum at i: how far f(i) stands above the lower of the two minima of f
// within ±win indices (scaled by `unit`, clamped to [0, 1]).
template <typename F>
double prominence(const std::vector<Vec>& c, int i, int win, F f, double unit) {
    if (i < 0) return 0;
    double lo1 = f(c[i]), lo2 = f(c[i]);
    for (int k = 1; k <= win; ++k) {
        if (i - k >= 0) lo1 = std::min(lo1, f(c[i - k]));
        if (i + k < static_cast<int>(c.size())) lo2 = std::min(lo2, f(c[i + k]));
    }
    return std::clamp((f(c[i]) - std::max(lo1, lo2)) / unit, 0.0, 1.0);
}

std::string sideWord(ProfileSide s) {
    return s == ProfileSide::Left ? "left" : "right";
}

}  // namespace

Result<ProfileDetection> analyseProfile(const Image8& rgb, const Silhouette& silhouette,
                                        const DetectParams& params,
                                        std::vector<Warning>& warnings) {
    if (silhouette.mask.empty())
        return makeError("NoHead", "profile camera: no head outline to analyse");
    cv::Mat mask = core::toMat(silhouette.mask).clone();
    const int ap = std::max(3, cvRound(5 * mask.cols / 1600.0)) | 1;
    cv::medianBlur(mask, mask, ap);
    mask = largestComponent(mask);
    if (cv::countNonZero(mask) < 100)
        return makeError("NoHead", "profile camera: the head outline is too small to analyse");

    ProfileDetection det;
    // Head centre: mean of the head pixels (seed 2: "linear interpolation of skin tone colored
    // pixels' coordinates"; we use the whole silhouette, which includes hair).
    const cv::Moments mo = cv::moments(mask, true);
    det.headCentre = {mo.m10 / mo.m00, mo.m01 / mo.m00};
    // Moving probes from the centre, one pixel per step, stopping at the first background pixel.
    double minX = 1e9, minY = 1e9, maxX = -1e9, maxY = -1e9;
    for (int k = 0; k < params.probeCount; ++k) {
        const double th = 2 * M_PI * k / params.probeCount;
        const Vec dir(std::cos(th), std::sin(th));
        Vec p = det.headCentre;
        for (;;) {
            const Vec q = p + dir;
            const int x = cvRound(q.x()), y = cvRound(q.y());
            if (x < 0 || y < 0 || x >= mask.cols || y >= mask.rows ||
                mask.at<std::uint8_t>(y, x) == 0)
                break;
            p = q;
        }
        det.probeEnds.push_back(p);
        minX = std::min(minX, p.x()), maxX = std::max(maxX, p.x());
        minY = std::min(minY, p.y()), maxY = std::max(maxY, p.y());
    }
    det.headBox =
        Box{cvFloor(minX), cvFloor(minY), cvCeil(maxX - minX) + 1, cvCeil(maxY - minY) + 1};

    // Outer contour and its vertex (top-most point; the middle of a flat top run).
    std::vector<cv::Point> raw = outerContour(mask);
    const int n = static_cast<int>(raw.size());
    if (n < 50)
        return makeError("NoHead", "profile camera: the head outline is too small to analyse");
    int topY = mask.rows;
    for (const auto& q : raw) topY = std::min(topY, q.y);
    std::vector<int> topIdx;
    for (int i = 0; i < n; ++i)
        if (raw[i].y == topY) topIdx.push_back(i);
    int vtxX = 0;
    for (int i : topIdx) vtxX += raw[i].x;
    vtxX = cvRound(static_cast<double>(vtxX) / topIdx.size());
    int vi = topIdx.front();
    for (int i : topIdx)
        if (std::abs(raw[i].x - vtxX) < std::abs(raw[vi].x - vtxX)) vi = i;
    const int bottomY = cv::boundingRect(raw).br().y - 1;

    // Two walks from the vertex down to the bottom (neck line): one per side of the head.
    auto walk = [&](int dirStep) {
        std::vector<Vec> out;
        for (int k = 0, i = vi; k < n; ++k, i = (i + dirStep + n) % n) {
            out.emplace_back(raw[i].x, raw[i].y);
            if (raw[i].y >= bottomY - 1 && k > 10) break;
        }
        return out;
    };
    std::vector<Vec> sideA = walk(+1), sideB = walk(-1);
    // Head length L: widest row of the upper half; expected head height H0 ≈ 1.2 L (adult
    // proportions, vertex–menton ≈ 230 mm for a 190 mm long head).
    int L = 0;
    for (int y = topY; y < topY + (bottomY - topY) / 2; ++y)
        L = std::max(L, cv::countNonZero(mask.row(y)));
    const double H0 = 1.2 * L;
    const double sigma = params.contourSmoothSigma * std::max(1.0, mask.cols / 1600.0 * 2.0);
    sideA = smoothPolyline(sideA, sigma);
    sideB = smoothPolyline(sideB, sigma);

    // Which side is the face: the one with the prominent nose in the middle of the head.
    // Prominence: how far the most lateral point of the middle band stands out from the contour
    // 0.1·H0 above and below it (≈ 0.06·H0 for a nose, ≈ 0.01·H0 for the skull's curve).
    auto noseScore = [&](const std::vector<Vec>& c, bool leftSide) {
        auto a = [&](const Vec& p) { return leftSide ? -p.x() : p.x(); };
        const int i =
            argBest(c, 0, static_cast<int>(c.size()), topY + 0.3 * H0, topY + 0.8 * H0, a);
        if (i < 0) return 0.0;
        double best = -1e9;
        for (double dy : {-0.1 * H0, 0.1 * H0}) {
            double near = 1e9;
            double target = c[i].y() + dy;
            double bestD = 1e9;
            for (const auto& p : c)
                if (std::abs(p.y() - target) < bestD) bestD = std::abs(p.y() - target), near = a(p);
            best = std::max(best, near);
        }
        return (a(c[i]) - best) / H0;
    };
    // sideA/sideB: which is image-left? Compare mean x.
    double meanA = 0, meanB = 0;
    for (const auto& p : sideA) meanA += p.x();
    for (const auto& p : sideB) meanB += p.x();
    meanA /= sideA.size();
    meanB /= sideB.size();
    std::vector<Vec>& leftC = meanA < meanB ? sideA : sideB;
    std::vector<Vec>& rightC = meanA < meanB ? sideB : sideA;
    const double scoreL = noseScore(leftC, true), scoreR = noseScore(rightC, false);
    if (std::max(scoreL, scoreR) < 0.015)
        return makeError("NoHead",
                         "profile camera: no nose found on the head outline; the subject should "
                         "stand side-on to the profile camera, looking straight ahead");
    const ProfileSide seen = scoreL > scoreR ? ProfileSide::Left : ProfileSide::Right;
    if (seen != params.profileSide)
        return makeError(
            "WrongProfileSide",
            "profile camera: the nose points " + sideWord(seen) +
                " but profile.side = " + sideWord(params.profileSide) +
                "; the subject faces the wrong way (or set profile.side = " + sideWord(seen) + ")");
    det.side = seen;
    const bool left = seen == ProfileSide::Left;
    det.facialContour = left ? leftC : rightC;
    det.backContour = left ? rightC : leftC;
    const auto& fc = det.facialContour;
    const auto& bc = det.backContour;
    const int nf = static_cast<int>(fc.size());
    auto a = [&](const Vec& p) { return left ? -p.x() : p.x(); };
    auto minusA = [&](const Vec& p) { return -a(p); };
    const double conf = silhouette.confidence;
    const double unit = 0.01 * H0;  // prominence of 1% head height counts as fully clear
    const int win = std::max(3, cvRound(0.08 * H0));
    auto put = [&](const char* name, const std::vector<Vec>& c, int i, double c0) {
        if (i < 0) return;
        det.landmarks[name] = Landmark{c[i], std::clamp(c0, 0.05, 1.0) * conf};
    };

    det.landmarks["vertex"] = Landmark{Vec(vtxX, topY), conf};
    const int prn = argBest(fc, 0, nf, topY + 0.3 * H0, topY + 0.8 * H0, a);
    if (prn < 0) return makeError("NoHead", "profile camera: no nose found on the head outline");
    put("pronasale", fc, prn, prominence(fc, prn, win, a, unit * 3));
    const double py = fc[prn].y();
    const int nas = argBest(fc, 0, prn, py - 0.3 * H0, py - 0.04 * H0, minusA);
    put("nasion", fc, nas, prominence(fc, nas, win, minusA, unit));
    if (nas >= 0) {
        const int gla = argBest(fc, 0, nas, fc[nas].y() - 0.15 * H0, fc[nas].y(), a);
        put("glabella", fc, gla, prominence(fc, gla, win, a, unit * 0.5));
    }
    const int sn = argBest(fc, prn, nf, py, py + 0.12 * H0, minusA);
    put("subnasale", fc, sn, prominence(fc, sn, win, minusA, unit));
    int last = sn;
    int ls = -1, sto = -1, li = -1, pog = -1;
    if (sn >= 0) {
        ls = argBest(fc, sn, nf, fc[sn].y(), fc[sn].y() + 0.1 * H0, a);
        put("labrale_superius", fc, ls, prominence(fc, ls, win / 2, a, unit * 0.5));
    }
    if (ls >= 0) {
        sto = argBest(fc, ls, nf, fc[ls].y(), fc[ls].y() + 0.07 * H0, minusA);
        put("stomion", fc, sto, prominence(fc, sto, win / 2, minusA, unit * 0.3));
    }
    if (sto >= 0) {
        li = argBest(fc, sto, nf, fc[sto].y(), fc[sto].y() + 0.08 * H0, a);
        put("labrale_inferius", fc, li, prominence(fc, li, win / 2, a, unit * 0.5));
        last = li;
    }
    if (last >= 0) {
        const double y0 = fc[last].y() + 0.04 * H0;
        pog = argBest(fc, last, nf, y0, y0 + 0.25 * H0, a);
        put("pogonion", fc, pog, prominence(fc, pog, win, a, unit));
    }
    double mentonY = -1;
    if (pog >= 0) {
        // Menton: the lowest point of the chin. Follow the contour from the pogonion round the
        // chin to the throat (where it turns from running back under the chin to running down
        // the neck); on that stretch the menton is the extreme in the direction 30° from "down"
        // towards anterior, which stays on the chin when the underside slopes either way.
        const int k = std::max(2, cvRound(0.01 * H0));
        int throat = nf - 1;
        for (int i = pog + k; i + k < nf; ++i) {
            const Vec t = fc[i + k] - fc[i - k];
            const double down = t.y(), back = left ? t.x() : -t.x();
            if (a(fc[pog]) - a(fc[i]) > 0.03 * H0 && down > back && down > 0) {
                throat = i;
                break;
            }
        }
        const double cs = std::cos(M_PI / 6), sn30 = std::sin(M_PI / 6);
        const Vec pp = fc[pog];
        int me = -1;
        double best = -1e9;
        for (int i = pog; i <= throat; ++i) {
            const double v = (fc[i].y() - pp.y()) * cs + (a(fc[i]) - a(pp)) * sn30;
            if (v > best) best = v, me = i;
        }
        if (me >= 0 && throat < nf - 1) {
            put("menton", fc, me, 0.8);
            mentonY = fc[me].y();
            det.headHeightPx = (fc[me] - Vec(vtxX, topY)).norm();
        }
    }
    const int op =
        argBest(bc, 0, static_cast<int>(bc.size()), topY + 0.15 * H0, topY + 0.7 * H0, minusA);
    put("opisthocranion", bc, op, 0.9);
    (void)mentonY;
    if (!det.landmarks.count("menton"))
        warnings.push_back({"LowConfidence",
                            "profile camera: the chin could not be found on "
                            "the head outline (is the neck hidden by a collar?)"});
    (void)rgb;
    return det;
}

}  // namespace headbooth::pipeline::detect
