// Front view on the real development photographs (subjects 021–039 of the FRMDB mugshot
// database, extracted outside the repository; HEADBOOTH_REALPAIRS names the folder): detection
// and the visitor checks on the straight and tilted fronts, and the front silhouette against
// the reference masks drawn by eye (tests/data/realpairs/masks, README there). Skipped when
// the photographs are absent (CI); the synthetic fixtures guard the same failure modes there.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/image_cv.h"
#include "headbooth/pipeline/detect/detect.h"
#include "headbooth_test/paths.h"

using headbooth::Errc;
using headbooth::errcName;

namespace {

using namespace headbooth::pipeline;
namespace fs = std::filesystem;

std::string realpairs() {
    const char* v = std::getenv("HEADBOOTH_REALPAIRS");
    return v && *v ? v : "";
}

// The development subjects only (001–020 are held out and never read).
std::vector<std::string> subjects() {
    std::vector<std::string> out;
    for (int s = 21; s <= 39; ++s) {
        char buf[8];
        std::snprintf(buf, sizeof buf, "%03d", s);
        out.emplace_back(buf);
    }
    return out;
}

struct FrontRun {
    std::string error;  // empty: detected
    std::vector<std::string> warnings;
    detect::FrontDetection det;
    detect::Silhouette sil;
};

FrontRun runFront(const std::string& path) {
    FrontRun r;
    auto img = core::readImage(path);
    if (!img) {
        r.error = "unreadable";
        return r;
    }
    detect::DetectParams params;
    std::vector<detect::Warning> w;
    auto det = detect::detectFront(*img, params, w);
    if (!det) {
        r.error = errcName(det.error().code);
    } else {
        r.det = *det;
        detect::SegmentHints hints;
        hints.face = &r.det;
        auto sil = detect::segmentHead(*img, hints, params, w);
        if (!sil)
            r.error = errcName(sil.error().code);
        else
            r.sil = *sil;
    }
    for (const auto& x : w) r.warnings.push_back(errcName(x.code));
    return r;
}

bool has(const std::vector<std::string>& v, const std::string& code) {
    return std::find(v.begin(), v.end(), code) != v.end();
}

// Reference mask (head + hair + neck) rows above its neck line, and that line.
cv::Mat referenceMask(const nlohmann::json& j, int& neckLine) {
    const int w = j["size"][0].get<int>(), h = j["size"][1].get<int>();
    cv::Mat m = cv::Mat::zeros(h, w, CV_8UC1);
    for (const auto& poly : j["polygons"]) {
        std::vector<cv::Point> pts;
        for (const auto& p : poly) pts.emplace_back(p[0].get<int>(), p[1].get<int>());
        cv::fillPoly(m, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(255));
    }
    neckLine = j.value("neck_line_y", h);
    return m;
}

double iouAbove(const cv::Mat& a, const cv::Mat& b, int rows) {
    const cv::Rect r(0, 0, a.cols, std::min(rows, a.rows));
    const cv::Mat aa = a(r) > 0, bb = b(r) > 0;
    const double inter = cv::countNonZero(aa & bb), uni = cv::countNonZero(aa | bb);
    return uni > 0 ? inter / uni : 0.0;
}

TEST(RealFront, DetectsEveryFrontWithoutFalseWarnings) {
    const std::string root = realpairs();
    if (root.empty())
        GTEST_SKIP() << "HEADBOOTH_REALPAIRS not set: the real development photographs "
                        "(../shared/tools/realpairs) are needed";
    std::map<std::string, int> outcomes;
    int eyes = 0, turned = 0, total = 0, tiltedRefused = 0;
    for (const auto& s : subjects())
        for (const std::string pose : {"", "_high", "_low"}) {
            const std::string path = root + "/" + s + "/front" + pose + ".jpg";
            if (!fs::exists(path)) continue;
            const FrontRun r = runFront(path);
            ++total;
            ++outcomes[r.error.empty() ? "ok" : r.error];
            std::ostringstream ws;
            for (const auto& c : r.warnings) ws << c << " ";
            std::cout << s << pose << ": " << (r.error.empty() ? "ok" : r.error) << " yaw "
                      << std::fixed << std::setprecision(1) << r.det.yawDeg << " open eyes "
                      << r.det.openEyes << " " << ws.str() << "\n";
            // Straight fronts must all be detected; from a camera well above or below eye level
            // a face may be refused, but only as not found or cut (026_high: the top of the
            // head out of the frame and the face foreshortened; 027_high: face looking down).
            if (pose.empty()) {
                EXPECT_TRUE(r.error.empty()) << s << pose << ": " << r.error;
            } else if (!r.error.empty()) {
                ++tiltedRefused;
                EXPECT_TRUE(r.error == "NoFace" || r.error == "FaceCut")
                    << s << pose << ": " << r.error;
            }
            if (has(r.warnings, "EyesClosed")) ++eyes;
            if (has(r.warnings, "FaceTurned")) ++turned;
            EXPECT_FALSE(has(r.warnings, "EyesClosed")) << s << pose;
            EXPECT_FALSE(has(r.warnings, "FaceTurned")) << s << pose << " yaw " << r.det.yawDeg;
        }
    ASSERT_GT(total, 0) << "no front photographs under " << root;
    EXPECT_LE(tiltedRefused, 2) << "tilted fronts refused";
    std::cout << "fronts " << total << ":";
    for (const auto& [k, v] : outcomes) std::cout << " " << k << " " << v;
    std::cout << "; EyesClosed " << eyes << ", FaceTurned " << turned << "\n";
}

// Minimum per image and median of the front silhouette's IoU against the reference masks.
// The target is 0.96 per image; these bounds are what the method reaches today
// (docs/detection.md "front silhouette"), so that a regression fails.
constexpr double kMinIoU = 0.79;
constexpr double kMedianIoU = 0.925;

TEST(RealFront, SilhouetteMatchesReferenceMasks) {
    const std::string root = realpairs();
    if (root.empty())
        GTEST_SKIP() << "HEADBOOTH_REALPAIRS not set: the real development photographs "
                        "(../shared/tools/realpairs) are needed";
    const fs::path masks = headbooth::test::sourceDir() / "tests/data/realpairs/masks";
    std::vector<double> ious;
    for (const auto& s : subjects()) {
        const fs::path ref = masks / (s + "_front.json");
        const std::string photo = root + "/" + s + "/front.jpg";
        if (!fs::exists(ref) || !fs::exists(photo)) continue;
        nlohmann::json j;
        std::ifstream(ref) >> j;
        int neck = 0;
        const cv::Mat want = referenceMask(j, neck);
        const FrontRun r = runFront(photo);
        ASSERT_TRUE(r.error.empty()) << s << ": " << r.error;
        const cv::Mat got = core::toMat(r.sil.mask);
        ASSERT_EQ(got.size(), want.size()) << s;
        const double v = iouAbove(got, want, neck);
        ious.push_back(v);
        std::cout << s << ": IoU " << std::fixed << std::setprecision(3) << v << " (above row "
                  << neck << "; neck line " << r.sil.neckLineY << ")\n";
        EXPECT_GE(v, kMinIoU) << s;
    }
    ASSERT_FALSE(ious.empty()) << "no reference masks found in " << masks;
    std::vector<double> sorted = ious;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted[sorted.size() / 2];
    std::cout << "front IoU over " << ious.size() << ": min " << sorted.front() << ", median "
              << median << ", at least 0.96: "
              << std::count_if(ious.begin(), ious.end(), [](double v) { return v >= 0.96; })
              << "\n";
    EXPECT_GE(median, kMedianIoU);
}

}  // namespace
