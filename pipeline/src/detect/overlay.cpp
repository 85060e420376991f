// Overlay images for a person to check a detection: silhouette tinted and outlined, boxes,
// landmarks with their index or name.
#include <algorithm>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/core/image_cv.h"
#include "internal.h"

namespace headbooth::pipeline::detect {

namespace {

// Colours in BGR.
const cv::Scalar kSil(255, 200, 0), kBox(0, 255, 255), kPoint(0, 0, 255), kText(255, 255, 255),
    kContour(0, 255, 0), kProbe(255, 0, 255);

cv::Mat base(const Image8& rgb, const Silhouette& sil, double& s) {
    cv::Mat bgr = core::toMat(rgb);
    if (bgr.channels() == 1) cv::cvtColor(bgr, bgr, cv::COLOR_GRAY2BGR);
    s = std::max(1.0, bgr.cols / 800.0);  // line width / font scale for big images
    if (!sil.mask.empty()) {
        const cv::Mat m = core::toMat(sil.mask);
        cv::Mat tint(bgr.size(), CV_8UC3, kSil);
        cv::Mat blended;
        cv::addWeighted(bgr, 0.75, tint, 0.25, 0, blended);
        blended.copyTo(bgr, m);
        std::vector<std::vector<cv::Point>> c(1);
        for (const auto& p : sil.contour) c[0].emplace_back(p.x(), p.y());
        cv::polylines(bgr, c, true, kSil, cvRound(2 * s));
        if (sil.neckLineY >= 0)
            cv::line(bgr, {0, sil.neckLineY}, {bgr.cols - 1, sil.neckLineY}, kSil, cvRound(s),
                     cv::LINE_AA);
    }
    return bgr;
}

void dot(cv::Mat& img, const Eigen::Vector2d& p, double s, const cv::Scalar& col) {
    cv::circle(img, cv::Point(cvRound(p.x()), cvRound(p.y())), cvRound(3 * s), col, cv::FILLED,
               cv::LINE_AA);
}

}  // namespace

Image8 drawFrontOverlay(const Image8& rgb, const FrontDetection& f, const Silhouette& sil) {
    double s = 1;
    cv::Mat img = base(rgb, sil, s);
    if (!f.faceBox.empty()) cv::rectangle(img, internal::toRect(f.faceBox), kBox, cvRound(2 * s));
    // The jaw line is a contour; draw it as one.
    std::vector<cv::Point> jaw;
    for (int i = 0; i <= 16; ++i)
        if (f.landmarks[i].found())
            jaw.emplace_back(cvRound(f.landmarks[i].position.x()),
                             cvRound(f.landmarks[i].position.y()));
    if (jaw.size() > 1) cv::polylines(img, jaw, false, kContour, cvRound(s), cv::LINE_AA);
    for (int i = 0; i < 68; ++i) {
        if (!f.landmarks[i].found()) continue;
        dot(img, f.landmarks[i].position, s, kPoint);
    }
    if (f.faceBox.empty()) return core::fromMat8(img);  // no face found: nothing to label
    const std::string label =
        f.detector + "  face " + std::to_string(f.faceBox.width) + "x" +
        std::to_string(f.faceBox.height) +
        (f.detector == "dlib" ? "  yaw " + std::to_string(cvRound(f.yawDeg)) + " deg" : "");
    cv::putText(img, label, cv::Point(f.faceBox.x, std::max(20, f.faceBox.y - cvRound(8 * s))),
                cv::FONT_HERSHEY_SIMPLEX, 0.6 * s, kBox, cvRound(s * 1.5), cv::LINE_AA);
    return core::fromMat8(img);
}

Image8 drawProfileOverlay(const Image8& rgb, const ProfileDetection& p, const Silhouette& sil) {
    double s = 1;
    cv::Mat img = base(rgb, sil, s);
    const cv::Point c(cvRound(p.headCentre.x()), cvRound(p.headCentre.y()));
    for (const auto& e : p.probeEnds)
        cv::line(img, c, cv::Point(cvRound(e.x()), cvRound(e.y())), kProbe, 1, cv::LINE_AA);
    if (!p.headBox.empty()) cv::rectangle(img, internal::toRect(p.headBox), kBox, cvRound(2 * s));
    auto poly = [&](const std::vector<Eigen::Vector2d>& v, const cv::Scalar& col) {
        std::vector<cv::Point> q;
        for (const auto& x : v) q.emplace_back(cvRound(x.x()), cvRound(x.y()));
        if (q.size() > 1) cv::polylines(img, q, false, col, cvRound(s), cv::LINE_AA);
    };
    poly(p.facialContour, kContour);
    poly(p.backContour, cv::Scalar(0, 128, 255));
    // Labels beside their points, towards the inside of the head so that they do not hide the
    // outline. Points close together (the lips) would give overlapping labels: labels are placed
    // top to bottom, each moved down below any label it would overlap, and a moved label gets a
    // leader line to its point.
    const bool left = p.side == ProfileSide::Left;
    const int font = cv::FONT_HERSHEY_SIMPLEX;
    const double fontScale = 0.45 * s;
    const int thick = std::max(1, cvRound(s)), gap = cvRound(3 * s), offset = cvRound(8 * s);
    struct Label {
        std::string name;
        cv::Point point;
        cv::Rect rect;  // text box, image pixels
        int baseline = 0;
    };
    std::vector<Label> labels;
    for (const auto& [name, l] : p.landmarks) {
        dot(img, l.position, s, kPoint);
        Label lab;
        lab.name = name;
        lab.point = cv::Point(cvRound(l.position.x()), cvRound(l.position.y()));
        const cv::Size ts = cv::getTextSize(name, font, fontScale, thick, &lab.baseline);
        // Flipped to the other side where the label would leave the image.
        int x = left ? lab.point.x + offset : lab.point.x - offset - ts.width;
        if (x + ts.width > img.cols) x = lab.point.x - offset - ts.width;
        if (x < 0) x = lab.point.x + offset;
        lab.rect = cv::Rect(x, lab.point.y - ts.height / 2, ts.width, ts.height + lab.baseline);
        labels.push_back(lab);
    }
    std::sort(labels.begin(), labels.end(),
              [](const Label& a, const Label& b) { return a.rect.y < b.rect.y; });
    for (std::size_t i = 0; i < labels.size(); ++i) {
        for (bool moved = true; moved;) {
            moved = false;
            for (std::size_t j = 0; j < i; ++j) {
                const cv::Rect grown(labels[j].rect.x - gap, labels[j].rect.y - gap,
                                     labels[j].rect.width + 2 * gap,
                                     labels[j].rect.height + 2 * gap);
                if ((labels[i].rect & grown).area() > 0) {
                    labels[i].rect.y = grown.y + grown.height;
                    moved = true;
                }
            }
        }
    }
    for (const auto& lab : labels) {
        const bool rightOfPoint = lab.rect.x > lab.point.x;
        const cv::Point anchor(
            rightOfPoint ? lab.rect.x - cvRound(2 * s) : lab.rect.br().x + cvRound(2 * s),
            lab.rect.y + lab.rect.height / 2);
        if (std::abs(anchor.y - lab.point.y) > gap)
            cv::line(img, lab.point, anchor, kText, 1, cv::LINE_AA);
        const cv::Point org(lab.rect.x, lab.rect.y + lab.rect.height - lab.baseline);
        // Dark outline under the white text: readable on skin, hair and backdrop alike.
        cv::putText(img, lab.name, org, font, fontScale, cv::Scalar(0, 0, 0), thick + 2,
                    cv::LINE_AA);
        cv::putText(img, lab.name, org, font, fontScale, kText, thick, cv::LINE_AA);
    }
    return core::fromMat8(img);
}

}  // namespace headbooth::pipeline::detect
