// Head + neck silhouette of the profile view (docs/architecture.md §5.1). With a background plate:
// the plate difference. Without one: GrabCut (Rother et al. 2004) in a region built around the skin
// of the face, ear and neck, on a copy whose chroma is amplified, refined at full resolution.
//
// Why a profile path of its own: behind a profile there is typically more than one backdrop
// (a dark curtain in front of the face, a brighter panel behind the back of the head), and the
// hair is often as dark as the curtain. What separates them on real photographs is colour, not
// brightness: curtains and panels are cool (blue-grey), hair and skin are warm or neutral. So
// GrabCut sees lightness at 0.7 and the two chroma axes of CIE Lab at 3× their spread, and
// everything outside a generous region around the skin is certainly background (the
// colour models then learn both backdrops from the whole frame, not from a thin border).
#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/core/image_cv.h"
#include "internal.h"

namespace headbooth::pipeline::detect::internal {

namespace {

// Width of the copy the skin is located on, the longer side of the copy of the frame GrabCut
// runs on, and its iterations (chosen on the real development set, docs/detection.md).
constexpr int kSkinWidth = 240;
constexpr int kCutSide = 260;
constexpr int kCutIterations = 4;
constexpr int kBorderBand = 2;  // px of the GrabCut copy along the top and sides: background

// Where the head can be, from the skin region (full-resolution pixels). L is the head length
// estimate: the skin's width (forehead to ear), or 0.8 of its height when the neck makes it
// taller than wide.
struct ProfileRegion {
    cv::Rect skinBox;
    double L = 0;
    cv::Point seed;            // skin centroid: inside the head
    cv::RotatedRect possible;  // hair can reach this far up and to the sides
    cv::Rect below;            // neck and hanging hair: under the head, down to the frame
    cv::RotatedRect likely;    // most of the head
    cv::Rect roi;              // what GrabCut works on: the whole frame
};

// The face's skin, strictly: Chai & Ngan's CrCb box (Cr 133–173, Cb 77–127) without the
// widening of skinMask(). A grey-lavender panel under warm light falls inside the wide region
// and, joined to the hair, made the head region as wide as the frame.
cv::Mat faceSkin(const cv::Mat& bgr) {
    cv::Mat ycc;
    cv::cvtColor(bgr, ycc, cv::COLOR_BGR2YCrCb);
    cv::Mat m;
    cv::inRange(ycc, cv::Scalar(36, 133, 77), cv::Scalar(249, 173, 127), m);
    return m;
}

Result<ProfileRegion> locateHead(const cv::Mat& bgr, const DetectParams& params) {
    const double s = std::min(1.0, static_cast<double>(kSkinWidth) / bgr.cols);
    cv::Mat small;
    cv::resize(bgr, small, cv::Size(), s, s, cv::INTER_AREA);
    cv::Mat skin = faceSkin(small);
    const int ap = std::max(3, cvRound(params.medianAperture * small.cols / 1600.0)) | 1;
    cv::medianBlur(skin, skin, ap);
    skin = largestComponent(skin);
    const cv::Rect sb = cv::boundingRect(skin);
    if (sb.area() < 0.005 * small.total() || cv::countNonZero(skin) < 0.003 * small.total())
        return makeError(Errc::NoHead,
                         "profile camera: no head found (no skin-coloured region); check that "
                         "the subject is in front of the profile camera and lit by the flash");
    ProfileRegion r;
    r.skinBox = cv::Rect(cvRound(sb.x / s), cvRound(sb.y / s), cvRound(sb.width / s),
                         cvRound(sb.height / s));
    const double x0 = r.skinBox.x, y0 = r.skinBox.y, w = r.skinBox.width;
    r.L = std::max(w, 0.8 * r.skinBox.height);
    const double cx = x0 + w / 2, cy = y0 + 0.4 * r.L;
    const cv::Moments mo = cv::moments(skin, true);
    r.seed = cv::Point(cvRound(mo.m10 / mo.m00 / s), cvRound(mo.m01 / mo.m00 / s));
    r.possible = cv::RotatedRect(cv::Point2f(cx, cy), cv::Size2f(1.7 * r.L, 2.3 * r.L), 0.f);
    r.likely = cv::RotatedRect(cv::Point2f(cx, cy), cv::Size2f(1.2 * r.L, 1.3 * r.L), 0.f);
    const int bx = cvRound(x0 - 0.25 * r.L), by = cvRound(y0 + 0.45 * r.L);
    r.below = cv::Rect(bx, by, cvRound(w + 0.5 * r.L), std::max(1, bgr.rows - by));
    // GrabCut looks at the whole frame: its background models need samples of every backdrop
    // (a crop around the head would leave out most of the panel behind it).
    r.roi = cv::Rect(0, 0, bgr.cols, bgr.rows);
    if (((r.possible.boundingRect() | r.below) & r.roi).empty())
        return makeError(Errc::NoHead, "profile camera: no head found inside the frame");
    return r;
}

// Lab with the chroma spread ×3 and the lightness ×0.7: what GrabCut's colour models see.
cv::Mat chromaWeighted(const cv::Mat& bgr) {
    cv::Mat lab;
    cv::cvtColor(bgr, lab, cv::COLOR_BGR2Lab);
    std::vector<cv::Mat> ch;
    cv::split(lab, ch);
    ch[0].convertTo(ch[0], CV_8U, 0.7);
    ch[1].convertTo(ch[1], CV_8U, 3.0, -256.0);  // 128 stays 128; saturates
    ch[2].convertTo(ch[2], CV_8U, 3.0, -256.0);
    cv::Mat out;
    cv::merge(ch, out);
    return out;
}

// GrabCut mask of the region of interest (roi-sized, full resolution).
cv::Mat grabCutProfile(const cv::Mat& bgr, const ProfileRegion& r) {
    const cv::Rect roi = r.roi;
    const double s = std::min(1.0, static_cast<double>(kCutSide) / std::max(roi.width, roi.height));
    cv::Mat small;
    cv::resize(bgr(roi), small, cv::Size(), s, s, cv::INTER_AREA);
    auto toSmall = [&](const cv::RotatedRect& e) {
        return cv::RotatedRect(
            cv::Point2f(static_cast<float>((e.center.x - roi.x) * s),
                        static_cast<float>((e.center.y - roi.y) * s)),
            cv::Size2f(static_cast<float>(e.size.width * s), static_cast<float>(e.size.height * s)),
            0.f);
    };
    cv::Mat gc(small.size(), CV_8UC1, cv::Scalar(cv::GC_BGD));
    cv::ellipse(gc, toSmall(r.possible), cv::Scalar(cv::GC_PR_BGD), cv::FILLED);
    const cv::Rect below(cvRound((r.below.x - roi.x) * s), cvRound((r.below.y - roi.y) * s),
                         cvRound(r.below.width * s), cvRound(r.below.height * s) + 1);
    gc(below & cv::Rect(0, 0, gc.cols, gc.rows)).setTo(cv::GC_PR_BGD);
    cv::ellipse(gc, toSmall(r.likely), cv::Scalar(cv::GC_PR_FGD), cv::FILLED);
    // The face's skin region (the component at the skin centroid) inside the likely head is
    // certainly head: face, ear, neck under the jaw. Other skin-coloured pixels (a warm-lit
    // panel, wood) are left to the colour models.
    cv::Mat skin = faceSkin(small), likely = cv::Mat::zeros(small.size(), CV_8UC1);
    cv::medianBlur(skin, skin, 3);
    skin = componentAt(skin,
                       cv::Point(cvRound((r.seed.x - roi.x) * s), cvRound((r.seed.y - roi.y) * s)));
    cv::ellipse(likely, toSmall(r.likely), cv::Scalar(255), cv::FILLED);
    cv::erode(skin, skin, cv::Mat(), cv::Point(-1, -1), 2);
    gc.setTo(cv::GC_FGD, skin & likely);
    // The frame's top and side borders are backdrop: without them the colour models let dark
    // hair run into a dark curtain up to the border. A head that really is cut by the border
    // then ends flat along this band (segmentProfileHead reports it as FaceCut).
    const int b = kBorderBand;
    gc(cv::Rect(0, 0, gc.cols, b)).setTo(cv::GC_BGD);
    gc(cv::Rect(0, 0, b, gc.rows)).setTo(cv::GC_BGD);
    gc(cv::Rect(gc.cols - b, 0, b, gc.rows)).setTo(cv::GC_BGD);
    seededGrabCut(chromaWeighted(small), gc, kCutIterations);
    const cv::Mat fgSmall = (gc == cv::GC_FGD) | (gc == cv::GC_PR_FGD);
    return refineBoundary([&](const cv::Rect& part) { return bgr(roi)(part); }, roi.size(), small,
                          fgSmall, s);
}

// Clothing under the head (hoods, collars, shirts, shoulders): GrabCut keeps whatever is not
// backdrop-coloured, and a garment joined to the neck is not. Below the skin centroid (about
// ear level: a collar rises behind the neck to the hairline) the head continues only in the
// colours seen above that row — the face's skin (neck, jaw) and the hair (a beard, long hair
// down the back); a pixel of the outline there in any other colour is dropped. The colours are
// a histogram (CIE Lab, 8 lightness × 16 × 16 chroma bins) of the outline's pixels above the
// centroid; a bin counts when it holds at least kColourShare of them. A garment in one of the
// head's colours (a black jacket under black hair) stays.
constexpr double kColourShare = 0.002;

/// Radius of the opening that takes head-coloured speckle in the garment away with it.
int clothingOpenRadius(const ProfileRegion& r) {
    return std::max(1, cvRound(0.02 * r.L));
}

/// `bgr` and `mask`: the same part of the frame, whose top-left corner is `origin` in the frame.
cv::Mat dropClothing(const cv::Mat& bgr, const cv::Mat& mask, const ProfileRegion& r,
                     cv::Point origin) {
    cv::Mat lab;
    cv::cvtColor(bgr, lab, cv::COLOR_BGR2Lab);
    const int gateY = std::clamp(r.seed.y - origin.y, 0, bgr.rows);
    auto bin = [](const cv::Vec3b& v) {
        return (v[0] >> 5) * 256 + (v[1] >> 4) * 16 + (v[2] >> 4);
    };
    std::vector<int> hist(8 * 16 * 16, 0);
    int samples = 0;
    for (int y = 0; y < gateY; ++y) {
        const auto* m = mask.ptr<std::uint8_t>(y);
        const auto* c = lab.ptr<cv::Vec3b>(y);
        for (int x = 0; x < bgr.cols; ++x)
            if (m[x]) ++hist[bin(c[x])], ++samples;
    }
    // A colour is the head's when a bin within one chroma step of it is (the bins' edges
    // would otherwise split one skin tone: the neck a little yellower than the cheek).
    const int minCount = std::max(3, cvRound(kColourShare * samples));
    std::vector<std::uint8_t> headColour(hist.size(), 0);
    for (int l = 0; l < 8; ++l)
        for (int a = 0; a < 16; ++a)
            for (int b = 0; b < 16; ++b) {
                bool any = false;
                for (int da = -1; da <= 1 && !any; ++da)
                    for (int db = -1; db <= 1 && !any; ++db) {
                        const int aa = a + da, bb = b + db;
                        any = aa >= 0 && aa < 16 && bb >= 0 && bb < 16 &&
                              hist[l * 256 + aa * 16 + bb] >= minCount;
                    }
                headColour[l * 256 + a * 16 + b] = any;
            }
    cv::Mat keep = mask.clone();
    for (int y = gateY; y < bgr.rows; ++y) {
        auto* o = keep.ptr<std::uint8_t>(y);
        const auto* c = lab.ptr<cv::Vec3b>(y);
        for (int x = 0; x < bgr.cols; ++x)
            if (o[x] && !headColour[bin(c[x])]) o[x] = 0;
    }
    // Head-coloured speckle in the garment, and thin bridges to it, go with it.
    const int open = clothingOpenRadius(r);
    cv::morphologyEx(keep, keep, cv::MORPH_OPEN,
                     cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * open + 1, 2 * open + 1}));
    return keep;
}

}  // namespace

Result<Silhouette> segmentProfileHead(const Image8& rgb, const SegmentHints& hints,
                                      const DetectParams& params, std::vector<Warning>& warnings) {
    (void)warnings;
    const std::string& cam = hints.viewName;
    if (auto ok = checkImage(rgb, cam, params); !ok) return ok.error();
    cv::Mat bgr = core::toMat(rgb);
    if (bgr.channels() == 1) cv::cvtColor(bgr, bgr, cv::COLOR_GRAY2BGR);
    const cv::Rect whole(0, 0, bgr.cols, bgr.rows);
    auto region = locateHead(bgr, params);
    if (!region && !hints.plate) return region.error();

    // The mask covers `work` (zero outside it): the whole frame either way.
    Silhouette sil;
    sil.method = hints.plate ? SilhouetteMethod::Plate : SilhouetteMethod::GrabCut;
    sil.confidence = hints.plate ? 0.95 : 0.85;
    const cv::Rect work = hints.plate ? whole : region->roi;
    Result<cv::Mat> raw = hints.plate ? plateHead(bgr, *hints.plate, cam, params)
                                      : Result<cv::Mat>(grabCutProfile(bgr, *region));
    if (!raw) return raw.error();
    cv::Mat mask = *raw;
    const cv::Point seed = region ? region->seed - work.tl() : cv::Point(-1, -1);
    if (region && !hints.plate) {
        // The component, hole filling and clothing gate run on the outline's bounding box,
        // widened by the gate's opening radius so that the opening sees the zeros around the
        // outline as on the whole frame: the same mask for a fraction of the pixels (the head
        // covers a third of a 1600×1200 frame or less).
        const int margin = clothingOpenRadius(*region) + 1;
        cv::Rect box = cv::boundingRect(mask);
        box = cv::Rect(box.x - margin, box.y - margin, box.width + 2 * margin,
                       box.height + 2 * margin) &
              cv::Rect(0, 0, mask.cols, mask.rows);
        const cv::Point inBox = seed - box.tl();
        cv::Mat part = fillHoles(componentAt(mask(box), inBox));
        part = fillHoles(
            componentAt(dropClothing(bgr(work)(box), part, *region, work.tl() + box.tl()), inBox));
        mask = cv::Mat::zeros(mask.size(), CV_8UC1);
        part.copyTo(mask(box));
    } else {
        mask = fillHoles(componentAt(mask, seed));
    }
    const double frac = cv::countNonZero(mask) / static_cast<double>(bgr.total());
    const bool hasSeed = seed.x < 0 || (seed.inside(cv::Rect(0, 0, mask.cols, mask.rows)) &&
                                        mask.at<std::uint8_t>(seed) != 0);
    if (frac < 0.01 || frac > 0.85 || !hasSeed)
        return makeError(Errc::NoHead, cam + " camera: no head outline found (" +
                                           (hints.plate ? "the difference to the background plate"
                                                        : "the outline around the skin") +
                                           " is " +
                                           (frac < 0.01   ? "too small"
                                            : frac > 0.85 ? "most of the frame"
                                                          : "not around the face") +
                                           "); check the backdrop and that the subject is in the "
                                           "picture");

    // Neck line: the chin lies about 1.2 head lengths (the widest row of the upper half of
    // the outline) below the top, the face height is about 0.62 head lengths.
    const cv::Rect bb0 = cv::boundingRect(mask);
    int L = 0;
    for (int y = bb0.y; y < bb0.y + bb0.height / 2; ++y)
        L = std::max(L, cv::countNonZero(mask.row(y)));
    if (auto ok = outlineSilhouette(mask, work, bb0.y + 1.2 * L, 0.62 * L, cam, params, sil); !ok)
        return ok.error();
    // Cut by the border: the outline reaches the background band along the top or a side
    // with a run wider than a tenth of the head length (a flat cut, not a stray hair).
    const double s = std::min(1.0, static_cast<double>(kCutSide) / std::max(bgr.cols, bgr.rows));
    const int m = params.borderMarginPx + (hints.plate ? 0 : cvCeil(kBorderBand / s) + 1);
    const cv::Mat fullMask = [&] {
        cv::Mat f = cv::Mat::zeros(bgr.size(), CV_8UC1);
        mask.copyTo(f(work));
        return f;
    }();
    // The sides count down to a little below the face's skin centroid (cheek and ear level,
    // where a nose or the back of the head leaves the frame; without a skin region, down to
    // the chin estimate above): hoods, shirts and shoulders run out of the frame's side under
    // the head, which does not cut the head.
    const int run = std::max(3, L / 10);
    const bool cutTop = cv::countNonZero(fullMask.rowRange(0, std::min(bgr.rows, m))) >= run;
    const double sideRows = region ? region->seed.y + 0.15 * L : bb0.y + work.y + 1.2 * L;
    const cv::Mat headRows = fullMask.rowRange(0, std::clamp(cvRound(sideRows), 1, bgr.rows));
    const bool cutSide =
        cv::countNonZero(headRows.colRange(0, std::min(bgr.cols, m))) >= run ||
        cv::countNonZero(headRows.colRange(std::max(0, bgr.cols - m), bgr.cols)) >= run;
    sil.mask = core::fromMat8(fullMask);
    if (cutTop || cutSide) {
        if (hints.rejected) *hints.rejected = sil;
        return makeError(Errc::FaceCut,
                         cam + " camera: the head is cut by the image border (" +
                             std::string(cutTop ? "top" : "side") +
                             "); the subject should move to the centre of the frame");
    }
    return sil;
}

}  // namespace headbooth::pipeline::detect::internal
