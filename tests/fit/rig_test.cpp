// The fit through a calibrated rig: the rig calibrated from the synthetic calibration target,
// its file, and the fit on pinhole fixtures.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "fit_checks.h"
#include "fixture_loader.h"
#include "headbooth/pipeline/fit/fit.h"
#include "headbooth/pipeline/model/head_template.h"
#include "headbooth/pipeline/register/from_detection.h"
#include "headbooth/pipeline/register/rig.h"
#include "headbooth/pipeline/synth/calibration_target.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <tuple>
#include <vector>

using headbooth::Errc;
using headbooth::errcName;

using namespace headbooth::pipeline;
using namespace headbooth::testing;  // fit_checks.h, fixture_loader.h

namespace {

/// The synthetic calibration target of a seed (`headbooth fixtures calibration-target`),
/// generated once per build tree.
std::filesystem::path calibrationTarget(int seed) {
    namespace fs = std::filesystem;
    const fs::path dir = cacheRoot() / ("calib-target-" + std::to_string(seed));
    if (!fs::exists(dir / "target.json")) {
        static auto source = synth::builtinTemplateSource();
        synth::CalibrationTargetOptions o;
        o.seed = static_cast<std::uint64_t>(seed);
        const fs::path mine = privateDir(dir);
        auto r = synth::writeCalibrationTarget(source.value(), o, mine.string(), true);
        if (!r) throw std::runtime_error(r.error().message);
        publish(mine, dir, "target.json");
    }
    return dir;
}

std::vector<registration::BoardPair> targetPairs(const std::filesystem::path& dir) {
    const auto j = nlohmann::json::parse(std::ifstream(dir / "target.json"));
    std::vector<registration::BoardPair> pairs;
    for (const auto& p : j["poses"]) {
        registration::BoardPair bp;
        bp.frontName = (dir / p["front"].get<std::string>()).string();
        bp.profileName = (dir / p["profile"].get<std::string>()).string();
        bp.front = core::readImage(bp.frontName, true).value();
        bp.profile = core::readImage(bp.profileName, true).value();
        pairs.push_back(std::move(bp));
    }
    return pairs;
}

/// The rig calibrated from a seed's synthetic target (cached next to the target: calibration
/// itself is checked by RigCalibration.SyntheticTargetMatchesGroundTruth).
registration::Rig calibratedRig(int seed) {
    const auto dir = calibrationTarget(seed);
    const auto file = dir / "rig.json";
    if (auto r = registration::loadRig(file.string())) return *r;
    auto rig = registration::calibrateRig(targetPairs(dir));
    if (!rig) throw std::runtime_error(errcName(rig.error().code) + ": " + rig.error().message);
    if (auto w = registration::storeRig(file.string(), *rig); !w)
        throw std::runtime_error(w.error().message);
    return *rig;
}

double angleDeg(const Eigen::Matrix3d& R) {
    return std::acos(std::clamp((R.trace() - 1) / 2, -1.0, 1.0)) * 180 / M_PI;
}

}  // namespace

TEST(RigCalibration, SyntheticTargetMatchesGroundTruth) {
    const auto dir = calibrationTarget(1);
    const auto j = nlohmann::json::parse(std::ifstream(dir / "target.json"));
    const core::View gf = core::viewFromJson(j["views"]["front"]).value();
    const core::View gp = core::viewFromJson(j["views"]["profile"]).value();
    auto rig = registration::calibrateRig(targetPairs(dir));
    ASSERT_TRUE(rig.ok()) << rig.error().code << ": " << rig.error().message;
    std::printf("pairs %d, RMS front %.3f profile %.3f stereo %.3f px\n", rig->pairsUsed,
                rig->frontRmsPx, rig->profileRmsPx, rig->stereoRmsPx);
    for (auto [c, g] : {std::pair{&rig->front, &gf}, std::pair{&rig->profile, &gp}}) {
        std::printf("%s: fx %.1f (gt %.1f) fy %.1f cx %.1f (gt %.1f) cy %.1f (gt %.1f)\n",
                    c->name.c_str(), c->fx, g->fx, c->fy, c->cx, g->cx, c->cy, g->cy);
        EXPECT_NEAR(c->fx / g->fx, 1.0, 0.01) << c->name;
        EXPECT_NEAR(c->fy / g->fy, 1.0, 0.01) << c->name;
        EXPECT_NEAR(c->cx, g->cx, 15.0) << c->name;
        EXPECT_NEAR(c->cy, g->cy, 15.0) << c->name;
    }
    EXPECT_LT(rig->frontRmsPx, 0.5);
    EXPECT_LT(rig->profileRmsPx, 0.5);
    // Relative pose front → profile: ground truth from the head-frame views.
    const Eigen::Matrix3d Rgt = gp.R * gf.R.transpose();
    const Eigen::Vector3d tgt = gp.t - Rgt * gf.t;
    const double dR = angleDeg(rig->profile.R * Rgt.transpose());
    const double dt = (rig->profile.t - tgt).norm();
    std::printf("relative pose error: %.3f deg, %.2f mm (baseline %.0f mm)\n", dR, dt, tgt.norm());
    EXPECT_LT(dR, 0.3);
    EXPECT_LT(dt, 0.01 * tgt.norm());
}

TEST(RigCalibration, BoardNotFoundNamesTheFiles) {
    std::vector<registration::BoardPair> pairs;
    for (int k = 0; k < 5; ++k) {
        registration::BoardPair bp;
        bp.frontName = "blank_front_" + std::to_string(k) + ".png";
        bp.profileName = "blank_profile_" + std::to_string(k) + ".png";
        bp.front = core::Image8(320, 240, 1, 128);
        bp.profile = core::Image8(320, 240, 1, 128);
        pairs.push_back(std::move(bp));
    }
    auto r = registration::calibrateRig(pairs);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::BoardNotFound);
    EXPECT_NE(r.error().message.find("blank_front_3.png"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("0 of 5"), std::string::npos) << r.error().message;
}

TEST(RigFile, RoundTripAndBadFiles) {
    namespace fs = std::filesystem;
    registration::Rig rig;
    rig.front = core::View::pinhole("front", 1600, 1200, Eigen::Matrix3d::Identity(), 3200,
                                    Eigen::Vector3d(0, 0, 1000), 1000);
    rig.front.R = Eigen::Matrix3d::Identity();
    rig.front.t = Eigen::Vector3d::Zero();
    rig.profile = rig.front;
    rig.profile.name = "profile";
    rig.profile.R = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
    rig.profile.t = Eigen::Vector3d(1000, 0, 1000);
    rig.frontRmsPx = 0.12;
    rig.files = {{"a.png", "b.png"}};
    const fs::path dir =
        fs::temp_directory_path() / ("headbooth-rigfile-" + std::to_string(getpid()));
    fs::remove_all(dir);
    const std::string path = (dir / "rig" / "rig.json").string();
    ASSERT_TRUE(registration::storeRig(path, rig).ok());
    auto back = registration::loadRig(path);
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_NEAR((back->profile.R - rig.profile.R).norm(), 0, 1e-12);
    EXPECT_NEAR((back->profile.t - rig.profile.t).norm(), 0, 1e-9);
    EXPECT_DOUBLE_EQ(back->front.fx, rig.front.fx);
    EXPECT_DOUBLE_EQ(back->frontRmsPx, 0.12);
    ASSERT_EQ(back->files.size(), 1u);
    for (const auto& e : fs::directory_iterator(dir / "rig"))
        EXPECT_EQ(e.path().filename(), "rig.json") << "temp file left behind";
    std::ofstream(dir / "bad.json") << "{\"format\": \"something-else\"}";
    auto bad = registration::loadRig((dir / "bad.json").string());
    ASSERT_FALSE(bad.ok());
    EXPECT_EQ(bad.error().code, Errc::BadRig);
    EXPECT_NE(bad.error().message.find("bad.json"), std::string::npos);
    auto missing = registration::loadRig((dir / "none.json").string());
    ASSERT_FALSE(missing.ok());
    EXPECT_EQ(missing.error().code, Errc::NotFound);
    // rigFromConfig: no file → orthographic (nullopt); use_rig = false ignores a file.
    headbooth::config::PipelineFitConfig fc;
    fc.rigFile = (dir / "none.json").string();
    EXPECT_FALSE(registration::rigFromConfig(fc).value().has_value());
    fc.rigFile = path;
    EXPECT_TRUE(registration::rigFromConfig(fc).value().has_value());
    fc.useRig = false;
    EXPECT_FALSE(registration::rigFromConfig(fc).value().has_value());
    fs::remove_all(dir);
}

TEST(RigFit, MismatchedImageSizeIsRefused) {
    auto fx = loadFixture(1, core::Projection::Pinhole);
    registration::RegistrationParams rp;
    rp.rig = calibratedRig(1);
    rp.rig->front.width = 1280;
    auto r = fit::fitHead(fx.obs, model::builtinTemplate(), {}, rp);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::RigMismatch);
    EXPECT_NE(r.error().message.find("1280"), std::string::npos) << r.error().message;
}

// Pinhole fixtures, the rig calibrated from the synthetic target, detector output; the same bounds
// as the orthographic fit.
TEST(RigFit, DetectorOutputPinhole) {
    const auto& tmpl = model::builtinTemplate();
    std::printf(
        "| seed | step | RMS front px | RMS profile px | IoU front | IoU profile | flipped "
        "| ms |\n|---|---|---|---|---|---|---|---|\n");
    for (int seed : seeds("1-2")) {
        auto fx = loadFixture(static_cast<std::uint64_t>(seed), core::Projection::Pinhole);
        auto det = detectFixture(fx);
        ASSERT_TRUE(det.ok()) << "seed " << seed << ": " << det.error().message;
        auto obs = registration::observationsFrom(*det);
        ASSERT_TRUE(obs.ok()) << obs.error().message;
        registration::RegistrationParams rp;
        rp.rig = calibratedRig(seed);
        auto r = fit::fitHead(*obs, tmpl, {}, rp);
        ASSERT_TRUE(r.ok()) << "seed " << seed << ": " << r.error().code << ": "
                            << r.error().message;
        EXPECT_EQ(r->views.front.projection, core::Projection::Pinhole);
        EXPECT_EQ(r->views.profile.projection, core::Projection::Pinhole);
        for (const auto& s : r->steps)
            std::printf("| %d | %s | %.2f | %.2f | %.4f | %.4f | %d | %.0f |\n", seed,
                        s.step.c_str(), s.frontRmsPx, s.profileRmsPx, s.frontIoU, s.profileIoU,
                        s.flippedTriangles, s.ms);
        const double dist = faceDistanceMm(r->mesh, fx.gtMesh, tmpl);
        const double surf = faceSurfaceDistanceMm(r->mesh, fx.gtMesh, tmpl);
        std::printf(
            "| %d | registration residual %.2f mm | surface distance %.2f mm "
            "(vertex-to-vertex %.2f) | warped RMS %.2f / %.2f px |\n",
            seed, r->views.residualRmsMm, surf, dist, r->frontWarpedRmsPx, r->profileWarpedRmsPx);
        if (std::getenv("HEADBOOTH_FIT_VERBOSE")) printLandmarkResiduals(seed, *r, *obs, tmpl);
        expectAcceptance(*r, *obs, seed, surf);  // the same bounds and step check with the rig
    }
}

// Ground-truth observations through the calibrated rig: what registration + fit reach without
// detector noise (the synthetic landmarks are the template's, so the mesh can meet them).
TEST(RigFit, GroundTruthObservationsSeed1) {
    auto fx = loadFixture(1, core::Projection::Pinhole);
    const auto& tmpl = model::builtinTemplate();
    registration::RegistrationParams rp;
    rp.rig = calibratedRig(1);
    auto r = fit::fitHead(fx.obs, tmpl, {}, rp);
    ASSERT_TRUE(r.ok()) << r.error().code << ": " << r.error().message;
    const auto& f = r->final();
    std::printf(
        "rms %.2f / %.2f px  IoU %.4f / %.4f  flipped %d  residual %.2f mm  surface %.2f mm\n",
        f.frontRmsPx, f.profileRmsPx, f.frontIoU, f.profileIoU, f.flippedTriangles,
        r->views.residualRmsMm, faceSurfaceDistanceMm(r->mesh, fx.gtMesh, tmpl));
    std::printf("profile residuals:");
    for (const auto& [name, px] : fx.obs.profile) {
        const std::int32_t v = tmpl.landmarkVertex(name);
        if (v < 0) continue;
        const Eigen::Vector2d d =
            r->views.profile.project(r->mesh.positions[v].cast<double>()) - px;
        std::printf(" %s %.1f,%.1f", name.c_str(), d.x(), d.y());
    }
    std::printf("\n");
    EXPECT_LE(f.frontRmsPx, 1.0);
    EXPECT_LE(f.profileRmsPx, 1.0);
    EXPECT_LT(r->views.residualRmsMm, 1.0);
    EXPECT_EQ(f.flippedTriangles, 0);
}

TEST(RigFile, ConfigDefaultsUnderTheStateDir) {
    namespace cfg = headbooth::config;
    const cfg::Loaded l = cfg::loadString("[storage]\nstate_dir = \"/srv/booth\"\n");
    EXPECT_EQ(l.config.pipeline.fit.rigFile, "/srv/booth/rig/rig.json");
    EXPECT_TRUE(l.config.pipeline.fit.useRig);
    EXPECT_EQ(registration::rigFilePath(l.config), "/srv/booth/rig/rig.json");
    // The derived default is not dumped (a dump holds what was configured).
    EXPECT_EQ(cfg::dump(l.config).find("/srv/booth/rig"), std::string::npos);
    const cfg::Loaded set = cfg::loadString(
        "[pipeline.fit]\nrig_file = \"/etc/headbooth/rig.json\"\nuse_rig = false\n");
    EXPECT_EQ(set.config.pipeline.fit.rigFile, "/etc/headbooth/rig.json");
    EXPECT_FALSE(set.config.pipeline.fit.useRig);
}
