#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "fit_checks.h"
#include "fixture_loader.h"
#include "headbooth/pipeline/fit/fit.h"
#include "headbooth/pipeline/model/head_template.h"
#include "headbooth/pipeline/register/from_detection.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <tuple>
#include <vector>

using headbooth::Errc;

using namespace headbooth::pipeline;
using namespace headbooth::testing;  // fit_checks.h, fixture_loader.h

TEST(Fit, GroundTruthObservationsSeed1) {
    auto fx = loadFixture(1);
    const auto& tmpl = model::builtinTemplate();
    auto r = fit::fitHead(fx.obs, tmpl);
    ASSERT_TRUE(r.ok()) << r.error().code << ": " << r.error().message;
    for (const auto& s : r->steps)
        std::printf("%-9s rms %.2f / %.2f px  IoU %.4f / %.4f  flipped %d  %.1f ms\n",
                    s.step.c_str(), s.frontRmsPx, s.profileRmsPx, s.frontIoU, s.profileIoU,
                    s.flippedTriangles, s.ms);
    std::printf("registration residual %.2f mm, roll %.2f / %.2f deg\n", r->views.residualRmsMm,
                r->views.frontRollDeg, r->views.profileRollDeg);
    if (!fx.gtMesh.positions.empty() && fx.gtMesh.positions.size() == r->mesh.positions.size())
        std::printf("face distance %.2f mm\n", faceDistanceMm(r->mesh, fx.gtMesh, tmpl));
}

// Fit to the detector's output (dlib landmarks, GrabCut silhouettes, profile analysis),
// orthographic fixtures at 1600×1200 with the calibrated image scale.
TEST(Fit, DetectorOutputOrthographic) {
    const auto& tmpl = model::builtinTemplate();
    std::printf(
        "| seed | step | RMS front px | RMS profile px | IoU front | IoU profile | flipped "
        "| ms | face dist mm |\n|---|---|---|---|---|---|---|---|---|\n");
    for (int seed : seeds()) {
        auto fx = loadFixture(static_cast<std::uint64_t>(seed));
        auto det = detectFixture(fx);
        ASSERT_TRUE(det.ok()) << "seed " << seed << ": " << det.error().message;
        auto obs = registration::observationsFrom(*det, fx.frontGt.scale, fx.profileGt.scale);
        ASSERT_TRUE(obs.ok()) << obs.error().message;
        fit::FitParams fp;
        if (std::getenv("HEADBOOTH_FIT_NOREPIN")) fp.contourRepin = false;
        if (const char* e = std::getenv("HEADBOOTH_FIT_REPIN_RADIUS"))
            fp.repinRadiusMm = std::atof(e);
        if (const char* e = std::getenv("HEADBOOTH_FIT_REPIN_EXCLUDE")) {
            std::string s = e;
            std::size_t p = 0;
            while (p < s.size()) {
                const std::size_t c = s.find(',', p);
                fp.repinExclude.push_back(s.substr(p, c - p));
                p = c == std::string::npos ? s.size() : c + 1;
            }
        }
        auto r = fit::fitHead(*obs, tmpl, fp);
        ASSERT_TRUE(r.ok()) << "seed " << seed << ": " << r.error().code << ": "
                            << r.error().message;
        const double dist = faceDistanceMm(r->mesh, fx.gtMesh, tmpl);
        const double surf = faceSurfaceDistanceMm(r->mesh, fx.gtMesh, tmpl);
        for (const auto& s : r->steps)
            std::printf("| %d | %s | %.2f | %.2f | %.4f | %.4f | %d | %.0f | %s |\n", seed,
                        s.step.c_str(), s.frontRmsPx, s.profileRmsPx, s.frontIoU, s.profileIoU,
                        s.flippedTriangles, s.ms,
                        &s == &r->steps.back() ? std::to_string(dist).substr(0, 4).c_str() : "");
        if (std::getenv("HEADBOOTH_FIT_VERBOSE")) printLandmarkResiduals(seed, *r, *obs, tmpl);
        std::printf("| %d | surface distance %.2f mm (vertex-to-vertex %.2f) |\n", seed, surf,
                    dist);
        std::printf("| %d | warped | %.2f | %.2f | | | | %d / %d centres, max %.1f / %.1f px | |\n",
                    seed, r->frontWarpedRmsPx, r->profileWarpedRmsPx, r->views.frontWarp.size(),
                    r->views.profileWarp.size(), r->views.frontWarp.maxOffsetPx(),
                    r->views.profileWarp.maxOffsetPx());
        // The face distance bound is on the surface distance `surf`; the vertex-to-vertex figure
        // also counts vertices that slid along the surface (docs/fit.md).
        expectAcceptance(*r, *obs, seed, surf);
        EXPECT_LE(dist, 3.0) << "seed " << seed;  // vertex-to-vertex, a looser sanity bound
    }
}

// ---------- bad input ----------

TEST(FitBadInput, MissingMidlinePoints) {
    auto fx = loadFixture(1);
    auto obs = fx.obs;
    for (const char* n : {"nasion", "pronasale", "subnasale", "stomion", "menton"})
        obs.profile.erase(n);
    auto r = fit::fitHead(obs, model::builtinTemplate());
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::MissingMidline);
    EXPECT_NE(r.error().message.find("pronasale"), std::string::npos) << r.error().message;
}

// A real profile (a dark face on a dark curtain) had its brow taken for the nose: every point
// below followed it, the "chin" landed on the nose, and the fit built a head with the ear on the
// neck. Such points sit on a head far lower than it is long, which registration refuses.
TEST(FitBadInput, ProfilePointsTooHighOnTheHeadAreRefused) {
    auto fx = loadFixture(1);
    auto obs = fx.obs;
    ASSERT_TRUE(obs.profile.count("glabella") && obs.profile.count("opisthocranion") &&
                obs.profile.count("vertex") && obs.profile.count("menton"));
    const double top = obs.profile.at("glabella").y();
    for (auto& [name, q] : obs.profile)
        if (q.y() > top && name != "opisthocranion" && name.rfind("tragus", 0) != 0)
            q.y() = top + 0.3 * (q.y() - top);
    auto r = fit::fitHead(obs, model::builtinTemplate());
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::MissingMidline) << r.error().message;
    EXPECT_NE(r.error().message.find("too high on the head outline"), std::string::npos)
        << r.error().message;
    // The same points where they belong register.
    EXPECT_TRUE(fit::fitHead(fx.obs, model::builtinTemplate()).ok());
}

TEST(FitBadInput, ResidualBeyondBound) {
    auto fx = loadFixture(1);
    auto obs = fx.obs;
    obs.profile["menton"].y() += 120;  // profile chin far below the front's
    registration::RegistrationParams rp;
    rp.maxResidualMm = 3.0;
    auto r = fit::fitHead(obs, model::builtinTemplate(), {}, rp);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::RegistrationFailed) << r.error().message;
}

TEST(FitBadInput, SilhouetteThatDoesNotMatchFails) {
    auto fx = loadFixture(1);
    auto obs = fx.obs;
    // A profile "silhouette" that is a small blob far from the head: IoU far below 0.8.
    for (auto& v : obs.profileMask.data) v = 0;
    for (int y = 10; y < 60; ++y)
        for (int x = 10; x < 60; ++x) obs.profileMask.at(x, y) = 255;
    auto r = fit::fitHead(obs, model::builtinTemplate());
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::FitFailed);
    EXPECT_NE(r.error().message.find("profile"), std::string::npos) << r.error().message;
}

TEST(FitBadInput, CoincidentLandmarksDoNotCrash) {
    auto fx = loadFixture(1);
    auto obs = fx.obs;
    // Every inner-face landmark on one pixel: coincident RBF targets.
    for (int i = 17; i < 68; ++i) obs.front[i] = obs.front[30];
    auto r = fit::fitHead(obs, model::builtinTemplate());
    if (!r.ok()) {
        const Errc c = r.error().code;
        EXPECT_TRUE(c == Errc::RegistrationFailed || c == Errc::DegenerateFit ||
                    c == Errc::FitFailed)
            << c;
    } else {
        EXPECT_EQ(r->final().flippedTriangles, 0);
    }
}

TEST(FitBadInput, UndetectedFrontLandmarksAreAWeakDetection) {
    detect::DetectionResult det;
    det.frontSilhouette.mask = core::Image8(64, 48, 1, 0);
    det.profileSilhouette.mask = core::Image8(64, 48, 1, 0);
    det.front.detector = "classic";
    for (int i = 36; i < 48; ++i) det.front.landmarks[i] = {Eigen::Vector2d(i, i), 0.9};
    auto o = registration::observationsFrom(det);
    ASSERT_FALSE(o.ok());
    EXPECT_EQ(o.error().code, Errc::WeakDetection);
    EXPECT_NE(o.error().message.find("0, 1"), std::string::npos) << o.error().message;
}
