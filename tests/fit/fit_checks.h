#pragma once
// Test helpers of the fit tests (fit_test.cpp, rig_test.cpp): distances of a fitted face to the
// ground truth, the seeds to run and the acceptance checks shared by the orthographic and the
// pinhole fixtures.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "headbooth/pipeline/fit/fit.h"
#include "headbooth/pipeline/model/head_template.h"

namespace headbooth::testing {

using namespace headbooth::pipeline;

/// The face-region vertices (face weight > 0.5) and the rigid alignment (Kabsch) taking them
/// onto the ground truth's: p ↦ R (p − ca) + cb. The ground truth shares the template topology.
struct FaceAlignment {
    std::vector<int> ids;
    Eigen::Vector3d ca, cb;
    Eigen::Matrix3d R;
};

inline FaceAlignment alignFace(const core::Mesh& fitted, const core::Mesh& gt,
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
inline double faceDistanceMm(const core::Mesh& fitted, const core::Mesh& gt,
                             const model::HeadTemplate& tmpl) {
    const auto [ids, ca, cb, R] = alignFace(fitted, gt, tmpl);
    double sum = 0;
    for (int i : ids)
        sum += (R * (fitted.positions[i].cast<double>() - ca) + cb - gt.positions[i].cast<double>())
                   .norm();
    return sum / ids.size();
}

inline Eigen::Vector3d closestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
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

/// The face distance bound of the fit: mean distance (mm) from the fitted face-region vertices to
/// the ground-truth *surface* (closest point on its triangles), after the same rigid (Kabsch)
/// alignment as faceDistanceMm. Unlike the vertex-to-vertex figure it does not count vertices
/// that slid along the surface.
inline double faceSurfaceDistanceMm(const core::Mesh& fitted, const core::Mesh& gt,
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

/// Seeds of the detector-output test: HEADBOOTH_FIT_SEEDS="1-10" or "1,4,7"; default 1-3.
inline std::vector<int> seeds(const char* fallback = "1-3") {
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

inline const fit::StepMetrics* step(const fit::FitResult& r, const std::string& name) {
    for (const auto& s : r.steps)
        if (s.step == name) return &s;
    return nullptr;
}

/// The fit's bounds (landmark RMS of the fitted mesh itself ≤ 2 px per view, and through the
/// correction warps too; IoU ≥ 0.97 per view; no flips; face surface distance `surfMm` ≤ 2 mm)
/// and the step check (step d beats step b on IoU and RMS in both views).
inline void expectAcceptance(const fit::FitResult& r, const registration::Observations& obs,
                             int seed, double surfMm) {
    const auto& f = r.final();
    // The final IoU (the fit's own coverage: front-facing triangles at cell centres, against
    // the photo mask's pixel counts) is the rasterizer's figure within 0.003 (the largest gap
    // on these fixtures: 0.0025, seed 1 orthographic).
    EXPECT_NEAR(f.frontIoU, fit::silhouetteIoU(r.mesh, r.views.front, obs.frontMask), 0.003)
        << "seed " << seed;
    EXPECT_NEAR(f.profileIoU, fit::silhouetteIoU(r.mesh, r.views.profile, obs.profileMask), 0.003)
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

/// HEADBOOTH_FIT_VERBOSE output: the per-landmark residuals (px) of the fitted mesh, which
/// points drive the RMS (every profile landmark, the front ones over 2 px).
inline void printLandmarkResiduals(int seed, const fit::FitResult& r,
                                   const registration::Observations& obs,
                                   const model::HeadTemplate& tmpl) {
    std::printf("seed %d profile residuals:", seed);
    for (const auto& [name, px] : obs.profile) {
        const std::int32_t v = tmpl.landmarkVertex(name);
        if (v < 0) continue;
        const Eigen::Vector2d d = r.views.profile.project(r.mesh.positions[v].cast<double>()) - px;
        std::printf(" %s %.1f,%.1f", name.c_str(), d.x(), d.y());
    }
    std::printf("\nseed %d front residuals > 2 px:", seed);
    for (int i = 17; i < 68; ++i) {
        const Eigen::Vector2d d =
            r.views.front.project(r.mesh.positions[tmpl.front[i].vertex].cast<double>()) -
            obs.front[i];
        if (d.norm() > 2) std::printf(" %d %.1f,%.1f", i, d.x(), d.y());
    }
    std::printf("\n");
}

}  // namespace headbooth::testing
