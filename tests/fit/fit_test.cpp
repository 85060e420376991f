#include <gtest/gtest.h>

#include <Eigen/Dense>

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
using headbooth::testing::loadFixture;

namespace {

/// The face-region vertices (face weight > 0.5) and the rigid alignment (Kabsch) taking them
/// onto the ground truth's: p ↦ R (p − ca) + cb. The ground truth shares the template topology.
struct FaceAlignment {
    std::vector<int> ids;
    Eigen::Vector3d ca, cb;
    Eigen::Matrix3d R;
};

FaceAlignment alignFace(const core::Mesh& fitted, const core::Mesh& gt,
                        const model::HeadTemplate& tmpl) {
    const std::vector<float>* face = tmpl.weights("face");
    std::vector<int> ids;
    for (std::size_t i = 0; i < fitted.positions.size(); ++i)
        if (!face || (*face)[i] > 0.5f) ids.push_back(static_cast<int>(i));
    Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
    for (int i : ids) {
        ca += fitted.positions[i].cast<double>();
        cb += gt.positions[i].cast<double>();
    }
    ca /= ids.size();
    cb /= ids.size();
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    for (int i : ids)
        H += (fitted.positions[i].cast<double>() - ca) *
             (gt.positions[i].cast<double>() - cb).transpose();
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d R = svd.matrixV() * svd.matrixU().transpose();
    if (R.determinant() < 0) {
        Eigen::Matrix3d V = svd.matrixV();
        V.col(2) *= -1;
        R = V * svd.matrixU().transpose();
    }
    return {std::move(ids), ca, cb, R};
}

/// Mean distance (mm) between corresponding vertices of the face region after the best rigid
/// alignment (Kabsch): the fitted mesh and the ground truth share the template's topology.
double faceDistanceMm(const core::Mesh& fitted, const core::Mesh& gt,
                      const model::HeadTemplate& tmpl) {
    const auto [ids, ca, cb, R] = alignFace(fitted, gt, tmpl);
    double sum = 0;
    for (int i : ids)
        sum += (R * (fitted.positions[i].cast<double>() - ca) + cb - gt.positions[i].cast<double>())
                   .norm();
    return sum / ids.size();
}

Eigen::Vector3d closestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                  const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
    // Ericson, Real-Time Collision Detection §5.1.5.
    const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
    const double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0 && d2 <= 0) return a;
    const Eigen::Vector3d bp = p - b;
    const double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0 && d4 <= d3) return b;
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
    const Eigen::Vector3d cp = p - c;
    const double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0 && d5 <= d6) return c;
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
        return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
    const double denom = 1.0 / (va + vb + vc);
    return a + ab * (vb * denom) + ac * (vc * denom);
}

/// Issue 5 acceptance 1 literally: mean distance (mm) from the fitted face-region vertices to
/// the ground-truth *surface* (closest point on its triangles), after the same rigid (Kabsch)
/// alignment as faceDistanceMm. Unlike the vertex-to-vertex figure it does not count vertices
/// that slid along the surface.
double faceSurfaceDistanceMm(const core::Mesh& fitted, const core::Mesh& gt,
                             const model::HeadTemplate& tmpl) {
    const auto [ids, ca, cb, R] = alignFace(fitted, gt, tmpl);
    // Uniform grid over the ground-truth vertices; a vertex's incident triangles are searched.
    const double cell = 4.0;
    auto key = [&](const Eigen::Vector3d& p) {
        return std::make_tuple(static_cast<int>(std::floor(p.x() / cell)),
                               static_cast<int>(std::floor(p.y() / cell)),
                               static_cast<int>(std::floor(p.z() / cell)));
    };
    std::map<std::tuple<int, int, int>, std::vector<int>> grid;
    for (std::size_t i = 0; i < gt.positions.size(); ++i)
        grid[key(gt.positions[i].cast<double>())].push_back(static_cast<int>(i));
    std::vector<std::vector<int>> incident(gt.positions.size());
    for (std::size_t f = 0; f < gt.triangles.size(); ++f)
        for (int k = 0; k < 3; ++k) incident[gt.triangles[f][k]].push_back(static_cast<int>(f));
    double sum = 0;
    for (int i : ids) {
        const Eigen::Vector3d p = R * (fitted.positions[i].cast<double>() - ca) + cb;
        double best = (p - gt.positions[i].cast<double>()).norm();  // correspondence bound
        const auto [kx, ky, kz] = key(p);
        for (int dx = -1; dx <= 1; ++dx)
            for (int dy = -1; dy <= 1; ++dy)
                for (int dz = -1; dz <= 1; ++dz) {
                    auto it = grid.find({kx + dx, ky + dy, kz + dz});
                    if (it == grid.end()) continue;
                    for (int v : it->second)
                        for (int f : incident[v]) {
                            const auto& t = gt.triangles[f];
                            const Eigen::Vector3d q =
                                closestOnTriangle(p, gt.positions[t[0]].cast<double>(),
                                                  gt.positions[t[1]].cast<double>(),
                                                  gt.positions[t[2]].cast<double>());
                            best = std::min(best, (p - q).norm());
                        }
                }
        sum += best;
    }
    return sum / ids.size();
}

}  // namespace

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

namespace {

/// Seeds of the detector-output test: HEADBOOTH_FIT_SEEDS="1-10" or "1,4,7"; default 1-3.
std::vector<int> seeds(const char* fallback = "1-3") {
    const char* env = std::getenv("HEADBOOTH_FIT_SEEDS");
    const std::string s = env ? env : fallback;
    std::vector<int> out;
    if (auto dash = s.find('-'); dash != std::string::npos) {
        for (int i = std::stoi(s.substr(0, dash)); i <= std::stoi(s.substr(dash + 1)); ++i)
            out.push_back(i);
    } else {
        std::size_t p = 0;
        while (p < s.size()) {
            const std::size_t c = s.find(',', p);
            out.push_back(std::stoi(s.substr(p, c - p)));
            p = c == std::string::npos ? s.size() : c + 1;
        }
    }
    return out;
}

const fit::StepMetrics* step(const fit::FitResult& r, const std::string& name) {
    for (const auto& s : r.steps)
        if (s.step == name) return &s;
    return nullptr;
}

/// Acceptance 1 (landmark RMS of the fitted mesh itself ≤ 2 px per view, and through the
/// correction warps too; IoU ≥ 0.97 per view; no flips; face surface distance `surfMm` ≤ 2 mm)
/// and acceptance 2 (step d beats step b on IoU and RMS in both views).
void expectAcceptance(const fit::FitResult& r, const registration::Observations& obs, int seed,
                      double surfMm) {
    const auto& f = r.final();
    // The metrics' IoU (mesh coverage sampled on a half-resolution grid against the photo
    // mask's pixel counts) is the full-resolution rasterizer's figure within 0.002.
    EXPECT_NEAR(f.frontIoU, fit::silhouetteIoU(r.mesh, r.views.front, obs.frontMask), 0.002)
        << "seed " << seed;
    EXPECT_NEAR(f.profileIoU, fit::silhouetteIoU(r.mesh, r.views.profile, obs.profileMask), 0.002)
        << "seed " << seed;
    EXPECT_LE(f.frontRmsPx, 2.0) << "seed " << seed;
    EXPECT_LE(r.frontWarpedRmsPx, 2.0) << "seed " << seed;
    EXPECT_LE(r.profileWarpedRmsPx, 2.0) << "seed " << seed;
    EXPECT_LE(f.profileRmsPx, 2.0) << "seed " << seed;
    EXPECT_GE(f.frontIoU, 0.97) << "seed " << seed;
    EXPECT_GE(f.profileIoU, 0.97) << "seed " << seed;
    EXPECT_EQ(f.flippedTriangles, 0) << "seed " << seed;
    EXPECT_LE(surfMm, 2.0) << "seed " << seed;
    const auto* b = step(r, "local");
    ASSERT_NE(b, nullptr) << "seed " << seed;
    EXPECT_GT(f.frontIoU, b->frontIoU) << "seed " << seed;
    EXPECT_GT(f.profileIoU, b->profileIoU) << "seed " << seed;
    EXPECT_LT(f.frontRmsPx, b->frontRmsPx) << "seed " << seed;
    EXPECT_LT(f.profileRmsPx, b->profileRmsPx) << "seed " << seed;
}

}  // namespace

// Issue 5 acceptance 1–2: fit to the detector's output (dlib landmarks, GrabCut silhouettes,
// profile analysis), orthographic fixtures at 1600×1200 with the calibrated image scale.
TEST(Fit, DetectorOutputOrthographic) {
    const auto& tmpl = model::builtinTemplate();
    std::printf(
        "| seed | step | RMS front px | RMS profile px | IoU front | IoU profile | flipped "
        "| ms | face dist mm |\n|---|---|---|---|---|---|---|---|---|\n");
    for (int seed : seeds()) {
        auto fx = loadFixture(static_cast<std::uint64_t>(seed));
        auto front = core::readImage((fx.dir / "front.png").string()).value();
        auto profile = core::readImage((fx.dir / "profile.png").string()).value();
        detect::DetectInput in;
        in.front = &front;
        in.profile = &profile;
        detect::DetectParams dp;
        dp.profileSide = fx.obs.side;
        auto det = detect::detect(in, dp);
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
        if (std::getenv("HEADBOOTH_FIT_VERBOSE")) {
            // Per-landmark residuals (px) of the fitted mesh: which points drive the RMS.
            std::printf("seed %d profile residuals:", seed);
            for (const auto& [name, px] : obs->profile) {
                const std::int32_t v = tmpl.landmarkVertex(name);
                if (v < 0) continue;
                const Eigen::Vector2d d =
                    r->views.profile.project(r->mesh.positions[v].cast<double>()) - px;
                std::printf(" %s %.1f,%.1f", name.c_str(), d.x(), d.y());
            }
            std::printf("\nseed %d front residuals > 2 px:", seed);
            for (int i = 17; i < 68; ++i) {
                const Eigen::Vector2d d =
                    r->views.front.project(r->mesh.positions[tmpl.front[i].vertex].cast<double>()) -
                    obs->front[i];
                if (d.norm() > 2) std::printf(" %d %.1f,%.1f", i, d.x(), d.y());
            }
            std::printf("\n");
        }
        std::printf("| %d | surface distance %.2f mm (vertex-to-vertex %.2f) |\n", seed, surf,
                    dist);
        std::printf("| %d | warped | %.2f | %.2f | | | | %d / %d centres, max %.1f / %.1f px | |\n",
                    seed, r->frontWarpedRmsPx, r->profileWarpedRmsPx, r->views.frontWarp.size(),
                    r->views.profileWarp.size(), r->views.frontWarp.maxOffsetPx(),
                    r->views.profileWarp.maxOffsetPx());
        // The face distance of acceptance 1 is the surface distance `surf`; the vertex-to-vertex
        // figure also counts vertices that slid along the surface (docs/fit.md).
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

// ---------- calibrated rig (issue 5 acceptance 3) ----------

namespace {

using headbooth::testing::cacheRoot;
using headbooth::testing::privateDir;
using headbooth::testing::publish;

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

// Issue 5 acceptance 3: pinhole fixtures, the rig calibrated from the synthetic target, detector
// output; the thresholds of acceptance 1.
TEST(RigFit, DetectorOutputPinhole) {
    const auto& tmpl = model::builtinTemplate();
    std::printf(
        "| seed | step | RMS front px | RMS profile px | IoU front | IoU profile | flipped "
        "| ms |\n|---|---|---|---|---|---|---|---|\n");
    for (int seed : seeds("1-2")) {
        auto fx = loadFixture(static_cast<std::uint64_t>(seed), core::Projection::Pinhole);
        auto front = core::readImage((fx.dir / "front.png").string()).value();
        auto profile = core::readImage((fx.dir / "profile.png").string()).value();
        detect::DetectInput in;
        in.front = &front;
        in.profile = &profile;
        detect::DetectParams dp;
        dp.profileSide = fx.obs.side;
        auto det = detect::detect(in, dp);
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
        if (std::getenv("HEADBOOTH_FIT_VERBOSE")) {
            std::printf("seed %d profile residuals:", seed);
            for (const auto& [name, px] : obs->profile) {
                const std::int32_t v = tmpl.landmarkVertex(name);
                if (v < 0) continue;
                const Eigen::Vector2d d =
                    r->views.profile.project(r->mesh.positions[v].cast<double>()) - px;
                std::printf(" %s %.1f,%.1f", name.c_str(), d.x(), d.y());
            }
            std::printf("\nseed %d front residuals > 2 px:", seed);
            for (int i = 17; i < 68; ++i) {
                const Eigen::Vector2d d =
                    r->views.front.project(r->mesh.positions[tmpl.front[i].vertex].cast<double>()) -
                    obs->front[i];
                if (d.norm() > 2) std::printf(" %d %.1f,%.1f", i, d.x(), d.y());
            }
            std::printf("\n");
        }
        expectAcceptance(*r, *obs, seed, surf);  // acceptance 1 and 2 with the rig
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
