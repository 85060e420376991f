#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "fixture_loader.h"
#include "headbooth/pipeline/fit/fit.h"
#include "headbooth/pipeline/model/head_template.h"

using namespace headbooth::pipeline;
using headbooth::testing::loadFixture;

namespace {

/// Mean distance (mm) between corresponding vertices of the face region after the best rigid
/// alignment (Kabsch): the fitted mesh and the ground truth share the template's topology.
double faceDistanceMm(const core::Mesh& fitted, const core::Mesh& gt, const model::HeadTemplate& tmpl) {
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
    for (int i : ids) H += (fitted.positions[i].cast<double>() - ca) * (gt.positions[i].cast<double>() - cb).transpose();
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d R = svd.matrixV() * svd.matrixU().transpose();
    if (R.determinant() < 0) {
        Eigen::Matrix3d V = svd.matrixV();
        V.col(2) *= -1;
        R = V * svd.matrixU().transpose();
    }
    double sum = 0;
    for (int i : ids) sum += (R * (fitted.positions[i].cast<double>() - ca) + cb - gt.positions[i].cast<double>()).norm();
    return sum / ids.size();
}

}  // namespace

TEST(Fit, GroundTruthObservationsSeed1) {
    auto fx = loadFixture(1);
    const auto& tmpl = model::builtinTemplate();
    auto r = fit::fitHead(fx.obs, tmpl);
    ASSERT_TRUE(r.ok()) << r.error().code << ": " << r.error().message;
    for (const auto& s : r->steps)
        std::printf("%-9s rms %.2f / %.2f px  IoU %.4f / %.4f  flipped %d  %.1f ms\n", s.step.c_str(), s.frontRmsPx,
                    s.profileRmsPx, s.frontIoU, s.profileIoU, s.flippedTriangles, s.ms);
    std::printf("registration residual %.2f mm, roll %.2f / %.2f deg\n", r->views.residualRmsMm,
                r->views.frontRollDeg, r->views.profileRollDeg);
    if (!fx.gtMesh.positions.empty() && fx.gtMesh.positions.size() == r->mesh.positions.size())
        std::printf("face distance %.2f mm\n", faceDistanceMm(r->mesh, fx.gtMesh, tmpl));
}
