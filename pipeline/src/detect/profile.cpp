// Profile analysis after Kán §3.2 / Fig. 8: the silhouette is median filtered, the head
// centre is the mean of the head pixels, moving probes leave it in every direction and stop at
// the first background pixel, and their end points give the head bounding box. The facial
// contour (the silhouette's face side, from the vertex down to the neck line — what Kán's
// probes from the border give) is smoothed and its extrema give the profile landmarks; the back
// contour gives the opisthocranion.
//
// Frame: image pixels (x right, y down). "Anterior" a = −x when the nose points to image-left
// (left profile, docs/architecture.md §3), a = +x when it points right.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string>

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
        return makeError(Errc::NoHead, "profile camera: no head outline to analyse");
    // Everything below works on the silhouette's bounding box (plus a margin for the median
    // filter), in that box's coordinates; positions are moved back to the image at the end.
    const cv::Mat full = core::toMat(silhouette.mask);
    const int ap = std::max(3, cvRound(5 * full.cols / 1600.0)) | 1;
    cv::Rect crop = silhouette.box.empty() ? cv::boundingRect(full) : toRect(silhouette.box);
    crop = cv::Rect(crop.x - ap - 2, crop.y - ap - 2, crop.width + 2 * ap + 4,
                    crop.height + 2 * ap + 4) &
           cv::Rect(0, 0, full.cols, full.rows);
    if (crop.empty()) return makeError(Errc::NoHead, "profile camera: the head outline is empty");
    cv::Mat mask = full(crop).clone();
    cv::medianBlur(mask, mask, ap);
    mask = largestComponent(mask);
    if (cv::countNonZero(mask) < 100)
        return makeError(Errc::NoHead, "profile camera: the head outline is too small to analyse");

    ProfileDetection det;
    // Head centre: mean of the head pixels (Kán: "linear interpolation of skin tone colored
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
        return makeError(Errc::NoHead, "profile camera: the head outline is too small to analyse");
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
    const double sigma = params.contourSmoothSigma * H0 / 1000.0;
    sideA = smoothPolyline(sideA, sigma);
    sideB = smoothPolyline(sideB, sigma);

    // Which side is the face: the one with the prominent nose in the middle of the head. On
    // each side the nose is the point of the middle band (0.3–0.8·H0 below the top) that stands
    // out farthest in front of the contour above and below it — not the band's most anterior
    // point, which is a quiff of hair over the forehead on some visitors. "Stands out" at two
    // vertical distances, 0.075 and 0.1·H0, and the smaller of the two counts (the distance at
    // 0.075 scaled by 0.1/0.075): a nose rises steeply at both (≈ 0.04–0.06·H0), a tuft of
    // hair or a collar at the back of the head is either narrow or shallow.
    auto findNose = [&](const std::vector<Vec>& c, bool leftSide) {
        auto a = [&](const Vec& p) { return leftSide ? -p.x() : p.x(); };
        // a(y): per row, the most anterior contour point on it (a row the walk skips takes
        // the nearest row above that has one).
        const int rows = mask.rows;
        std::vector<double> rowA(rows, -1e9);
        for (const auto& p : c) {
            const int y = std::clamp(cvRound(p.y()), 0, rows - 1);
            rowA[y] = std::max(rowA[y], a(p));
        }
        for (int y = 1; y < rows; ++y)
            if (rowA[y] <= -1e9 && rowA[y - 1] > -1e9) rowA[y] = rowA[y - 1];
        auto aAt = [&](double y) { return rowA[std::clamp(cvRound(y), 0, rows - 1)]; };
        std::vector<std::pair<int, double>> scored;
        double best = -1e9;
        for (int i = 0; i < static_cast<int>(c.size()); ++i) {
            if (c[i].y() < topY + 0.3 * H0 || c[i].y() > topY + 0.8 * H0) continue;
            double v = 1e9;
            for (double k : {0.075, 0.1})
                for (double sgn : {-1.0, 1.0})
                    v = std::min(v, (a(c[i]) - aAt(c[i].y() + sgn * k * H0)) * (0.1 / k));
            scored.emplace_back(i, v);
            best = std::max(best, v);
        }
        if (scored.empty()) return std::pair<int, double>{-1, 0.0};
        // The tip: of the points standing out nearly as far (≥ 0.8 of the best), the most
        // anterior — a bump of hair over the forehead can stand out as far as a nose that has
        // a full upper lip under it, but not as far forward.
        int tip = -1;
        for (const auto& [i, v] : scored)
            if (v >= (best > 0 ? 0.8 * best : best) && (tip < 0 || a(c[i]) > a(c[tip]))) tip = i;
        return std::pair<int, double>{tip, best / H0};
    };
    // sideA/sideB: which is image-left? Compare mean x.
    double meanA = 0, meanB = 0;
    for (const auto& p : sideA) meanA += p.x();
    for (const auto& p : sideB) meanB += p.x();
    meanA /= sideA.size();
    meanB /= sideB.size();
    std::vector<Vec>& leftC = meanA < meanB ? sideA : sideB;
    std::vector<Vec>& rightC = meanA < meanB ? sideB : sideA;
    const auto noseL = findNose(leftC, true), noseR = findNose(rightC, false);
    const double scoreL = noseL.second, scoreR = noseR.second;
    if (std::max(scoreL, scoreR) < 0.015)
        return makeError(Errc::NoHead,
                         "profile camera: no nose found on the head outline; the subject should "
                         "stand side-on to the profile camera, looking straight ahead");
    const ProfileSide seen = scoreL > scoreR ? ProfileSide::Left : ProfileSide::Right;
    if (seen != params.profileSide)
        return makeError(Errc::WrongProfileSide,
                         "profile camera: the nose points " + sideWord(seen) +
                             " but pipeline.profile_side = " + sideWord(params.profileSide) +
                             "; the subject faces the wrong way (or set pipeline.profile_side = " +
                             sideWord(seen) + ")");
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

    const int prn = left ? noseL.first : noseR.first;
    if (prn < 0)
        return makeError(Errc::NoHead, "profile camera: no nose found on the head outline");
    put("pronasale", fc, prn, prominence(fc, prn, win, a, unit * 3));
    const double py = fc[prn].y();

    // The points around the nose, lips and chin, on the facial contour in the face frame
    // (anterior, down), bounded by the face's own scale: Hf, the head height that puts the
    // pronasale at 0.63 of the way from the vertex to the menton (adult profiles; 0.57–0.73 on
    // the annotated real development set, which bounds every window below by ±0.1·Hf).
    std::vector<Vec> q(nf);
    for (int i = 0; i < nf; ++i) q[i] = Vec(a(fc[i]), fc[i].y());
    const double Hf = std::max(1.0, (py - topY) / 0.63);
    Vec vertex(vtxX, topY);
    // Vertex: the middle of the top of the outline — of the columns whose top lies within
    // 0.05·Hf of the highest row (a flat or curly top has no single highest pixel, and the
    // highest tuft of hair is not the top of the head).
    {
        std::vector<int> cols;
        std::vector<int> colTop(mask.cols, -1);
        const int yEnd = std::min(mask.rows, topY + 1 + cvRound(0.05 * Hf));
        for (int y = topY; y < yEnd; ++y) {
            const std::uint8_t* r = mask.ptr<std::uint8_t>(y);
            for (int x = 0; x < mask.cols; ++x)
                if (r[x] && colTop[x] < 0) colTop[x] = y, cols.push_back(x);
        }
        std::sort(cols.begin(), cols.end());
        const int vx = cols.empty() ? vtxX : cols[cols.size() / 2];
        vertex = Vec(vx, cols.empty() ? topY : colTop[vx]);
        det.landmarks["vertex"] = Landmark{vertex, conf};
    }
    auto inY = [&](int i, double y0, double y1) { return fc[i].y() >= y0 && fc[i].y() <= y1; };
    // Nasion: the deepest point of the contour inside the convex hull of the stretch from
    // 0.4·Hf above the pronasale down to it (the hull spans the glabella and the nose tip),
    // its depth weighted by where a nasion lies: 0.16·Hf above the pronasale, σ = 0.08·Hf
    // (0.11–0.21 on the annotated real profiles). Unweighted, a notch where a fringe of hair
    // meets the forehead, 0.3·Hf up, is deeper on 9 of the 38 real profiles.
    int top = prn;
    while (top > 0 && fc[top - 1].y() >= py - 0.4 * Hf) --top;
    int nas = -1;
    {
        const auto depth = hullDepth(q, top, prn);
        double best = 0, bestDepth = 0;
        for (int i = top; i < prn; ++i) {
            if (fc[i].y() > py - 0.06 * Hf) continue;
            const double z = ((py - fc[i].y()) / Hf - 0.16) / 0.08;
            const double score = depth[i] * std::exp(-0.5 * z * z);
            if (score > best) best = score, bestDepth = depth[i], nas = i;
        }
        put("nasion", fc, nas, std::clamp(bestDepth / (0.02 * Hf), 0.0, 1.0));
    }
    // Glabella: walking up from the nasion, the first maximum of the anterior coordinate (it
    // counts once the contour has retreated from it by `delta`).
    auto extremum = [&](int from, int step, bool wantMax, double delta, double yLo, double yHi) {
        auto g = [&](const Vec& p) { return wantMax ? a(p) : -a(p); };
        int best = from;
        double bestV = g(fc[from]);
        for (int i = from + step; i >= 0 && i < nf; i += step) {
            if (fc[i].y() < yLo || fc[i].y() > yHi) return -1;
            const double v = g(fc[i]);
            if (v > bestV)
                bestV = v, best = i;
            else if (bestV - v >= delta)
                return best;
        }
        return -1;
    };
    const double dBig = 0.008 * H0;
    if (nas >= 0) {
        int gla = extremum(nas, -1, true, dBig, fc[nas].y() - 0.2 * H0, fc[nas].y());
        if (gla < 0) gla = argBest(fc, 0, nas, fc[nas].y() - 0.12 * H0, fc[nas].y(), a);
        put("glabella", fc, gla, prominence(fc, gla, win, a, unit * 0.5));
    }
    // Chin first, independently of the lips: its lower corner is the sharpest turn towards
    // posterior (from running down the chin's front to running back under it) between 0.2 and
    // 0.45·Hf below the pronasale, at the scale of the chin (±0.06·Hf along the contour; at
    // the scale of a lip, the lower lip's turn back into the sulcus is as sharp).
    const int kc = std::max(2, cvRound(0.06 * Hf));
    int corner = -1;
    double cornerTurn = -1e9;
    for (int i = prn + kc; i + kc < nf; ++i) {
        if (fc[i].y() > py + 0.45 * Hf) break;
        if (!inY(i, py + 0.2 * Hf, py + 0.45 * Hf)) continue;
        const double t = contourTurn(q, i, kc);
        if (t > cornerTurn) cornerTurn = t, corner = i;
    }
    int pog = -1, sul = -1;
    constexpr double kSulcusFrom = 0.65;
    if (corner > 0 && cornerTurn > 0) {
        // The mentolabial sulcus: the deepest point inside the hull of pronasale → corner,
        // below the lower lip (the lower third of the way from the nose tip to the corner:
        // the stomion, as deep on a face with full lips, lies half-way); the pogonion: the point of the chin standing farthest in front of
        // the chord sulcus → corner.
        const auto depth = hullDepth(q, prn, corner);
        double best = -1;
        for (int i = prn; i <= corner; ++i)
            if (fc[i].y() >= py + kSulcusFrom * (fc[corner].y() - py) && depth[i] > best)
                best = depth[i], sul = i;
        if (sul >= 0) pog = contourBulge(q, sul, corner);
        if (pog >= 0) put("pogonion", fc, pog, std::clamp(cornerTurn / (M_PI / 4), 0.0, 1.0));
    }
    if (pog > 0) {
        // The throat: the sharpest turn back towards running down (the neck) within 0.25·Hf
        // below the corner. Menton: the lowest point of the chin between the pogonion and the
        // throat, within the chin's reach (0.2·Hf of the pogonion) — the extreme in the
        // direction params.mentonTiltDeg from "down" towards anterior; the tilt and the reach
        // keep it on the chin when the underside slopes down to the throat.
        const int kt = std::max(2, cvRound(0.04 * Hf));
        int throat = corner;
        double throatTurn = 1e9;
        for (int i = corner + 1; i + kt < nf && fc[i].y() <= fc[corner].y() + 0.25 * Hf; ++i) {
            const double t = contourTurn(q, i, kt);
            if (t < throatTurn) throatTurn = t, throat = i;
        }
        const double tilt = params.mentonTiltDeg * M_PI / 180.0;
        const double cs = std::cos(tilt), sn = std::sin(tilt);
        const Vec pp = fc[pog];
        int me = -1;
        double best = -1e9;
        for (int i = pog; i <= throat && (fc[i] - pp).norm() <= 0.2 * Hf; ++i) {
            const double v = (fc[i].y() - pp.y()) * cs + (a(fc[i]) - a(pp)) * sn;
            if (v > best) best = v, me = i;
        }
        if (me >= 0) {
            put("menton", fc, me, 0.8);
            det.headHeightPx = (fc[me] - vertex).norm();
        }
        // Lips: extrema of the depth relative to the chord pronasale → pogonion (so that a lip
        // that is vertical in the image still has its most prominent point), each in its own
        // stretch of the pronasale → pogonion span (fractions of the span in y, adult
        // proportions: labrale superius up to 0.47, stomion up to 0.58, labrale inferius up to
        // 0.72), each stretch starting at the point found before it.
        const double aP = a(fc[prn]), aG = a(fc[pog]), yG = fc[pog].y();
        auto rel = [&](const Vec& p) { return a(p) - (aP + (aG - aP) * (p.y() - py) / (yG - py)); };
        auto yAt = [&](double f) { return py + f * (yG - py); };
        auto negRel = [&](const Vec& p) { return -rel(p); };
        // Subnasale: where the columella turns into the upper lip — the sharpest turn towards
        // anterior within 0.12·Hf below the pronasale, at the scale of the nostril (±0.015·Hf).
        const int ks = std::max(2, cvRound(0.015 * Hf));
        int sub = -1;
        double subTurn = 1e9;
        for (int i = prn + ks; i < pog && fc[i].y() <= py + 0.12 * Hf; ++i) {
            const double t = contourTurn(q, i, ks);
            if (t < subTurn) subTurn = t, sub = i;
        }
        if (sub >= 0) {
            put("subnasale", fc, sub, std::clamp(-subTurn / (M_PI / 4), 0.0, 1.0));
            const int ls = argBest(fc, sub + 1, pog, fc[sub].y(), yAt(0.47), rel);
            if (ls >= 0) {
                put("labrale_superius", fc, ls, prominence(fc, ls, win / 2, rel, unit * 0.3));
                const int sto = argBest(fc, ls + 1, pog, fc[ls].y(), yAt(0.58), negRel);
                if (sto >= 0) {
                    put("stomion", fc, sto, prominence(fc, sto, win / 2, negRel, unit * 0.3));
                    const int li = argBest(fc, sto + 1, pog, fc[sto].y(), yAt(0.72), rel);
                    put("labrale_inferius", fc, li, prominence(fc, li, win / 2, rel, unit * 0.3));
                }
            }
        }
    }
    // Opisthocranion: the back-most point of the skull, at the height of the brow — between
    // 0.4 and 0.1·Hf above the pronasale (lower, the back contour reaches the nape and the
    // collar; higher, the crown).
    const int op = argBest(bc, 0, static_cast<int>(bc.size()), py - 0.4 * Hf, py - 0.1 * Hf, minusA);
    put("opisthocranion", bc, op, 0.9);
    if (!det.landmarks.count("menton"))
        warnings.push_back({Errc::LowConfidence,
                            "profile camera: the chin could not be found on "
                            "the head outline (is the neck hidden by a collar?)"});
    // Back to image pixels.
    const Vec off(crop.x, crop.y);
    det.headCentre += off;
    for (auto& e : det.probeEnds) e += off;
    det.headBox.x += crop.x;
    det.headBox.y += crop.y;
    for (auto& q : det.facialContour) q += off;
    for (auto& q : det.backContour) q += off;
    for (auto& [name, l] : det.landmarks) l.position += off;
    // The tragus (the ear is inside the outline): image evidence, not the contour.
    cv::Mat bgr = core::toMat(rgb);
    if (bgr.channels() == 1) cv::cvtColor(bgr, bgr, cv::COLOR_GRAY2BGR);
    const auto tragus =
        findTragus(bgr, det.landmarks.at("pronasale").position, Hf, left);
    if (tragus)
        det.landmarks[left ? "tragus_left" : "tragus_right"] = *tragus;
    else
        warnings.push_back({Errc::NoTragus,
                            "profile camera: the ear could not be found (is it covered by hair?)"});
    return det;
}

}  // namespace headbooth::pipeline::detect
