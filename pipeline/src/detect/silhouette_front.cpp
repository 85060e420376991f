// Front head silhouette without a background plate, seeded from the 68 landmarks (dlib): the
// head and its hair against a backdrop that may be as dark as the hair, folded and unevenly lit
// (docs/detection.md "front silhouette").
//
// Two cues separate hair from a backdrop of similar brightness. Hair, whatever its colour, has
// more red than blue (melanin), while studio backdrops and their shadows are close to neutral
// or bluish: the chroma (R − B) / (R + G + B + 30) is its own feature channel, the +30 keeping
// the ratio quiet in the darkest pixels. And the backdrop varies slowly: the region where the
// head may be is inpainted from the backdrop around it (a plate estimated from the photograph
// itself), and the difference of each pixel to that estimate, in brightness and chroma, is the
// second and third channel. GrabCut runs on these three channels, seeded with the face (jaw
// line and brows raised to the forehead) and a band above the forehead that is head in every
// head (scalp or hair), with the head ellipse and a trapezoid for long hair beside the neck as
// "probably head"; the rest is "probably background" and the region's top and sides are
// background. Below the ear lobes, anything beside the jaw and the neck below it is kept only
// when its colour is that of the hair above the forehead (a hood or a collar is not).
#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

#include "internal.h"

namespace headbooth::pipeline::detect::internal {

namespace {

cv::Point2f at(const FrontDetection& f, int i) {
    const Eigen::Vector2d& p = f.landmarks[i].position;
    return {static_cast<float>(p.x()), static_cast<float>(p.y())};
}

// Brightness and chroma per pixel (8-bit channels): 0.7 × mean(R, G, B) and
// 128 + 400 (R − B) / (R + G + B + 30).
cv::Mat lumaChroma(const cv::Mat& bgr) {
    cv::Mat out(bgr.size(), CV_8UC2);
    for (int y = 0; y < bgr.rows; ++y) {
        const cv::Vec3b* s = bgr.ptr<cv::Vec3b>(y);
        cv::Vec2b* d = out.ptr<cv::Vec2b>(y);
        for (int x = 0; x < bgr.cols; ++x) {
            const float b = s[x][0], g = s[x][1], r = s[x][2];
            const float sum = b + g + r;
            d[x][0] = cv::saturate_cast<std::uint8_t>(0.7f * sum / 3.f);
            d[x][1] = cv::saturate_cast<std::uint8_t>(128.f + 400.f * (r - b) / (sum + 30.f));
        }
    }
    return out;
}

// GrabCut's features from lumaChroma and the backdrop estimate (its brightness and chroma in
// channels 0 and 1): 128 + 3 × the brightness difference, 128 + 1.5 × the chroma difference,
// and the chroma itself.
cv::Mat features(const cv::Mat& lc, const cv::Mat& plate) {
    cv::Mat out(lc.size(), CV_8UC3);
    for (int y = 0; y < lc.rows; ++y) {
        const cv::Vec2b* a = lc.ptr<cv::Vec2b>(y);
        const cv::Vec3b* p = plate.ptr<cv::Vec3b>(y);
        cv::Vec3b* o = out.ptr<cv::Vec3b>(y);
        for (int x = 0; x < lc.cols; ++x) {
            o[x][0] = cv::saturate_cast<std::uint8_t>(128 + 3 * (a[x][0] - p[x][0]));
            o[x][1] = cv::saturate_cast<std::uint8_t>(128 + 1.5 * (a[x][1] - p[x][1]));
            o[x][2] = a[x][1];
        }
    }
    return out;
}

// Hair colour gate: pixels below the ear lobes and beside the jaw line whose Lab colour is far
// (squared Mahalanobis distance above kGate) from the hair above the forehead are removed.
constexpr double kGate = 16.0;
// GrabCut runs on the region downscaled so its longer side is kSide pixels, for kIterations.
constexpr int kSide = 160;
constexpr int kIterations = 2;

void gateBelowEars(const cv::Mat& bgr, const FrontDetection& f, double fh, cv::Mat& mask) {
    const cv::Rect bb = cv::boundingRect(mask);
    if (bb.empty()) return;
    const cv::Point2f nasion = at(f, 27);
    const double cx = 0.5 * (at(f, 0).x + at(f, 16).x);
    const int crownBottom = cvRound(nasion.y - 0.45 * fh);
    if (crownBottom - bb.y < 5) return;
    const cv::Rect crown =
        cv::Rect(cvRound(cx - 0.4 * fh), bb.y, cvRound(0.8 * fh), crownBottom - bb.y) &
        cv::Rect(0, 0, mask.cols, mask.rows);
    cv::Mat lab;
    cv::GaussianBlur(bgr(bb), lab, cv::Size(5, 5), 0);  // Lab of the mask's box only
    cv::cvtColor(lab, lab, cv::COLOR_BGR2Lab);
    lab.convertTo(lab, CV_32FC3);
    std::vector<cv::Vec3f> hair;
    for (int y = crown.y; y < crown.br().y; ++y)
        for (int x = crown.x; x < crown.br().x; ++x)
            if (mask.at<std::uint8_t>(y, x)) hair.push_back(lab.at<cv::Vec3f>(y - bb.y, x - bb.x));
    if (hair.size() < 50) return;
    cv::Mat samples(static_cast<int>(hair.size()), 3, CV_32F, hair.data());
    cv::Mat cov, mean;
    cv::calcCovarMatrix(samples, cov, mean, cv::COVAR_NORMAL | cv::COVAR_ROWS | cv::COVAR_SCALE,
                        CV_64F);
    mean.convertTo(mean, CV_64F);
    cov += cv::Mat::eye(3, 3, CV_64F) * 4.0;  // JPEG and sensor noise floor
    const cv::Mat icov = cov.inv();
    // The jaw line (0–16) closed upwards, widened by 8 % about its centre.
    std::vector<cv::Point> jaw;
    double jawCx = 0;
    for (int i = 0; i <= 16; ++i) jawCx += at(f, i).x / 17.0;
    auto widen = [&](cv::Point2f p) {
        return cv::Point(cvRound(jawCx + 1.08 * (p.x - jawCx)), cvRound(p.y));
    };
    for (int i = 0; i <= 16; ++i) jaw.push_back(widen(at(f, i)));
    jaw.push_back(widen({at(f, 16).x, 0.f}));
    jaw.push_back(widen({at(f, 0).x, 0.f}));
    cv::Mat inJaw = cv::Mat::zeros(mask.size(), CV_8UC1);
    cv::fillPoly(inJaw, std::vector<std::vector<cv::Point>>{jaw}, cv::Scalar(255));
    // The neck: below the jaw, between the jaw angles (landmarks 4 and 12), down to the bottom.
    const int n0 = cvRound(std::min(at(f, 4).x, at(f, 12).x)),
              n1 = cvRound(std::max(at(f, 4).x, at(f, 12).x));
    const int neckTop = cvRound(std::min(at(f, 4).y, at(f, 12).y));
    inJaw(cv::Rect(n0, neckTop, n1 - n0, mask.rows - neckTop) &
          cv::Rect(0, 0, mask.cols, mask.rows))
        .setTo(255);
    const int lobe = std::max(0, cvRound(std::max(at(f, 2).y, at(f, 14).y)));
    const cv::Vec3d mu(mean.at<double>(0), mean.at<double>(1), mean.at<double>(2));
    for (int y = std::max(lobe, bb.y); y < bb.br().y; ++y) {
        std::uint8_t* m = mask.ptr<std::uint8_t>(y) + bb.x;
        const std::uint8_t* j = inJaw.ptr<std::uint8_t>(y) + bb.x;
        const cv::Vec3f* c = lab.ptr<cv::Vec3f>(y - bb.y);
        for (int x = 0; x < bb.width; ++x) {
            if (!m[x] || j[x]) continue;
            const cv::Vec3d d = cv::Vec3d(c[x][0], c[x][1], c[x][2]) - mu;
            double md = 0;
            for (int r = 0; r < 3; ++r)
                for (int k = 0; k < 3; ++k) md += d[r] * icov.at<double>(r, k) * d[k];
            if (md > kGate) m[x] = 0;
        }
    }
    cv::Mat box = mask(bb);
    cv::morphologyEx(box, box, cv::MORPH_OPEN,
                     cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
}

}  // namespace

bool hasFaceOutline(const FrontDetection& f) {
    for (int i = 0; i <= 27; ++i)
        if (!f.landmarks[i].found()) return false;
    return (f.landmarks[27].position - f.landmarks[8].position).norm() > 20.0;
}

cv::Rect frontHeadRegion(const FrontDetection& f, cv::Size size) {
    const cv::Point2f chin = at(f, 8);
    const double fh = cv::norm(at(f, 27) - chin);
    const double cx = 0.5 * (at(f, 0).x + at(f, 16).x);
    const int x0 = std::max(0, cvRound(cx - 1.7 * fh)),
              x1 = std::min(size.width, cvRound(cx + 1.7 * fh));
    const int y0 = std::max(0, cvRound(chin.y - 2.8 * fh)),
              y1 = std::min(size.height, cvRound(chin.y + 0.9 * fh));
    return cv::Rect(x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0));
}

cv::Mat frontHeadMask(const cv::Mat& bgr, const FrontDetection& f) {
    const cv::Rect roi = frontHeadRegion(f, bgr.size());
    cv::Mat full = cv::Mat::zeros(bgr.size(), CV_8UC1);
    if (roi.width < 8 || roi.height < 8) return full;
    const cv::Point2f chin = at(f, 8), nasion = at(f, 27);
    const double fh = cv::norm(nasion - chin);
    const double cx = 0.5 * (at(f, 0).x + at(f, 16).x);
    const double s = std::min(1.0, static_cast<double>(kSide) / std::max(roi.width, roi.height));
    cv::Mat small;
    cv::resize(bgr(roi), small, cv::Size(), s, s, cv::INTER_AREA);
    auto toSmall = [&](double x, double y) {
        return cv::Point(cvRound((x - roi.x) * s), cvRound((y - roi.y) * s));
    };
    auto poly = [&](std::initializer_list<cv::Point2d> pts) {
        std::vector<cv::Point> out;
        for (const auto& p : pts) out.push_back(toSmall(p.x, p.y));
        return std::vector<std::vector<cv::Point>>{out};
    };

    cv::Mat gc(small.size(), CV_8UC1, cv::Scalar(cv::GC_PR_BGD));
    const double top = chin.y - 2.05 * fh, bottom = chin.y + 0.3 * fh;
    const cv::Point centre = toSmall(cx, 0.5 * (top + bottom));
    const cv::Size axes(cvRound(0.85 * fh * s), cvRound(0.5 * (bottom - top) * s));
    cv::ellipse(gc, centre, axes, 0, 0, 360, cv::Scalar(cv::GC_PR_FGD), cv::FILLED);
    // Long hair beside the neck.
    cv::fillPoly(gc,
                 poly({{cx - 0.75 * fh, nasion.y - 0.3 * fh},
                       {cx + 0.75 * fh, nasion.y - 0.3 * fh},
                       {cx + 1.3 * fh, chin.y + 0.6 * fh},
                       {cx - 1.3 * fh, chin.y + 0.6 * fh}}),
                 cv::Scalar(cv::GC_PR_FGD));

    // Backdrop estimate: the region where the head may be (the ellipse enlarged, the long-hair
    // trapezoid widened), inpainted from its surroundings.
    cv::Mat lc = lumaChroma(small);
    cv::Mat unknown = cv::Mat::zeros(small.size(), CV_8UC1);
    cv::ellipse(unknown, centre, cv::Size(cvRound(1.0 * fh * s), cvRound(axes.height * 1.35)), 0, 0,
                360, cv::Scalar(255), cv::FILLED);
    cv::fillPoly(unknown,
                 poly({{cx - 0.9 * fh, nasion.y - 0.2 * fh},
                       {cx + 0.9 * fh, nasion.y - 0.2 * fh},
                       {cx + 1.5 * fh, chin.y + 0.9 * fh},
                       {cx - 1.5 * fh, chin.y + 0.9 * fh}}),
                 cv::Scalar(255));
    cv::Mat lc3, plate3;
    std::vector<cv::Mat> ch;
    cv::split(lc, ch);
    cv::merge(std::vector<cv::Mat>{ch[0], ch[1], ch[1]}, lc3);  // inpaint takes 1 or 3 channels
    cv::inpaint(lc3, unknown, plate3, 5, cv::INPAINT_TELEA);
    const cv::Mat feat = features(lc, plate3);

    // Certainly head: the face (jaw line and the brows raised by 0.3 face heights, shrunk by
    // 10 % about its centre) and a band above the nasion, ±0.2 face heights wide and 0.8 high
    // (the vertex is at least 0.85 face heights above the nasion).
    const cv::Point2f upv = (nasion - chin) * static_cast<float>(1.0 / fh);
    std::vector<cv::Point2f> face;
    for (int i = 0; i <= 16; ++i) face.push_back(at(f, i));
    for (int i = 26; i >= 17; --i) face.push_back(at(f, i) + upv * static_cast<float>(0.3 * fh));
    cv::Point2f fc(0, 0);
    for (const auto& p : face) fc += p * (1.f / face.size());
    std::vector<cv::Point> faceSmall;
    for (const auto& p : face) {
        const cv::Point2f q = fc + 0.9f * (p - fc);
        faceSmall.push_back(toSmall(q.x, q.y));
    }
    cv::fillPoly(gc, std::vector<std::vector<cv::Point>>{faceSmall}, cv::Scalar(cv::GC_FGD));
    cv::fillPoly(gc,
                 poly({{cx - 0.2 * fh, nasion.y},
                       {cx + 0.2 * fh, nasion.y},
                       {cx + 0.2 * fh, nasion.y - 0.8 * fh},
                       {cx - 0.2 * fh, nasion.y - 0.8 * fh}}),
                 cv::Scalar(cv::GC_FGD));
    // The region's top and sides are backdrop (the bottom edge is clothing or neck).
    const int b = std::max(2, small.cols / 60);
    const cv::Rect all(0, 0, gc.cols, gc.rows);
    gc(cv::Rect(0, 0, gc.cols, b) & all).setTo(cv::GC_BGD);
    gc(cv::Rect(0, 0, b, gc.rows) & all).setTo(cv::GC_BGD);
    gc(cv::Rect(gc.cols - b, 0, b, gc.rows) & all).setTo(cv::GC_BGD);

    seededGrabCut(feat, gc, kIterations);
    const cv::Mat fgSmall = (gc == cv::GC_FGD) | (gc == cv::GC_PR_FGD);
    // The outline at full resolution, in the same features (the backdrop estimate upsampled),
    // computed where the refinement reads them.
    cv::Mat plateFull;
    cv::resize(plate3, plateFull, roi.size(), 0, 0, cv::INTER_LINEAR);
    const cv::Mat photo = bgr(roi);
    // Half-way to the head's colour at the outline (internal.h): on the real fronts the outline
    // otherwise takes in the 1–2 px of blur around the hair and the cheeks (median IoU against
    // the reference masks 0.918 without, 0.930 with it).
    refineBoundary([&](const cv::Rect& r) { return features(lumaChroma(photo(r)), plateFull(r)); },
                   roi.size(), feat, fgSmall, s, 0.5f)
        .copyTo(full(roi));
    gateBelowEars(bgr, f, fh, full);
    return full;
}

}  // namespace headbooth::pipeline::detect::internal
