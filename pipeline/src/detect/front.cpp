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

// Template offsets (DetectParams::templateOffsets): where the detector's placement of a point
// differs systematically from the template's landmark vertex (docs/template.md), the mean
// difference, in the face's own frame: {index, lateral (away from the midline along the eye
// line), down (perpendicular to it)}, % of the face height (27 → 8). Measured on the synthetic
// fixtures of seeds 11–20 (ground truth = the template's vertices on the deformed head) against
// this detector's output with the offsets off; mirror pairs averaged; a component is kept where
// its mean is at least 0.3 % and at least its standard deviation over the seeds (a placement
// habit, not noise). Seeds 1–10, the eval suite, were not used. The jaw line 0–16 is left out:
// it is an outline, matched as such by the fit, and moving it made the suite's texture worse
// (docs/detection.md).
struct TemplateOffset {
    int index;
    float lateral, down;
};
constexpr TemplateOffset kTemplateOffsets[] = {
    {17, 1.52, 0.00},  {19, 0.00, 0.91},  {20, 1.85, 0.00},  {21, 3.31, -1.40}, {22, 3.31, -1.40},
    {23, 1.85, 0.00},  {24, 0.00, 0.91},  {26, 1.52, 0.00},  {27, 0.00, -1.66}, {28, 0.00, -1.01},
    {30, 0.00, -1.16}, {31, 1.97, 0.00},  {32, 0.60, 0.00},  {34, 0.60, 0.00},  {35, 1.97, 0.00},
    {37, 0.90, 0.00},  {38, 0.47, 0.00},  {39, -0.84, 0.00}, {40, -0.32, 0.57}, {41, 0.00, -0.54},
    {42, -0.84, 0.00}, {43, 0.47, 0.00},  {44, 0.90, 0.00},  {46, 0.00, -0.54}, {47, -0.32, 0.57},
    {48, 0.00, -0.64}, {49, 0.69, 0.00},  {50, 0.00, -0.42}, {52, 0.00, -0.42}, {53, 0.69, 0.00},
    {54, 0.00, -0.64}, {56, 0.00, 1.31},  {57, 0.00, 0.81},  {58, 0.00, 1.31},  {60, 2.06, -0.60},
    {61, 0.44, 0.00},  {62, 0.00, -0.43}, {63, 0.44, 0.00},  {64, 2.06, -0.60}, {65, 0.00, -0.44},
    {66, 0.00, -0.98}, {67, 0.00, -0.44},
};

// Moves each point by its offset in the face's own frame: lateral along the eye line (away from
// the midline; midline points have none), down perpendicular to it, in % of the face height
// (27 → 8).
void applyTemplateOffsets(std::array<cv::Point2f, 68>& pts) {
    cv::Point2f e = pts[45] - pts[36];
    const float en = std::hypot(e.x, e.y);
    if (en < 1e-3f) return;
    e /= en;
    const cv::Point2f down(-e.y, e.x);  // image y points down: the eye line turned by +90°
    const cv::Point2f d8 = pts[8] - pts[27];
    const float unit = std::hypot(d8.x, d8.y) / 100.f;  // 1 % of the face height
    const cv::Point2f mid = 0.5f * (pts[39] + pts[42]);
    const std::array<cv::Point2f, 68> in = pts;  // the frame comes from the uncorrected points
    for (const TemplateOffset& o : kTemplateOffsets) {
        const int i = o.index;
        // Away from the midline: the side of the eye line's midpoint the point lies on (midline
        // points have no lateral offset in the table).
        const float side = (in[i] - mid).dot(e) >= 0 ? 1.f : -1.f;
        pts[i] = in[i] + unit * (o.lateral * side * e + o.down * down);
    }
}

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

// Jaw points 1–3 and 13–15 (the cheeks, between the ear and the jaw angle) moved along the jaw
// line's normal to the strongest grey-level edge within ±8 % of the face height: the cheek's
// outline. dlib tends to place these points on the ear or in the hair beside the cheek (by 5–7 %
// of the face height on the synthetic fixtures); under a flash at the camera the cheek darkens
// towards its outline and whatever lies behind it (ear, hair, backdrop) differs, so the outline
// is the strongest edge across the jaw line there. The lower jaw (4–12, over the neck) and the
// ends 0/16 are left to dlib: its points are within ~1 % there and the jaw–neck edge is weak.
// Frame: full-resolution image pixels.
void refineCheeks(const cv::Mat& grey, std::array<cv::Point2f, 68>& pts) {
    const double fh = cv::norm(pts[27] - pts[8]);
    if (fh < 20) return;
    const double reach = 0.08 * fh, step = 0.5;
    cv::Point2f centre(0, 0);
    for (int i = 27; i <= 35; ++i) centre += pts[i] * (1.f / 9.f);
    // Smoothed grey of the region the search can reach.
    std::vector<cv::Point> jaw;
    for (int i = 0; i <= 16; ++i) jaw.emplace_back(cvRound(pts[i].x), cvRound(pts[i].y));
    const int pad = cvCeil(reach) + 4;
    const cv::Rect br = cv::boundingRect(jaw);
    const cv::Rect roi = cv::Rect(br.x - pad, br.y - pad, br.width + 2 * pad, br.height + 2 * pad) &
                         cv::Rect(0, 0, grey.cols, grey.rows);
    if (roi.width < 4 || roi.height < 4) return;
    cv::Mat g;
    grey(roi).convertTo(g, CV_32F);
    cv::GaussianBlur(g, g, cv::Size(0, 0), std::max(0.5, 0.006 * fh));
    auto sample = [&](cv::Point2f p) {
        const float x = std::clamp(p.x - roi.x, 0.f, g.cols - 1.001f);
        const float y = std::clamp(p.y - roi.y, 0.f, g.rows - 1.001f);
        const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
        const float fx = x - x0, fy = y - y0;
        const float* r0 = g.ptr<float>(y0);
        const float* r1 = g.ptr<float>(std::min(y0 + 1, g.rows - 1));
        const int x1 = std::min(x0 + 1, g.cols - 1);
        return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x1]) +
               fy * ((1 - fx) * r1[x0] + fx * r1[x1]);
    };
    const std::array<cv::Point2f, 68> orig = pts;
    const int K = cvRound(reach / step);
    for (int i : {1, 2, 3, 13, 14, 15}) {
        cv::Point2f t = orig[i + 1] - orig[i - 1];
        const double tl = cv::norm(t);
        if (tl <= 0) continue;
        t *= static_cast<float>(1.0 / tl);
        cv::Point2f n(-t.y, t.x);
        if (n.dot(orig[i] - centre) < 0) n = -n;  // outwards
        std::vector<float> prof(2 * K + 1);
        for (int k = -K; k <= K; ++k)
            prof[k + K] = sample(orig[i] + n * static_cast<float>(k * step));
        int bestK = K;
        float bestG = -1;
        for (int k = 1; k + 1 < static_cast<int>(prof.size()); ++k) {
            const float gk = std::abs(prof[k + 1] - prof[k - 1]);
            if (gk > bestG) bestG = gk, bestK = k;
        }
        pts[i] = orig[i] + n * static_cast<float>((bestK - K) * step);
    }
}

// Eye corners against the white of the eye. dlib's eye shapes can come out shifted towards the
// nose and too narrow (on the synthetic fixtures the outer corners sat 1.5–5.5 % of the face
// height inside the eye, on every seed): the regression trees were trained on iBUG faces and
// follow the lash line and the brow more than the eye opening itself. iBUG's corners are where
// the lids meet, i.e. where the visible sclera ends, and the sclera is the one surface near the
// eye that is both bright and nearly colourless, whatever the flash's level and the skin's tone:
// whiteness min(R,G,B)/max(R,G,B) is 1 for grey, about 0.5–0.7 for skin and does not change
// with shading. Per eye: the sclera mask (whiteness and brightness halfway between the
// skin's level, measured on a ring around the eye, and the sclera's, measured inside dlib's eye
// outline) in a window around the eye; its components that touch dlib's outline. Each corner is
// where the white wedge's two borders (the lids) meet beyond its farthest pixel along the eye
// axis, or that farthest pixel's edge when the borders do not converge; a corner that would move
// more than 0.35 of the eye width keeps dlib's position. The lid points are carried along with the
// corners (their fractions between them kept) and then moved across the axis onto a parabola
// through the corners fitted to the white's border near the corners, where the iris never covers
// it. Nothing changes when the white is not clearly whiter than the skin (closed eyes, glasses
// glare, low light) or the new eye width is implausible (below 0.6 or above 1.6 of dlib's).
// Frame: full-resolution image pixels of `bgr` (8-bit BGR).
void refineEyes(const cv::Mat& bgr, std::array<cv::Point2f, 68>& pts) {
    for (const int first : {36, 42}) {
        const int outer = first == 36 ? 36 : 45, inner = first == 36 ? 39 : 42;
        const cv::Point2f cOut = pts[outer], cIn = pts[inner];
        const double w = cv::norm(cOut - cIn);
        if (w < 12) continue;
        const cv::Point2f a = (cOut - cIn) * static_cast<float>(1.0 / w);  // outwards
        const cv::Point2f n(-a.y, a.x);
        cv::Point2f centre(0, 0);
        for (int i = first; i < first + 6; ++i) centre += pts[i] * (1.f / 6.f);
        // Window: from the inner corner to 0.45 w beyond the outer one, ±0.45 w across.
        std::vector<cv::Point2f> corners = {
            cIn - a * 0.1f * w + n * 0.45f * w, cIn - a * 0.1f * w - n * 0.45f * w,
            cOut + a * 0.45f * w + n * 0.45f * w, cOut + a * 0.45f * w - n * 0.45f * w};
        const cv::Rect roi = cv::boundingRect(corners) & cv::Rect(0, 0, bgr.cols, bgr.rows);
        if (roi.width < 8 || roi.height < 8) continue;
        std::vector<cv::Point> outline;
        for (int i = first; i < first + 6; ++i)
            outline.emplace_back(cvRound(pts[i].x) - roi.x, cvRound(pts[i].y) - roi.y);
        cv::Mat eyeMask = cv::Mat::zeros(roi.size(), CV_8UC1);
        cv::fillConvexPoly(eyeMask, outline, cv::Scalar(255));
        // Ring: the window outside the outline dilated by a quarter of the eye width.
        cv::Mat near;
        const int r = std::max(1, cvRound(0.25 * w));
        cv::dilate(eyeMask, near,
                   cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1}));
        cv::Mat white(roi.size(), CV_32F), value(roi.size(), CV_32F);
        std::vector<float> skinW, skinV, eyeW, eyeV;
        for (int y = 0; y < roi.height; ++y) {
            const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(roi.y + y) + roi.x;
            for (int x = 0; x < roi.width; ++x) {
                const int mx = std::max({row[x][0], row[x][1], row[x][2]});
                const int mn = std::min({row[x][0], row[x][1], row[x][2]});
                const float wh = mx > 0 ? static_cast<float>(mn) / mx : 0.f;
                white.at<float>(y, x) = wh;
                value.at<float>(y, x) = static_cast<float>(mx);
                if (eyeMask.at<std::uint8_t>(y, x)) {
                    eyeW.push_back(wh);
                    eyeV.push_back(static_cast<float>(mx));
                } else if (!near.at<std::uint8_t>(y, x)) {
                    skinW.push_back(wh);
                    skinV.push_back(static_cast<float>(mx));
                }
            }
        }
        if (skinW.size() < 20 || eyeW.size() < 20) continue;
        const auto quantile = [](std::vector<float>& v, double q) {
            const auto it = v.begin() + static_cast<std::ptrdiff_t>(q * (v.size() - 1));
            std::nth_element(v.begin(), it, v.end());
            return *it;
        };
        const float kW = quantile(skinW, 0.5), kV = quantile(skinV, 0.5);
        const float sW = quantile(eyeW, 0.9);
        if (sW - kW < 0.15f) continue;  // no clearly white sclera: leave dlib's corners
        const float tW = 0.5f * (kW + sW), tV = 0.6f * kV;
        cv::Mat sclera = (white >= tW) & (value >= tV);
        // Components of the white that overlap dlib's outline.
        cv::Mat labels;
        const int nl = cv::connectedComponents(sclera, labels, 8, CV_32S);
        std::vector<char> keep(static_cast<std::size_t>(nl), 0);
        for (int y = 0; y < roi.height; ++y)
            for (int x = 0; x < roi.width; ++x)
                if (eyeMask.at<std::uint8_t>(y, x) && labels.at<int>(y, x) > 0)
                    keep[static_cast<std::size_t>(labels.at<int>(y, x))] = 1;
        // The corner along `dir` (±a): the white wedge's farthest pixels, and the lines through
        // its two borders (the lids) over the last fifth of the eye width, intersected — where
        // the lids meet, a little beyond the last pixel that is still mostly white. Falls back to
        // the farthest pixel's edge when the borders do not converge there.
        const auto wedgeCorner = [&](cv::Point2f dir) -> std::optional<cv::Point2f> {
            const cv::Point2f across(-dir.y, dir.x);
            std::vector<cv::Point2f> tv;  // (t along dir, s across) per white pixel
            double tMax = -1e9;
            for (int y = 0; y < roi.height; ++y)
                for (int x = 0; x < roi.width; ++x)
                    if (keep[static_cast<std::size_t>(labels.at<int>(y, x))]) {
                        const cv::Point2f q(static_cast<float>(roi.x + x - centre.x),
                                            static_cast<float>(roi.y + y - centre.y));
                        tv.emplace_back(q.dot(dir), q.dot(across));
                        tMax = std::max(tMax, static_cast<double>(tv.back().x));
                    }
            if (tv.empty()) return std::nullopt;
            const double len = 0.2 * w;
            const int bins = std::max(1, static_cast<int>(std::ceil(len)));
            std::vector<float> lo(bins, 1e9f), hi(bins, -1e9f);
            for (const auto& q : tv) {
                const int b = static_cast<int>(std::floor(tMax - q.x));
                if (b < 0 || b >= bins) continue;
                lo[b] = std::min(lo[b], q.y);
                hi[b] = std::max(hi[b], q.y);
            }
            // Least-squares lines s = α + β·t through each border (pixel centres ± ½ px).
            double n0 = 0, st = 0, stt = 0, sl = 0, stl = 0, sh = 0, sth = 0;
            for (int b = 0; b < bins; ++b) {
                if (lo[b] > hi[b]) continue;
                const double t = tMax - b - 0.5, l = lo[b] - 0.5, h = hi[b] + 0.5;
                n0 += 1, st += t, stt += t * t, sl += l, stl += t * l, sh += h, sth += t * h;
            }
            double tc = tMax + 0.5, sc = 0;
            int tipCount = 0;
            for (const auto& q : tv)
                if (q.x >= tMax - 1.0) sc += q.y, ++tipCount;
            sc /= std::max(1, tipCount);
            const double det = n0 * stt - st * st;
            if (n0 >= 4 && det > 1e-9) {
                const double bl = (n0 * stl - st * sl) / det, al = (sl - bl * st) / n0;
                const double bh = (n0 * sth - st * sh) / det, ah = (sh - bh * st) / n0;
                if (bh - bl < -1e-3) {  // the borders converge along dir
                    const double t = (al - ah) / (bh - bl);
                    if (t >= tMax && t <= tMax + 0.15 * w) tc = t, sc = al + bl * t;
                }
            }
            return centre + dir * static_cast<float>(tc) + across * static_cast<float>(sc);
        };
        const auto newOut = wedgeCorner(a);
        const auto newIn = wedgeCorner(-a);
        if (!newOut || !newIn) continue;
        const cv::Point2f cOut2 = cv::norm(*newOut - cOut) <= 0.35 * w ? *newOut : cOut;
        const cv::Point2f cIn2 = cv::norm(*newIn - cIn) <= 0.35 * w ? *newIn : cIn;
        const cv::Point2f axisNew = cOut2 - cIn2;
        const double wNew = cv::norm(axisNew);
        if (wNew < 0.6 * w || wNew > 1.6 * w) continue;
        // The lid points keep their fractions between the corners and their distance across.
        const cv::Point2f aNew = axisNew * static_cast<float>(1.0 / wNew), nNew(-aNew.y, aNew.x);
        for (int i = first; i < first + 6; ++i) {
            const cv::Point2f d = pts[i] - cIn;
            const double u = d.dot(a) / w, v = d.dot(n);
            pts[i] = cIn2 + aNew * static_cast<float>(u * wNew) + nNew * static_cast<float>(v);
        }
        pts[outer] = cOut2;
        pts[inner] = cIn2;
        // Lids: each lid as a parabola through the two corners, v(u) = chord(u) + c·(u − u_in)·
        // (u − u_out) in the new corners' frame, its one parameter the median over the white's
        // border beside the corners — the outer 8–30 % of the eye width at either end, where
        // the white reaches the lid whatever the iris does (it covers the middle 40 %). The
        // upper points (37, 38 / 43, 44) and lower ones (40, 41 / 46, 47) move across the
        // axis onto their lid, at their place along it.
        std::vector<float> upper, lower;  // c samples
        std::vector<float> colLo, colHi;
        const int nb = static_cast<int>(std::ceil(wNew)) + 1;
        colLo.assign(nb, 1e9f);
        colHi.assign(nb, -1e9f);
        for (int y = 0; y < roi.height; ++y)
            for (int x = 0; x < roi.width; ++x)
                if (keep[static_cast<std::size_t>(labels.at<int>(y, x))]) {
                    const cv::Point2f q(static_cast<float>(roi.x + x),
                                        static_cast<float>(roi.y + y));
                    const float u = (q - cIn2).dot(aNew), v = (q - cIn2).dot(nNew);
                    const int b = static_cast<int>(std::floor(u));
                    if (b < 0 || b >= nb) continue;
                    colLo[b] = std::min(colLo[b], v);
                    colHi[b] = std::max(colHi[b], v);
                }
        for (int b = 0; b < nb; ++b) {
            const double u = b + 0.5, f = u / wNew;
            if (colLo[b] > colHi[b] || !((f >= 0.08 && f <= 0.3) || (f >= 0.7 && f <= 0.92)))
                continue;
            const double k = u * (u - wNew);  // < 0 inside the eye
            upper.push_back(static_cast<float>((colLo[b] - 0.5) / k));
            lower.push_back(static_cast<float>((colHi[b] + 0.5) / k));
        }
        if (upper.size() < 6) continue;
        const auto median = [](std::vector<float> v) {
            std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2),
                             v.end());
            return v[v.size() / 2];
        };
        // n points down for the left eye (a to the right) and up for the right one.
        const float cUp = median(upper), cLo = median(lower);
        const std::array<int, 2> ups =
            first == 36 ? std::array<int, 2>{37, 38} : std::array<int, 2>{43, 44};
        const std::array<int, 2> los =
            first == 36 ? std::array<int, 2>{40, 41} : std::array<int, 2>{46, 47};
        for (int i : ups) {
            const double u = (pts[i] - cIn2).dot(aNew);
            const double v = cUp * u * (u - wNew);
            const double now = (pts[i] - cIn2).dot(nNew);
            if (std::abs(v - now) <= 0.25 * wNew) pts[i] += nNew * static_cast<float>(v - now);
        }
        for (int i : los) {
            const double u = (pts[i] - cIn2).dot(aNew);
            const double v = cLo * u * (u - wNew);
            const double now = (pts[i] - cIn2).dot(nNew);
            if (std::abs(v - now) <= 0.25 * wNew) pts[i] += nNew * static_cast<float>(v - now);
        }
    }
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
    refineCheeks(grey, *pts);
    if (params.refineEyes) refineEyes(bgr, *pts);
    if (params.templateOffsets) applyTemplateOffsets(*pts);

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
            warnings.push_back({Errc::FaceTurned,
                                "front camera: the face is turned about " +
                                    fmt1(std::abs(det->yawDeg)) + "° to the subject's " +
                                    (det->yawDeg > 0 ? "left" : "right") + " (more than " +
                                    fmt1(params.maxYawDeg) +
                                    "°); ask the subject to look straight into the front camera"});
        if (det->eyeAspect < params.minEyeAspect || det->eyeContrast < params.minEyeContrast)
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
