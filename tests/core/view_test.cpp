#include <gtest/gtest.h>

#include "headbooth/pipeline/core/view.h"

using namespace headbooth::pipeline::core;

TEST(View, FrontOrthographicPutsSubjectLeftOnImageRight) {
    View v = View::orthographic("front", 1600, 1200, View::frontRotation(), 4.0, {0, 0, 0}, 800, 600);
    EXPECT_NEAR(v.project({0, 0, 0}).x(), 800, 1e-9);
    EXPECT_GT(v.project({10, 0, 0}).x(), 800);  // +X (subject's left) to the right
    EXPECT_LT(v.project({0, 10, 0}).y(), 600);  // +Y up is image-up
    EXPECT_LT(v.depth({0, 0, 50}), v.depth({0, 0, 0}));  // nose is nearer the front camera
    EXPECT_TRUE(v.directionToCamera({0, 0, 0}).isApprox(Eigen::Vector3d(0, 0, 1)));
}

TEST(View, LeftProfileNosePointsImageLeft) {
    View v = View::orthographic("profile", 1600, 1200, View::profileRotation(ProfileSide::Left), 4.0,
                                {0, 0, 0}, 800, 600);
    EXPECT_LT(v.project({0, 0, 20}).x(), 800);
    EXPECT_TRUE(v.directionToCamera({0, 0, 0}).isApprox(Eigen::Vector3d(1, 0, 0)));
    View r = View::orthographic("profile", 1600, 1200, View::profileRotation(ProfileSide::Right),
                                4.0, {0, 0, 0}, 800, 600);
    EXPECT_GT(r.project({0, 0, 20}).x(), 800);
    EXPECT_NEAR(View::profileRotation(ProfileSide::Right).determinant(), 1.0, 1e-12);
    EXPECT_NEAR(View::profileRotation(ProfileSide::Left).determinant(), 1.0, 1e-12);
}

TEST(View, ProjectionMatrixAgreesWithProject) {
    const Eigen::Vector3d X(12, -30, 41);
    for (View v : {View::orthographic("o", 800, 600, View::frontRotation(), 2.5, {1, 2, 3}, 400, 300),
                   View::pinhole("p", 800, 600, View::profileRotation(ProfileSide::Left), 1500,
                                 {0, 0, 0}, 900)}) {
        const Eigen::Vector3d h = v.projectionMatrix() * X.homogeneous();
        const Eigen::Vector2d p = h.head<2>() / h.z();
        EXPECT_TRUE(p.isApprox(v.project(X), 1e-9)) << v.name;
    }
}

#include "headbooth/pipeline/core/view_json.h"

TEST(View, JsonRoundTrip) {
    View v = View::pinhole("profile", 1600, 1200, View::profileRotation(ProfileSide::Right), 2000,
                           {1, 2, 3}, 800);
    auto back = viewFromJson(toJson(v));
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(back->name, "profile");
    EXPECT_EQ(back->projection, Projection::Pinhole);
    EXPECT_TRUE(back->projectionMatrix().isApprox(v.projectionMatrix()));
    auto bad = viewFromJson({{"width", 10}});
    EXPECT_FALSE(bad.ok());
}
