#include <algorithm>
#include <cmath>
#include <mutex>

#include <opencv2/imgproc.hpp>

#include "headbooth/config/pipeline.h"
#include "headbooth/pipeline/core/image_cv.h"
#include "internal.h"

namespace headbooth::pipeline::detect {

const char* toString(FrontDetector d) {
    switch (d) {
        case FrontDetector::Dlib:
            return "dlib";
        case FrontDetector::Classic:
            return "classic";
        case FrontDetector::Auto:
            return "auto";
    }
    return "auto";
}

const char* toString(SilhouetteMethod m) {
    switch (m) {
        case SilhouetteMethod::Plate:
            return "plate";
        case SilhouetteMethod::GrabCut:
            return "grabcut";
        case SilhouetteMethod::Skin:
            return "skin";
    }
    return "grabcut";
}

std::optional<FrontDetector> frontDetectorFromString(const std::string& s) {
    if (s == "dlib") return FrontDetector::Dlib;
    if (s == "classic") return FrontDetector::Classic;
    if (s == "auto") return FrontDetector::Auto;
    return std::nullopt;
}

std::optional<ProfileSide> profileSideFromString(const std::string& s) {
    if (s == "left") return ProfileSide::Left;
    if (s == "right") return ProfileSide::Right;
    return std::nullopt;
}

DetectParams paramsFromConfig(const config::PipelineConfig& c) {
    DetectParams p;
    switch (c.detect.detector) {
        case config::Detector::Dlib:
            p.detector = FrontDetector::Dlib;
            break;
        case config::Detector::Classic:
            p.detector = FrontDetector::Classic;
            break;
        case config::Detector::Auto:
            p.detector = FrontDetector::Auto;
            break;
    }
    p.shapePredictor = c.detect.shapePredictor;
    p.haarDir = c.detect.haarDir;
    p.profileSide = c.profileSide == config::ProfileSide::Right ? ProfileSide::Right
                                                                 : ProfileSide::Left;
    return p;
}

std::string defaultShapePredictor() {
    return HEADBOOTH_DLIB_MODEL;
}

std::string defaultHaarDir() {
    return HEADBOOTH_HAAR_DIR;
}

Eigen::Vector2d FrontDetection::eyeCentre(bool subjectRight) const {
    const int first = subjectRight ? 36 : 42;
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    int n = 0;
    for (int i = first; i < first + 6; ++i)
        if (landmarks[i].found()) sum += landmarks[i].position, ++n;
    return n ? Eigen::Vector2d(sum / n) : Eigen::Vector2d::Zero();
}

namespace internal {

void seededGrabCut(const cv::Mat& image, cv::Mat& mask, int iterations) {
    cv::theRNG() = cv::RNG(0x9E3779B9u);
    cv::Mat bgModel, fgModel;
    cv::grabCut(image, mask, cv::Rect(), bgModel, fgModel, iterations, cv::GC_INIT_WITH_MASK);
}

namespace {

// Skin region in the CrCb plane. Kán adjusts its region by hand on training images; we use
// the widely used Chai & Ngan box (Cr 133–173, Cb 77–127) widened slightly towards low Cr so
// that flash-lit pale skin and shaded cheeks stay inside, with rounded corners (an ellipse
// intersected with the box) so that saturated reds and yellows stay outside.
cv::Mat buildSkinLut() {
    cv::Mat lut(256, 256, CV_8UC1, cv::Scalar(0));  // row = Cr, col = Cb
    for (int cr = 0; cr < 256; ++cr)
        for (int cb = 0; cb < 256; ++cb) {
            const double u = (cr - 152.0) / 26.0, v = (cb - 104.0) / 30.0;
            const bool inBox = cr >= 131 && cr <= 178 && cb >= 74 && cb <= 130;
            if (inBox && u * u + v * v <= 1.6) lut.at<std::uint8_t>(cr, cb) = 255;
        }
    return lut;
}

}  // namespace

cv::Mat skinMask(const cv::Mat& bgr) {
    static const cv::Mat lut = buildSkinLut();
    cv::Mat ycrcb;
    cv::cvtColor(bgr, ycrcb, cv::COLOR_BGR2YCrCb);
    cv::Mat mask(bgr.size(), CV_8UC1);
    for (int y = 0; y < ycrcb.rows; ++y) {
        const cv::Vec3b* src = ycrcb.ptr<cv::Vec3b>(y);
        std::uint8_t* dst = mask.ptr<std::uint8_t>(y);
        for (int x = 0; x < ycrcb.cols; ++x) {
            // Very dark and blown-out pixels carry no usable chroma.
            const int Y = src[x][0];
            dst[x] = (Y > 35 && Y < 250) ? lut.at<std::uint8_t>(src[x][1], src[x][2]) : 0;
        }
    }
    return mask;
}

Result<void> checkImage(const Image8& rgb, const std::string& camera, const DetectParams& params) {
    if (rgb.empty() || rgb.width <= 0 || rgb.height <= 0)
        return makeError(Errc::UniformImage, camera + " camera: the image is empty (0 pixels)");
    if (rgb.channels != 3 && rgb.channels != 1)
        return makeError(Errc::CorruptImage, camera +
                                                 " camera: expected an RGB or grey image, got " +
                                                 std::to_string(rgb.channels) + " channels");
    if (rgb.width < params.minImageSide || rgb.height < params.minImageSide)
        return makeError(Errc::ImageTooSmall,
                         camera + " camera: the image is " + std::to_string(rgb.width) + "x" +
                             std::to_string(rgb.height) + " pixels; at least " +
                             std::to_string(params.minImageSide) +
                             " pixels on each side are needed (check the camera resolution)");
    // Spread of the grey level on a sparse grid (every 4th pixel and row): cheap, and enough
    // to tell a blank frame from a photograph.
    double sum = 0, sum2 = 0;
    std::size_t n = 0;
    for (int y = 0; y < rgb.height; y += 4) {
        const std::uint8_t* row = rgb.row(y);
        for (int x = 0; x < rgb.width; x += 4) {
            const std::uint8_t* p = row + static_cast<std::size_t>(x) * rgb.channels;
            const double g = rgb.channels == 3 ? 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2] : p[0];
            sum += g, sum2 += g * g, ++n;
        }
    }
    const double mean = sum / n;
    const double stddev = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
    if (stddev < params.minContrast) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.1f", stddev);
        return makeError(Errc::UniformImage,
                         camera + " camera: the image is uniform (grey level spread " + buf +
                             "); check that the lens cap is off, the flash fired and the camera "
                             "is pointed at the subject");
    }
    return {};
}

cv::Mat largestComponent(const cv::Mat& mask) {
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
    int best = 0, bestArea = 0;
    for (int i = 1; i < n; ++i)
        if (stats.at<int>(i, cv::CC_STAT_AREA) > bestArea)
            best = i, bestArea = stats.at<int>(i, cv::CC_STAT_AREA);
    cv::Mat out = cv::Mat::zeros(mask.size(), CV_8UC1);
    if (best > 0) out.setTo(255, labels == best);
    return out;
}

cv::Mat componentAt(const cv::Mat& mask, cv::Point seed) {
    if (seed.x < 0 || seed.y < 0 || seed.x >= mask.cols || seed.y >= mask.rows ||
        mask.at<std::uint8_t>(seed) == 0)
        return largestComponent(mask);
    cv::Mat labels;
    cv::connectedComponents(mask, labels, 8, CV_32S);
    cv::Mat out = cv::Mat::zeros(mask.size(), CV_8UC1);
    out.setTo(255, labels == labels.at<int>(seed));
    return out;
}

cv::Mat fillHoles(const cv::Mat& mask) {
    // Flood the background from a 1-pixel frame around the image; what it does not reach is a
    // hole inside the head (eyes, mouth, glasses) and belongs to the head.
    cv::Mat padded;
    cv::copyMakeBorder(mask, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::Mat flood = padded.clone();
    cv::floodFill(flood, cv::Point(0, 0), cv::Scalar(255));
    cv::Mat holes;
    cv::bitwise_not(flood, holes);
    cv::Mat out = padded | holes;
    return out(cv::Rect(1, 1, mask.cols, mask.rows)).clone();
}

std::vector<cv::Point> outerContour(const cv::Mat& mask) {
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    std::size_t best = 0;
    double bestArea = -1;
    for (std::size_t i = 0; i < contours.size(); ++i) {
        const double a = cv::contourArea(contours[i]);
        if (a > bestArea) bestArea = a, best = i;
    }
    return contours.empty() ? std::vector<cv::Point>{} : contours[best];
}

Box toBox(const cv::Rect& r) {
    return Box{r.x, r.y, r.width, r.height};
}
cv::Rect toRect(const Box& b) {
    return cv::Rect(b.x, b.y, b.width, b.height);
}

double faceRank(const cv::Rect& box, cv::Size image) {
    const double cx = box.x + box.width * 0.5, cy = box.y + box.height * 0.5;
    const double dx = (cx - image.width * 0.5) / (image.width * 0.5);
    const double dy = (cy - image.height * 0.5) / (image.height * 0.5);
    const double d = std::min(1.0, std::sqrt(0.5 * (dx * dx + dy * dy)));
    const double centrality = 1.0 - 0.7 * d;
    return static_cast<double>(box.area()) * centrality;
}

}  // namespace internal
}  // namespace headbooth::pipeline::detect
