#include <gtest/gtest.h>

#include "headbooth/pipeline/core/mesh.h"

using headbooth::Errc;

using namespace headbooth::pipeline::core;

namespace {
Mesh tetrahedron() {
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    return m;
}
}  // namespace

TEST(Mesh, NormalsPointOutwardsOnClosedMesh) {
    Mesh m = tetrahedron();
    m.recomputeNormals();
    const Vec3f c(0.25f, 0.25f, 0.25f);
    for (std::size_t i = 0; i < m.vertexCount(); ++i)
        EXPECT_GT(m.normals[i].dot(m.positions[i] - c), 0) << i;
}

TEST(Mesh, ValidateNamesTheProblem) {
    Mesh m = tetrahedron();
    EXPECT_TRUE(m.validate().ok());
    m.triangles.push_back({0, 1, 9});
    auto r = m.validate();
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::BadIndex);
    m = tetrahedron();
    m.positions[2].y() = std::numeric_limits<float>::quiet_NaN();
    EXPECT_EQ(m.validate().error().code, Errc::NonFinite);
    m = tetrahedron();
    m.uvs.resize(2);
    EXPECT_EQ(m.validate().error().code, Errc::BadAttribute);
}

TEST(Mesh, WeldedIdsJoinSeamDuplicates) {
    Mesh m = tetrahedron();
    m.positions.push_back(m.positions[1]);
    auto ids = m.weldedIds();
    EXPECT_EQ(ids[4], 1);
    EXPECT_EQ(ids[3], 3);
}
