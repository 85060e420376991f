// The fit keeps the surface a valid head where the photographs and the model disagree: pinhole
// photographs at the real development set's size (972×544), registered without a calibrated rig
// (orthographic model), from cameras above eye level. Before the fold repair bounded each step's
// displacement, these folded the surface as the real pairs did (fixtures synth --camera pinhole
// --size 972x544, through headbooth process: seed 2 level 37 flipped triangles, seed 1 with
// --camera-pitch 12 70; on the real pairs 27–462).
#include <gtest/gtest.h>

#include "fixture_loader.h"
#include "headbooth/pipeline/detect/detect.h"
#include "headbooth/pipeline/fit/fit.h"
#include "headbooth/pipeline/model/head_template.h"
#include "headbooth/pipeline/register/from_detection.h"

using namespace headbooth::pipeline;
using headbooth::testing::FixtureShape;
using headbooth::testing::loadFixture;

namespace {

void expectFoldFree(std::uint64_t seed, double pitchDeg) {
    auto fx = loadFixture(seed, core::Projection::Pinhole, FixtureShape{972, 544, pitchDeg});
    auto front = core::readImage((fx.dir / "front.png").string()).value();
    auto profile = core::readImage((fx.dir / "profile.png").string()).value();
    detect::DetectInput in;
    in.front = &front;
    in.profile = &profile;
    detect::DetectParams dp;
    dp.profileSide = fx.obs.side;
    auto det = detect::detect(in, dp);
    ASSERT_TRUE(det.ok()) << "seed " << seed << ": " << det.error().message;
    auto obs = registration::observationsFrom(*det);  // no calibrated scale, no rig
    ASSERT_TRUE(obs.ok()) << obs.error().message;
    auto r = fit::fitHead(*obs, model::builtinTemplate());
    ASSERT_TRUE(r.ok()) << "seed " << seed << ": " << r.error().message;
    for (const auto& s : r->steps) {
        std::printf("seed %llu pitch %.0f %-8s flipped %d IoU %.4f / %.4f RMS %.2f / %.2f px\n",
                    static_cast<unsigned long long>(seed), pitchDeg, s.step.c_str(),
                    s.flippedTriangles, s.frontIoU, s.profileIoU, s.frontRmsPx, s.profileRmsPx);
        EXPECT_EQ(s.flippedTriangles, 0) << "seed " << seed << " step " << s.step;
    }
    // Deforming less where the views disagree must not give up the silhouettes.
    EXPECT_GE(r->final().frontIoU, 0.95) << "seed " << seed;
    EXPECT_GE(r->final().profileIoU, 0.95) << "seed " << seed;
}

}  // namespace

TEST(FitFolds, PerspectivePhotosWithoutRigLevel) { expectFoldFree(2, 0); }

TEST(FitFolds, PerspectivePhotosWithoutRigFromAbove) { expectFoldFree(1, 12); }
