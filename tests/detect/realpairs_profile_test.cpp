// Profile detection on the real development set (docs/detection.md "real photographs"): the
// folder named by HEADBOOTH_REALPAIRS (subjects 021–039, tools/realpairs extracts it), against
// the annotations made by eye in tests/data/realpairs/ (README.md there). Skipped when the
// variable is not set: CI has no real photographs (the synthetic fixture tests in
// fixture_profile_test.cpp guard the same failure modes).
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/image_cv.h"
#include "headbooth/pipeline/detect/detect.h"
#include "headbooth_test/paths.h"

using headbooth::Errc;

namespace {

using namespace headbooth::pipeline;
using headbooth::makeError;
using headbooth::Result;
namespace fs = std::filesystem;

const fs::path kData = headbooth::test::sourceDir() / "tests/data/realpairs";

std::string realpairs() {
    const char* v = std::getenv("HEADBOOTH_REALPAIRS");
    return v && *v ? v : "";
}

#define REQUIRE_REALPAIRS()                                                                    \
    if (realpairs().empty())                                                                   \
    GTEST_SKIP() << "HEADBOOTH_REALPAIRS not set: point it at the extracted real development " \
                    "set (tools/realpairs) to run this test"

struct View {
    std::string subject, image;  // "021", "left_high"
    core::ProfileSide side;
};

std::vector<View> views(bool tilted) {
    std::vector<View> out;
    for (int s = 21; s <= 39; ++s) {
        const std::string subj = "0" + std::to_string(s);
        for (const char* suffix :
             tilted ? std::vector<const char*>{"_high", "_low"} : std::vector<const char*>{""}) {
            out.push_back({subj, std::string("left") + suffix, core::ProfileSide::Left});
            out.push_back({subj, std::string("right") + suffix, core::ProfileSide::Right});
        }
    }
    return out;
}

struct Outcome {
    Result<detect::Silhouette> silhouette = makeError(Errc::NoHead, "not run");
    Result<detect::ProfileDetection> analysis = makeError(Errc::NoHead, "not run");
};

Outcome runProfile(const View& v, core::ProfileSide side) {
    Outcome o;
    auto img = core::readImage(realpairs() + "/" + v.subject + "/" + v.image + ".jpg");
    if (!img) {
        o.silhouette = img.error();
        return o;
    }
    detect::DetectParams p;
    p.profileSide = side;
    std::vector<detect::Warning> w;
    o.silhouette = detect::segmentHead(*img, {"profile", nullptr, nullptr}, p, w);
    if (o.silhouette) o.analysis = detect::analyseProfile(*img, *o.silhouette, p, w);
    // HEADBOOTH_REALPAIRS_DUMP=DIR: the silhouette (PNG) and the detected points and facial
    // contour (JSON) of every view, for looking at them beside the photographs.
    const char* dump = std::getenv("HEADBOOTH_REALPAIRS_DUMP");
    if (dump && *dump && o.silhouette) {
        const std::string base = std::string(dump) + "/" + v.subject + "_" + v.image;
        cv::imwrite(base + ".png", core::toMat(o.silhouette->mask));
        nlohmann::json j;
        if (o.analysis) {
            for (const auto& [name, l] : o.analysis->landmarks)
                j["points"][name] = {l.position.x(), l.position.y()};
            for (const auto& q : o.analysis->facialContour) j["facial"].push_back({q.x(), q.y()});
            for (const auto& q : o.analysis->backContour) j["back"].push_back({q.x(), q.y()});
        } else {
            j["error"] = o.analysis.error().message;
        }
        std::ofstream(base + ".json") << j.dump();
    }
    return o;
}

nlohmann::json readJson(const fs::path& p) {
    std::ifstream in(p);
    return nlohmann::json::parse(in);
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

TEST(RealProfile, DetectsStraightAndTiltedProfiles) {
    REQUIRE_REALPAIRS();
    for (bool tilted : {false, true}) {
        int ok = 0, n = 0;
        for (const View& v : views(tilted)) {
            const Outcome o = runProfile(v, v.side);
            ++n;
            if (o.analysis) {
                ++ok;
                continue;
            }
            const auto& e = o.silhouette ? o.analysis.error() : o.silhouette.error();
            // Straight: every refusal fails; tilted: listed, the count is checked below.
            if (!tilted) {
                ADD_FAILURE_AT(__FILE__, __LINE__)
                    << v.subject << "/" << v.image << ": " << e.code << ": " << e.message;
            } else {
                std::cout << v.subject << "/" << v.image << ": " << e.code << ": " << e.message
                          << "\n";
            }
        }
        // Straight: every profile; tilted: the profile part of the 68-of-76 target (a pair
        // can still fail on its front).
        if (!tilted) {
            EXPECT_EQ(ok, n);
        } else {
            EXPECT_GE(ok, 73) << ok << " of " << n << " tilted profiles";
        }
    }
}

TEST(RealProfile, WrongSideIsRefusedNamingTheKey) {
    REQUIRE_REALPAIRS();
    for (bool tilted : {false, true})
        for (const View& v : views(tilted)) {
            const auto wrong = v.side == core::ProfileSide::Left ? core::ProfileSide::Right
                                                                 : core::ProfileSide::Left;
            const Outcome o = runProfile(v, wrong);
            if (o.analysis) {
                ADD_FAILURE() << v.subject << "/" << v.image << " accepted the wrong side";
                continue;
            }
            const auto& e = o.silhouette ? o.analysis.error() : o.silhouette.error();
            // A view refused with the right side for a reason found before the side is looked
            // at (FaceCut, no nose) keeps that reason; every other view names the side.
            const Outcome right = runProfile(v, v.side);
            const auto& er = right.silhouette
                                 ? right.analysis
                                 : Result<detect::ProfileDetection>(right.silhouette.error());
            const Errc want = er ? Errc::WrongProfileSide : er.error().code;
            EXPECT_EQ(e.code, want) << v.subject << "/" << v.image << ": " << e.message;
            if (e.code == Errc::WrongProfileSide) {
                EXPECT_NE(e.message.find("pipeline.profile_side"), std::string::npos) << e.message;
            }
        }
}

// Landmarks against the annotations: error / annotated head height (vertex to menton), median
// over the views that have the point annotated, per point type. The target is 2 % (the tragus
// 3 %); where a point type does not reach it yet, the test holds it to the figure it reaches
// (docs/detection.md), so that a regression fails.
TEST(RealProfile, LandmarksMatchAnnotations) {
    const std::map<std::string, double> reached = {
        {"labrale_superius", 0.021}, {"stomion", 0.042},  {"labrale_inferius", 0.030},
        {"pogonion", 0.024}, {"menton", 0.026}, {"vertex", 0.044}, {"glabella", 0.027},
        {"opisthocranion", 0.061}};
    REQUIRE_REALPAIRS();
    std::map<std::string, std::vector<double>> err;
    for (const View& v : views(false)) {
        const fs::path ann = kData / "landmarks" / (v.subject + "_" + v.image + ".json");
        ASSERT_TRUE(fs::exists(ann)) << ann;
        const auto ref = readJson(ann)["points"];
        const Outcome o = runProfile(v, v.side);
        EXPECT_TRUE(o.analysis) << v.subject << "/" << v.image;
        auto at = [&](const std::string& n) {
            return Eigen::Vector2d(ref[n][0].get<double>(), ref[n][1].get<double>());
        };
        const double h = (at("vertex") - at("menton")).norm();
        for (const auto& [name, xy] : ref.items()) {
            std::string detName = name;
            if (name == "tragus")
                detName = v.side == core::ProfileSide::Left ? "tragus_left" : "tragus_right";
            // A point the detector did not find (or a refused view) counts as a full head
            // height off.
            if (!o.analysis) {
                err[name].push_back(1.0);
                continue;
            }
            const auto it = o.analysis->landmarks.find(detName);
            if (it == o.analysis->landmarks.end() || !it->second.found())
                std::printf("%s/%s: no %s\n", v.subject.c_str(), v.image.c_str(), name.c_str());
            const double e = it == o.analysis->landmarks.end() || !it->second.found()
                                 ? 1.0
                                 : (it->second.position - at(name)).norm() / h;
            err[name].push_back(e);
        }
    }
    for (const auto& [name, e] : err) {
        const double target = name == "tragus" ? 0.03 : 0.02;
        const auto r = reached.find(name);
        const double limit = r == reached.end() ? target : r->second;
        const double m = median(e);
        std::printf("%-18s median %.2f %% of head height over %zu views (target %.0f %%)\n",
                    name.c_str(), 100 * m, e.size(), 100 * target);
        EXPECT_LE(m, limit) << name;
    }
}

// Silhouettes against the reference polygons (masks/NNN_left.json, masks/NNN_right.json, one
// per straight profile; README.md there says how they were drawn). Both masks are compared above
// the same row: the annotated menton plus a quarter of the annotated head height (the reference
// polygons run further down the neck). A view whose segmentation fails counts as IoU 0.
// The target is 0.96 per view; the bounds below are what the method reaches today
// (docs/detection.md "profile silhouette"), so that a regression fails.
constexpr double kProfileMinIoU = 0.72;     // per view that is segmented
constexpr double kProfileMedianIoU = 0.90;  // over the 38, a refused view counting 0
constexpr int kProfileAtTarget = 1;         // views at IoU ≥ 0.96
constexpr int kProfileRefused = 0;          // segmentation refused

cv::Mat referenceMask(const nlohmann::json& mj) {
    cv::Mat ref = cv::Mat::zeros(mj["size"][1].get<int>(), mj["size"][0].get<int>(), CV_8UC1);
    std::vector<std::vector<cv::Point>> polys;
    for (const auto& poly : mj["polygons"]) {
        polys.emplace_back();
        for (const auto& q : poly)
            polys.back().emplace_back(cvRound(q[0].get<double>()), cvRound(q[1].get<double>()));
    }
    cv::fillPoly(ref, polys, cv::Scalar(255));
    return ref;
}

TEST(RealProfile, SilhouettesMatchReferenceMasks) {
    REQUIRE_REALPAIRS();
    std::vector<double> ious;
    int refused = 0;
    for (const View& v : views(false)) {
        const std::string name = v.subject + "/" + v.image;
        const fs::path mp = kData / "masks" / (v.subject + "_" + v.image + ".json");
        const fs::path lp = kData / "landmarks" / (v.subject + "_" + v.image + ".json");
        ASSERT_TRUE(fs::exists(mp)) << mp;
        ASSERT_TRUE(fs::exists(lp)) << lp;
        cv::Mat ref = referenceMask(readJson(mp));
        const auto pts = readJson(lp)["points"];
        const double h =
            std::hypot(pts["vertex"][0].get<double>() - pts["menton"][0].get<double>(),
                       pts["vertex"][1].get<double>() - pts["menton"][1].get<double>());
        const int cut = std::min(ref.rows, cvRound(pts["menton"][1].get<double>() + 0.25 * h));
        const Outcome o = runProfile(v, v.side);
        double iou = 0;
        if (!o.silhouette) {
            ++refused;
            std::printf("%s: no silhouette: %s\n", name.c_str(),
                        o.silhouette.error().message.c_str());
        } else {
            cv::Mat got = core::toMat(o.silhouette->mask).clone();
            ASSERT_EQ(got.size(), ref.size()) << name;
            ref.rowRange(cut, ref.rows).setTo(0);
            got.rowRange(cut, got.rows).setTo(0);
            const double inter = cv::countNonZero(ref & got), uni = cv::countNonZero(ref | got);
            iou = uni > 0 ? inter / uni : 0;
        }
        std::printf("%s IoU %.3f (above row %d)\n", name.c_str(), iou, cut);
        if (o.silhouette) {
            EXPECT_GE(iou, kProfileMinIoU) << name;
        }
        ious.push_back(iou);
    }
    ASSERT_EQ(ious.size(), 38u);
    const double m = median(ious);
    const auto atTarget =
        std::count_if(ious.begin(), ious.end(), [](double x) { return x >= 0.96; });
    std::printf("profile IoU over %zu views: min %.3f, median %.3f, at least 0.96: %d\n",
                ious.size(), *std::min_element(ious.begin(), ious.end()), m, int(atTarget));
    EXPECT_GE(m, kProfileMedianIoU);
    EXPECT_GE(atTarget, kProfileAtTarget);
    EXPECT_LE(refused, kProfileRefused);
}

}  // namespace
