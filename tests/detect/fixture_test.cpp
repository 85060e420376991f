// Accuracy on synthetic fixtures with ground truth, and the bad-input cases that need a real face,
// built from fixture images.
//
// Fixtures are generated with the CLI (`headbooth fixtures synth`) once per test binary into a
// temporary directory. Defaults keep the run short (seeds 1–3, 800×600); the full table of
// docs/detection.md comes from
//   HEADBOOTH_DETECT_SEEDS=1-10 HEADBOOTH_DETECT_SIZE=1600x1200
//   build/tests/test_detect_fixtures --gtest_filter='*Accuracy*'
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "fixture_util.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/image_cv.h"
#include "headbooth/pipeline/detect/detect.h"

namespace {

using namespace detect_test;
using namespace headbooth::pipeline;
class Accuracy : public ::testing::TestWithParam<std::string> {};

TEST_P(Accuracy, DlibFrontProfileSilhouettes) {
    double fe = 0, pe = 0, ce = 0, iouF = 1, iouP = 1;
    std::map<std::string, double> perName;
    int n = 0;
    std::printf(
        "| seed | camera | front err %% | classic err %% | profile err %% | IoU front | IoU "
        "profile |\n");
    for (int seed : seeds()) {
        const Fixture& f = fixture(seed, GetParam());
        detect::DetectInput in;
        in.front = &f.front;
        in.profile = &f.profile;
        auto r = detect::detect(in, paramsFor(f));
        ASSERT_TRUE(r.ok()) << "seed " << seed << ": " << r.error().code << ": "
                            << r.error().message;
        EXPECT_EQ(r->front.detector, "dlib");
        std::map<std::string, double> each;
        const double e1 = frontError(r->front, f), e2 = profileError(r->profile, f, &each);
        const double i1 = iou(r->frontSilhouette.mask, f.gtFront);
        const double i2 = iou(r->profileSilhouette.mask, f.gtProfile);
        detect::DetectParams cp = paramsFor(f);
        cp.detector = detect::FrontDetector::Classic;
        std::vector<detect::Warning> w;
        auto c = detect::detectFront(f.front, cp, w);
        ASSERT_TRUE(c.ok()) << "classic, seed " << seed << ": " << c.error().message;
        const double e3 = classicError(*c, f);
        std::printf("| %d | %s | %.2f | %.2f | %.2f | %.4f | %.4f |\n", seed, GetParam().c_str(),
                    100 * e1, 100 * e3, 100 * e2, i1, i2);
        for (auto& [k, v] : each) perName[k] += v;
        fe += e1, pe += e2, ce += e3, ++n;
        iouF = std::min(iouF, i1), iouP = std::min(iouP, i2);
        EXPECT_LE(e3, 0.05) << "classic front error, seed " << seed;
        EXPECT_GE(i1, 0.97) << "front silhouette, seed " << seed;
        EXPECT_GE(i2, 0.97) << "profile silhouette, seed " << seed;
    }
    std::printf("per profile landmark (mean %% of head height):");
    for (auto& [k, v] : perName) std::printf(" %s %.2f", k.c_str(), 100 * v / n);
    std::printf("\n");
    // The accuracy bounds (front ≤ 2 %, profile ≤ 2 % of the face / head height, means over the
    // seeds) and the classic detector's (≤ 5 %, on every seed: asserted in the loop above).
    EXPECT_LE(fe / n, 0.02) << "front landmark error, mean over seeds";
    EXPECT_LE(pe / n, 0.02) << "profile landmark error, mean over seeds";
    EXPECT_LE(ce / n, 0.05) << "classic front error, mean over seeds";
}

INSTANTIATE_TEST_SUITE_P(Cameras, Accuracy, ::testing::Values("ortho", "pinhole"));

// Mean distance of the eye points 36–47 from the ground truth, in face heights.
double eyeError(const detect::FrontDetection& d, const Fixture& f) {
    const auto& gt = f.meta["landmarks"]["front"];
    double e = 0;
    for (int i = 36; i <= 47; ++i) e += (d.landmarks[i].position - pt(gt[i])).norm();
    return e / 12 / f.meta["face_height_px"].get<double>();
}

// The eye outline refinement (DetectParams::refineEyes): corners and lids on the white of the
// eye. On every seed the eye points must be closer to the truth than dlib's own, and on the
// mean clearly so (1600×1200 suite, seeds 1–10: 2.28 → 0.74 % of the face height).
TEST(EyeRefinement, CornersAndLidsCloserThanDlibAlone) {
    double on = 0, off = 0;
    int n = 0;
    for (int seed : seeds()) {
        const Fixture& f = fixture(seed, "ortho");
        detect::DetectParams p = paramsFor(f);
        p.templateOffsets = false;  // the eye step alone (the offsets move eye points too)
        std::vector<detect::Warning> w;
        auto refined = detect::detectFront(f.front, p, w);
        p.refineEyes = false;
        auto plain = detect::detectFront(f.front, p, w);
        ASSERT_TRUE(refined.ok() && plain.ok()) << "seed " << seed;
        const double a = eyeError(*refined, f), b = eyeError(*plain, f);
        std::printf("seed %d: eye points %.2f %% refined, %.2f %% dlib alone\n", seed, 100 * a,
                    100 * b);
        EXPECT_LT(a, b) << "seed " << seed;
        // Points other than the eyes are left as they were.
        for (int i = 0; i < 68; ++i) {
            if (i >= 36 && i <= 47) continue;
            EXPECT_EQ(refined->landmarks[i].position, plain->landmarks[i].position) << i;
        }
        on += a, off += b, ++n;
    }
    EXPECT_LT(on / n, 0.7 * off / n);
    EXPECT_LT(on / n, 0.015);
}

// Mean distance of the front inner points 17–67 from the ground truth, in face heights.
double innerError(const detect::FrontDetection& d, const Fixture& f) {
    const auto& gt = f.meta["landmarks"]["front"];
    double e = 0;
    for (int i = 17; i < 68; ++i) e += (d.landmarks[i].position - pt(gt[i])).norm();
    return e / 51 / f.meta["face_height_px"].get<double>();
}

// The template offsets (DetectParams::templateOffsets): the front points the detector places
// systematically off the template's landmark vertices move by the mean offset measured on seeds
// 11–20. On the test seeds (not used for the table) the front inner points must be closer to the
// truth on the mean, the jaw line must stay where the detector put it, and the profile points
// (no table: placed by their anatomical definitions) must not move.
TEST(TemplateOffsets, FrontInnerPointsCloserToTheTemplateVertices) {
    double frontOn = 0, frontOff = 0;
    int n = 0;
    for (int seed : seeds()) {
        const Fixture& f = fixture(seed, "ortho");
        detect::DetectInput in;
        in.front = &f.front;
        in.profile = &f.profile;
        detect::DetectParams p = paramsFor(f);
        auto on = detect::detect(in, p);
        p.templateOffsets = false;
        auto off = detect::detect(in, p);
        ASSERT_TRUE(on.ok() && off.ok()) << "seed " << seed;
        const double a = innerError(on->front, f), b = innerError(off->front, f);
        std::printf("seed %d: inner points %.2f %% with offsets, %.2f %% without\n", seed,
                    100 * a, 100 * b);
        for (int i = 0; i <= 16; ++i)
            EXPECT_EQ(on->front.landmarks[i].position, off->front.landmarks[i].position) << i;
        ASSERT_EQ(on->profile.landmarks.size(), off->profile.landmarks.size());
        for (const auto& [name, l] : on->profile.landmarks)
            EXPECT_EQ(l.position, off->profile.landmarks.at(name).position) << name;
        frontOn += a, frontOff += b, ++n;
    }
    // The eval suite's seeds 1–10 at 1600×1200 (docs/detection.md): inner points 1.24 → 0.77 %
    // of the face height (means). Here (800×600, seeds 1–3): 1.09 / 1.05 / 1.27 → 0.71 / 0.54 /
    // 1.02 %.
    EXPECT_LT(frontOn / n, 0.85 * frontOff / n);
}

}  // namespace
