// The tragus on a profile photograph. The ear is not part of the outline, so the facial-contour
// analysis cannot give it; what marks it in the image is the concha: the bowl of the ear in
// front of the ear canal is the strongest small dark hollow on the side of the head (a
// morphological black-hat — closing minus image — lights it up, along with the helix fold and
// hair strands, which are thinner). The tragus is the concha's anterior rim.
//
// Search: a window behind the nose where the ear sits in adult proportions (0.24–0.70 head
// heights behind the pronasale, 0.16 above to 0.20 below it), weighted by a Gaussian around
// the typical position (0.46 behind, 0.03 below; σ 0.12 × 0.08 head heights). These were
// measured on the annotations of the real development set (tests/data/realpairs/), where the
// tragus lies 0.41–0.50 head heights behind the pronasale depending on how far the visitor
// turns towards the camera.
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "internal.h"

namespace headbooth::pipeline::detect::internal {

std::optional<Landmark> findTragus(const cv::Mat& bgr, const Eigen::Vector2d& pronasale,
                                   double headHeight, bool noseLeft) {
    const double h = headHeight;
    if (bgr.empty() || h < 40) return std::nullopt;
    const double fwd = noseLeft ? -1.0 : 1.0;  // image x per unit "anterior"
    const double xa = pronasale.x() - fwd * 0.70 * h, xb = pronasale.x() - fwd * 0.24 * h;
    const cv::Rect win = cv::Rect(cvFloor(std::min(xa, xb)), cvFloor(pronasale.y() - 0.16 * h),
                                  cvCeil(std::abs(xb - xa)), cvCeil(0.36 * h)) &
                         cv::Rect(0, 0, bgr.cols, bgr.rows);
    if (win.width < 8 || win.height < 8) return std::nullopt;
    cv::Mat grey;
    cv::cvtColor(bgr(win), grey, cv::COLOR_BGR2GRAY);
    grey.convertTo(grey, CV_32F);
    const int k = std::max(5, cvRound(0.05 * h)) | 1;
    cv::Mat hat;
    cv::morphologyEx(grey, hat, cv::MORPH_BLACKHAT,
                     cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k}));
    // Concha-sized evidence (σ 0.02 h) times the position prior; its peak is inside the bowl.
    cv::Mat wide, fine;
    cv::GaussianBlur(hat, wide, cv::Size(), 0.02 * h);
    cv::GaussianBlur(hat, fine, cv::Size(), std::max(1.0, 0.006 * h));
    const double cx = pronasale.x() - fwd * 0.46 * h - win.x, cy = pronasale.y() + 0.03 * h - win.y;
    const double sx = 0.12 * h, sy = 0.08 * h;
    int px = -1, py = -1;
    float best = 0.f;
    for (int y = 0; y < wide.rows; ++y) {
        const float* w = wide.ptr<float>(y);
        const double dy = (y - cy) / sy;
        for (int x = 0; x < wide.cols; ++x) {
            const double dx = (x - cx) / sx;
            const float v = w[x] * static_cast<float>(std::exp(-0.5 * (dx * dx + dy * dy)));
            if (v > best) best = v, px = x, py = y;
        }
    }
    // No hollow at all (hair over the ear, a hat): no tragus. 3 grey levels of black-hat
    // averaged over the concha is well below any visible ear (≥ 9 on the development set).
    if (px < 0 || wide.at<float>(py, px) < 3.f) return std::nullopt;
    // From the peak forward along its row to where the hollow ends (half the peak's depth).
    const float* row = fine.ptr<float>(py);
    const float edge = 0.5f * row[px];
    const int step = noseLeft ? -1 : 1;
    int x = px;
    while (x + step >= 0 && x + step < fine.cols && row[x] >= edge) x += step;
    const double conf = std::clamp(wide.at<float>(py, px) / 15.0, 0.1, 0.8);
    return Landmark{Eigen::Vector2d(x + win.x, py + win.y), conf};
}

}  // namespace headbooth::pipeline::detect::internal
