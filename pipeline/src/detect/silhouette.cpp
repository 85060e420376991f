// Head + neck silhouette of one view (docs/architecture.md §5.1): background-plate difference, else
// GrabCut (Rother et al. 2004) seeded from the face box / skin region and the image border, run
// on a downscaled region of interest and refined at full resolution, else Kán's skin tone +
// median filter. Shoulders and clothing are cut below a neck line.
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/core/image_cv.h"
#include "internal.h"

namespace headbooth::pipeline::detect {

using namespace internal;

namespace {

int oddAperture(int base, int imageWidth) {
    int a = std::max(3, cvRound(base * imageWidth / 1600.0));
    return a | 1;
}

// Where the head should be, in full-resolution pixels: `sure` certainly head (inner face),
// `likely` probably head (head ellipse incl. hair), `roi` the region GrabCut looks at.
struct HeadPrior {
    cv::RotatedRect likely;
    cv::Rect sure;
    cv::Rect roi;
    cv::Point seed;     // a pixel that must be inside the head
    double chinY = -1;  // for the neck line; -1 unknown
    double faceH = 0;   // front face height (27–8), or its profile equivalent
};

Result<HeadPrior> frontPrior(const FrontDetection& f, cv::Size size) {
    HeadPrior p;
    const Eigen::Vector2d chin =
        f.landmarks[8].found()
            ? f.landmarks[8].position
            : Eigen::Vector2d(f.faceBox.centre().x(), f.faceBox.y + f.faceBox.height * 1.05);
    const double fh = f.faceHeightPx > 0 ? f.faceHeightPx : f.faceBox.height * 0.9;
    const double cx = f.faceBox.centre().x();
    // Head (incl. hair) spans about 1.9 face heights from vertex to chin and 1.35 in width.
    const double top = chin.y() - 2.0 * fh, bottom = chin.y() + 0.35 * fh;
    p.likely = cv::RotatedRect(cv::Point2f(cx, 0.5 * (top + bottom)),
                               cv::Size2f(1.45 * fh, bottom - top), 0.f);
    const cv::Rect fb = toRect(f.faceBox);
    p.sure =
        cv::Rect(fb.x + fb.width / 5, fb.y + fb.height / 6, fb.width * 3 / 5, fb.height * 2 / 3);
    const double w = 2.4 * fh, h = 3.6 * fh;
    p.roi = cv::Rect(cvRound(cx - w / 2), cvRound(chin.y() - 2.5 * fh), cvRound(w), cvRound(h)) &
            cv::Rect(0, 0, size.width, size.height);
    p.seed = cv::Point(cvRound(cx), cvRound(f.faceBox.centre().y()));
    p.chinY = chin.y();
    p.faceH = fh;
    return p;
}

// Full-resolution boundary refinement: GrabCut ran on a copy downscaled by `s`; its mask,
// upsampled, is right to about 1/s pixels. In the band where the coarse mask is uncertain
// (between its eroded and dilated versions) each full-resolution pixel is tested against the
// local background: a backdrop is smooth, so a pixel more than 2.5 local standard deviations
// (plus the sensor noise) from the local background mean is head. The head is modelled only
// next to its outline, and only on request (`halfWay`): its rim is dark under a flash at the
// camera (n·l → 0) and hair is any colour, so a test against the head's mean colour would
// shave the outline; the local mean of the sure head within 4 small pixels follows the rim.
// On the synthetic fixtures (flash at the camera) it still shaves about 0.01 of IoU off seed 3's
// dark rim; on the real fronts it removes the blur the plain test takes in. The local
// statistics come from box-filtered sums over the *downscaled* image (they vary slowly), so
// the full-resolution cost is one pass over the uncertain band's bounding box.
}  // namespace

cv::Mat internal::refineBoundary(const std::function<cv::Mat(const cv::Rect&)>& fullRes,
                                 cv::Size roiSize, const cv::Mat& small, const cv::Mat& fgSmall,
                                 double s, float halfWay) {
    cv::Mat sureFg, notBg;
    cv::erode(fgSmall, sureFg, cv::Mat(), cv::Point(-1, -1), 2);
    cv::dilate(fgSmall, notBg, cv::Mat(), cv::Point(-1, -1), 2);
    const cv::Mat sureBg = ~notBg;
    // Per pixel of the small image: sure-background weight, Σc and Σ|c|².
    cv::Mat stats(small.size(), CV_32FC(5), cv::Scalar::all(0));
    for (int y = 0; y < small.rows; ++y) {
        const cv::Vec3b* src = small.ptr<cv::Vec3b>(y);
        const std::uint8_t* bg = sureBg.ptr<std::uint8_t>(y);
        cv::Vec<float, 5>* dst = stats.ptr<cv::Vec<float, 5>>(y);
        for (int x = 0; x < small.cols; ++x) {
            if (!bg[x]) continue;
            const float b = src[x][0], g = src[x][1], r = src[x][2];
            dst[x] = cv::Vec<float, 5>(1.f, b, g, r, b * b + g * g + r * r);
        }
    }
    cv::boxFilter(stats, stats, -1, cv::Size(15, 15), cv::Point(-1, -1), false);

    // Coarse full-resolution mask: blurred, bilinearly upsampled, thresholded at half.
    cv::Mat blurred, coarse;
    cv::GaussianBlur(fgSmall, blurred, cv::Size(3, 3), 0);
    cv::resize(blurred, coarse, roiSize, 0, 0, cv::INTER_LINEAR);
    cv::threshold(coarse, coarse, 127, 255, cv::THRESH_BINARY);
    const cv::Mat bandSmall = notBg & ~sureFg;
    cv::Mat out = coarse;
    const int sw = small.cols, sh = small.rows;
    constexpr float kNoise = 8.f, kSigmas = 2.5f;
    // The full-resolution pixels whose small pixel (index ⌊x·s⌋, the last one also taking the
    // rest) lies in the band's bounding box: the only ones the test below reads.
    const cv::Rect bandBox = cv::boundingRect(bandSmall);
    auto fullSpan = [&](int lo, int hi, int smallN, int n) {
        const int a = std::max(0, static_cast<int>(std::floor(lo / s)) - 1);
        const int b = hi >= smallN ? n : std::min(n, static_cast<int>(std::ceil(hi / s)) + 1);
        return std::pair{a, std::max(a, b)};
    };
    const auto [x0, x1] = fullSpan(bandBox.x, bandBox.br().x, sw, roiSize.width);
    const auto [y0, y1] = fullSpan(bandBox.y, bandBox.br().y, sh, roiSize.height);
    const cv::Mat read = bandBox.empty() ? cv::Mat() : fullRes(cv::Rect(x0, y0, x1 - x0, y1 - y0));
    // The head's own colour next to its outline: the mean of the sure-foreground pixels of
    // the small image within reach (the band is ±2 small pixels wide, so the sure foreground
    // lies at most 4 small pixels from any pixel of it); like the backdrop's statistics it
    // varies slowly, so it is taken per small pixel.
    cv::Mat rim;
    if (halfWay > 0 && !bandBox.empty()) {
        rim = cv::Mat(small.size(), CV_32FC4, cv::Scalar::all(0));
        for (int y = 0; y < small.rows; ++y) {
            const cv::Vec3b* src = small.ptr<cv::Vec3b>(y);
            const std::uint8_t* fg = sureFg.ptr<std::uint8_t>(y);
            cv::Vec4f* r = rim.ptr<cv::Vec4f>(y);
            for (int x = 0; x < small.cols; ++x)
                if (fg[x]) r[x] = cv::Vec4f(1.f, src[x][0], src[x][1], src[x][2]);
        }
        cv::boxFilter(rim, rim, -1, cv::Size(9, 9), cv::Point(-1, -1), false,
                      cv::BORDER_CONSTANT);
    }
    for (int y = bandBox.empty() ? y1 : y0; y < y1; ++y) {
        const int ys = std::min(sh - 1, static_cast<int>(y * s));
        const std::uint8_t* band = bandSmall.ptr<std::uint8_t>(ys);
        const cv::Vec<float, 5>* st = stats.ptr<cv::Vec<float, 5>>(ys);
        const cv::Vec3b* px = read.ptr<cv::Vec3b>(y - y0);  // column x is px[x - x0]
        const cv::Vec4f* head = rim.empty() ? nullptr : rim.ptr<cv::Vec4f>(ys);
        std::uint8_t* o = out.ptr<std::uint8_t>(y);
        for (int x = x0; x < x1; ++x) {
            const int xs = std::min(sw - 1, static_cast<int>(x * s));
            if (!band[xs] || st[xs][0] < 4.f) continue;
            const cv::Vec<float, 5>& q = st[xs];
            const float n = q[0];
            const cv::Vec3f mean(q[1] / n, q[2] / n, q[3] / n);
            const float var = std::max(0.f, q[4] / n - mean.dot(mean));
            const cv::Vec3f d = cv::Vec3f(px[x - x0][0], px[x - x0][1], px[x - x0][2]) - mean;
            const float limit = kSigmas * std::sqrt(var) + kNoise;
            bool isHead = d.dot(d) > limit * limit;
            // Where the head next to the outline stands clearly apart from the backdrop, a
            // pixel is head only when it lies `halfWay` of the way from the backdrop to that
            // colour: the optics and the JPEG blur the edge over 2–3 pixels, and a pixel with
            // a fifth of the head in it already differs from the backdrop by the limit.
            if (head && isHead && head[xs][0] >= 4.f) {
                const cv::Vec4f& h = head[xs];
                const cv::Vec3f e = cv::Vec3f(h[1] / h[0], h[2] / h[0], h[3] / h[0]) - mean;
                const float ee = e.dot(e);
                if (ee > 4.f * limit * limit) isHead = d.dot(e) >= halfWay * ee;
            }
            o[x] = isHead ? 255 : 0;
        }
    }
    // The median only changes pixels within its radius of the outline: it runs on the outline's
    // bounding box and 3 px around it, where the border it replicates is zero as outside.
    if (const cv::Rect bb = cv::boundingRect(out); !bb.empty()) {
        cv::Mat part = out(cv::Rect(bb.x - 3, bb.y - 3, bb.width + 6, bb.height + 6) &
                           cv::Rect(0, 0, out.cols, out.rows));
        cv::medianBlur(part.clone(), part, 5);
    }
    return out;
}

namespace {

// GrabCut on the region of interest, downscaled so its longer side is params.grabCutSide.
// Returns the full-resolution mask of the ROI (roi-sized).
cv::Mat grabCutHead(const cv::Mat& bgr, const HeadPrior& p, const DetectParams& params) {
    const cv::Rect roi = p.roi;
    const double s =
        std::min(1.0, static_cast<double>(params.grabCutSide) / std::max(roi.width, roi.height));
    cv::Mat small;
    cv::resize(bgr(roi), small, cv::Size(), s, s, cv::INTER_AREA);
    auto toSmall = [&](cv::Point2f q) {
        return cv::Point2f(static_cast<float>((q.x - roi.x) * s),
                           static_cast<float>((q.y - roi.y) * s));
    };
    cv::Mat gc(small.size(), CV_8UC1, cv::Scalar(cv::GC_PR_BGD));
    cv::RotatedRect likely(toSmall(p.likely.center),
                           cv::Size2f(p.likely.size.width * s, p.likely.size.height * s), 0.f);
    cv::ellipse(gc, likely, cv::Scalar(cv::GC_PR_FGD), cv::FILLED);
    // Skin inside the (shrunk) head ellipse is certainly head: face, ears, neck.
    cv::Mat skinSmall = skinMask(small);
    cv::Mat ell = cv::Mat::zeros(small.size(), CV_8UC1);
    cv::RotatedRect shrunk = likely;
    shrunk.size.width *= 0.8f;
    shrunk.size.height *= 0.85f;
    cv::ellipse(ell, shrunk, cv::Scalar(255), cv::FILLED);
    cv::erode(skinSmall, skinSmall, cv::Mat(), cv::Point(-1, -1), 1);
    gc.setTo(cv::GC_FGD, skinSmall & ell);
    const cv::Rect sure(cvRound((p.sure.x - roi.x) * s), cvRound((p.sure.y - roi.y) * s),
                        cvRound(p.sure.width * s), cvRound(p.sure.height * s));
    gc(sure & cv::Rect(0, 0, gc.cols, gc.rows)).setTo(cv::GC_FGD);
    // The border of the region is background, except the bottom edge: the neck leaves the
    // region (and in real photos the frame) there.
    const int b = std::max(2, small.cols / 60);
    auto setBorder = [&](cv::Rect r) {
        gc(r & cv::Rect(0, 0, gc.cols, gc.rows)).setTo(cv::GC_BGD);
    };
    setBorder(cv::Rect(0, 0, gc.cols, b));
    setBorder(cv::Rect(0, 0, b, gc.rows));
    setBorder(cv::Rect(gc.cols - b, 0, b, gc.rows));
    seededGrabCut(small, gc, params.grabCutIterations);
    const cv::Mat fgSmall = (gc == cv::GC_FGD) | (gc == cv::GC_PR_FGD);
    return refineBoundary([&](const cv::Rect& r) { return bgr(roi)(r); }, roi.size(), small,
                          fgSmall, s);
}

}  // namespace

Result<cv::Mat> internal::plateHead(const cv::Mat& bgr, const Image8& plateImage,
                                    const std::string& cam, const DetectParams& params) {
    if (plateImage.width != bgr.cols || plateImage.height != bgr.rows)
        return makeError(Errc::PlateMismatch, cam + " camera: the background plate is " +
                                                  std::to_string(plateImage.width) + "x" +
                                                  std::to_string(plateImage.height) +
                                                  " but the photo is " + std::to_string(bgr.cols) +
                                                  "x" + std::to_string(bgr.rows) +
                                                  "; capture a new plate with this camera");
    cv::Mat plate = core::toMat(plateImage);
    if (plate.channels() == 1) cv::cvtColor(plate, plate, cv::COLOR_GRAY2BGR);
    cv::Mat a, b, diff;
    cv::GaussianBlur(bgr, a, cv::Size(5, 5), 0);
    cv::GaussianBlur(plate, b, cv::Size(5, 5), 0);
    cv::absdiff(a, b, diff);
    std::vector<cv::Mat> ch;
    cv::split(diff, ch);
    cv::Mat m = cv::max(cv::max(ch[0], ch[1]), ch[2]);
    cv::threshold(m, m, params.plateThreshold, 255, cv::THRESH_BINARY);
    cv::morphologyEx(m, m, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3}));
    cv::morphologyEx(m, m, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {7, 7}));
    return m;
}

namespace {

cv::Mat skinHead(const cv::Mat& skinFull, const DetectParams& params) {
    cv::Mat m;
    cv::medianBlur(skinFull, m, oddAperture(params.medianAperture * 2 + 1, skinFull.cols));
    return m;
}

}  // namespace

int internal::cutNeck(cv::Mat& mask, double chinY, double faceH, const DetectParams& params) {
    if (chinY < 0 || faceH <= 0) return -1;
    int cut = std::min(mask.rows, cvRound(chinY + params.maxNeckBelowChin * faceH));
    int narrowest = std::numeric_limits<int>::max();
    const int start = std::max(0, cvRound(chinY + 0.15 * faceH));
    for (int y = start; y < cut; ++y) {
        const int w = cv::countNonZero(mask.row(y));
        if (w == 0) return -1;  // the silhouette ends above the line by itself
        narrowest = std::min(narrowest, w);
        if (y > chinY + 0.3 * faceH && w > params.shoulderWidthRatio * narrowest) {
            cut = y;
            break;
        }
    }
    if (cut >= mask.rows) return -1;
    mask(cv::Rect(0, cut, mask.cols, mask.rows - cut)).setTo(0);
    return cut;
}

Result<void> internal::outlineSilhouette(cv::Mat& mask, const cv::Rect& work, double chinY,
                                         double faceH, const std::string& cam,
                                         const DetectParams& params, Silhouette& sil) {
    const int cut = cutNeck(mask, chinY, faceH, params);
    sil.neckLineY = cut >= 0 ? cut + work.y : -1;
    mask = largestComponent(mask);
    if (cv::countNonZero(mask) == 0)
        return makeError(Errc::NoHead, cam +
                                           " camera: no head outline found; check the backdrop "
                                           "and that the subject is in the picture");
    const auto contour = outerContour(mask);
    sil.contour.reserve(contour.size());
    for (const auto& q : contour) sil.contour.emplace_back(q.x + work.x, q.y + work.y);
    sil.box = toBox(cv::boundingRect(mask) + work.tl());
    return {};
}

Result<Silhouette> segmentHead(const Image8& rgb, const SegmentHints& hints,
                               const DetectParams& params, std::vector<Warning>& warnings) {
    if (!hints.face) return segmentProfileHead(rgb, hints, params, warnings);
    const std::string& cam = hints.viewName;
    if (auto ok = checkImage(rgb, cam, params); !ok) return ok.error();
    cv::Mat bgr = core::toMat(rgb);
    if (bgr.channels() == 1) cv::cvtColor(bgr, bgr, cv::COLOR_GRAY2BGR);
    const cv::Rect whole(0, 0, bgr.cols, bgr.rows);

    Result<HeadPrior> prior = frontPrior(*hints.face, bgr.size());
    if (!prior && !hints.plate) return prior.error();

    // All mask work happens in `work` (the GrabCut region, or the whole image); the mask is
    // zero outside it.
    Silhouette sil;
    cv::Rect work = whole;
    cv::Mat mask;
    if (hints.plate) {
        auto diff = plateHead(bgr, *hints.plate, cam, params);
        if (!diff) return diff.error();
        mask = *diff;
        sil.method = SilhouetteMethod::Plate;
        sil.confidence = 0.95;
    } else if (hints.face && hasFaceOutline(*hints.face)) {
        // The head region, narrowed to the outline's bounding box and 2 px around it: the mask
        // work below finds nothing outside it (about a quarter of a 1600×1200 frame).
        work = frontHeadRegion(*hints.face, bgr.size());
        const cv::Mat head = frontHeadMask(bgr, *hints.face);
        if (const cv::Rect bb = cv::boundingRect(head(work)); !bb.empty())
            work =
                cv::Rect(work.x + bb.x - 2, work.y + bb.y - 2, bb.width + 4, bb.height + 4) & work;
        mask = head(work).clone();
        sil.method = SilhouetteMethod::GrabCut;
        sil.confidence = 0.85;
    } else {
        work = prior->roi;
        mask = grabCutHead(bgr, *prior, params);
        sil.method = SilhouetteMethod::GrabCut;
        sil.confidence = 0.85;
    }
    const cv::Point seedFull = prior ? prior->seed : cv::Point(-1, -1);
    auto seedIn = [&](const cv::Rect& r) {
        return seedFull.x < 0 ? seedFull : cv::Point(seedFull.x - r.x, seedFull.y - r.y);
    };
    mask = fillHoles(componentAt(mask, seedIn(work)));

    // A silhouette that misses the head prior's centre or is implausibly small/large is not
    // trusted; fall back to skin tone (Kán) with a warning.
    auto plausible = [&](const cv::Mat& m, const cv::Rect& r) {
        const double frac = cv::countNonZero(m) / static_cast<double>(bgr.total());
        const cv::Point sd = seedIn(r);
        // No prior: nothing to check. A seed outside `r` (narrowed to the outline) is missed.
        const bool hasSeed = seedFull.x < 0 || (sd.inside(cv::Rect(0, 0, m.cols, m.rows)) &&
                                                m.at<std::uint8_t>(sd) != 0);
        return frac > 0.01 && frac < 0.85 && hasSeed;
    };
    if (!plausible(mask, work)) {
        work = whole;
        mask = fillHoles(componentAt(skinHead(skinMask(bgr), params), seedIn(work)));
        sil.method = SilhouetteMethod::Skin;
        sil.confidence = 0.4;
        warnings.push_back({Errc::SkinSilhouette,
                            cam +
                                " camera: the head could not be separated from the background "
                                "by " +
                                (hints.plate ? "the background plate" : "GrabCut") +
                                "; using skin tone (hair is missing from the outline). A plain "
                                "backdrop or a background plate helps"});
        if (!plausible(mask, work))
            return makeError(Errc::NoHead, cam +
                                               " camera: no head outline found; check the backdrop "
                                               "and that the subject is in the picture");
    }

    // Neck line (work coordinates).
    const double chinY = prior ? prior->chinY - work.y : -1, faceH = prior ? prior->faceH : 0;
    if (auto ok = outlineSilhouette(mask, work, chinY, faceH, cam, params, sil); !ok)
        return ok.error();
    const cv::Rect bb = toRect(sil.box);
    cv::Mat full = cv::Mat::zeros(bgr.size(), CV_8UC1);
    mask.copyTo(full(work));
    sil.mask = core::fromMat8(full);
    const int m = params.borderMarginPx;
    if (bb.x < m || bb.y < m || bb.br().x > bgr.cols - m) {
        if (hints.rejected) *hints.rejected = sil;
        return makeError(Errc::FaceCut,
                         cam + " camera: the head is cut by the image border (" +
                             std::string(bb.y < m ? "top" : "side") +
                             "); the subject should move to the centre of the frame");
    }
    return sil;
}

}  // namespace headbooth::pipeline::detect
