// Profile detection on synthetic fixtures with conditions of real profile photographs: a
// bright panel behind the back of the head (`fixtures synth --profile-panel`), cameras above
// or below eye level (`--camera-pitch`), and a garment joined to the neck (`--collar`; without
// the clothing gate of silhouette_profile.cpp the outline runs on over it: seed 3 IoU
// 0.78–0.80). On the light default wall the panel and pitch fixtures do not make the detection
// of before the profile's own GrabCut fail (it finds them too); they guard the new path on
// them. A dark main backdrop behind the face is what made the real profiles fail;
// docs/detection.md "Not done".
#include <cctype>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "fixture_util.h"
#include "headbooth/pipeline/detect/detect.h"

using headbooth::Errc;

namespace {

using namespace detect_test;
using namespace headbooth::pipeline;
using headbooth::makeError;
using headbooth::Result;

struct ProfileRun {
    Result<detect::Silhouette> silhouette = makeError(Errc::NoHead, "not run");
    Result<detect::ProfileDetection> analysis = makeError(Errc::NoHead, "not run");
};

ProfileRun runProfile(const Fixture& f, const detect::DetectParams& p) {
    ProfileRun r;
    std::vector<detect::Warning> w;
    r.silhouette = detect::segmentHead(f.profile, {"profile", nullptr, nullptr}, p, w);
    if (r.silhouette) r.analysis = detect::analyseProfile(f.profile, *r.silhouette, p, w);
    return r;
}

class HardProfile : public ::testing::TestWithParam<std::string> {};

// The profile is found, on the right side, with the outline and the landmarks as accurate as
// on the plain fixtures (docs/detection.md: IoU ≥ 0.97, landmarks ≤ 2 % of the head height on
// the mean; here each seed ≤ 3 %).
TEST_P(HardProfile, FoundWithAccurateOutlineAndLandmarks) {
    for (int seed : seeds()) {
        const Fixture& f = fixture(seed, "pinhole", GetParam());
        const ProfileRun r = runProfile(f, paramsFor(f));
        ASSERT_TRUE(r.silhouette) << "seed " << seed << ": " << r.silhouette.error().code << ": "
                                  << r.silhouette.error().message;
        ASSERT_TRUE(r.analysis) << "seed " << seed << ": " << r.analysis.error().code << ": "
                                << r.analysis.error().message;
        const double i = iou(r.silhouette->mask, f.gtProfile);
        const double e = profileError(*r.analysis, f);
        std::printf("%s seed %d: IoU %.4f, landmarks %.2f %%\n", GetParam().c_str(), seed, i,
                    100 * e);
        EXPECT_GE(i, 0.95) << "seed " << seed;
        EXPECT_LE(e, 0.03) << "seed " << seed;
    }
}

// With the side set wrong, the refusal says so and names the key to change.
TEST_P(HardProfile, WrongSideRefused) {
    for (int seed : seeds()) {
        const Fixture& f = fixture(seed, "pinhole", GetParam());
        detect::DetectParams p = paramsFor(f);
        p.profileSide = p.profileSide == core::ProfileSide::Left ? core::ProfileSide::Right
                                                                 : core::ProfileSide::Left;
        const ProfileRun r = runProfile(f, p);
        ASSERT_TRUE(r.silhouette) << "seed " << seed << ": " << r.silhouette.error().message;
        ASSERT_FALSE(r.analysis) << "seed " << seed;
        EXPECT_EQ(r.analysis.error().code, Errc::WrongProfileSide) << r.analysis.error().message;
        EXPECT_NE(r.analysis.error().message.find("pipeline.profile_side"), std::string::npos);
    }
}

INSTANTIATE_TEST_SUITE_P(Fixtures, HardProfile,
                         ::testing::Values("--profile-panel", "--profile-panel --camera-pitch 12",
                                           "--profile-panel --camera-pitch=-12", "--collar",
                                           "--collar --dark-backdrop"),
                         [](const auto& info) {
                             std::string n;
                             for (std::size_t i = 0; i < info.param.size(); ++i) {
                                 const char c = info.param[i];
                                 if (std::isalnum(static_cast<unsigned char>(c)))
                                     n += c;
                                 else if (c == '-' && i > 0 && info.param[i - 1] == '=')
                                     n += "minus";
                             }
                             return n;
                         });

}  // namespace
