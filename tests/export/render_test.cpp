// A render of the re-imported .glb matches a render of the original.
// Both are rendered with the CPU rasterizer (core/rasterizer.h) from the template head with a
// detailed texture: the texel at each pixel's interpolated UV (our convention, row 0 = v 1), so a
// flipped V, a swapped channel, a lost normal or a moved vertex all change pixels.
#include <gtest/gtest.h>

#include "headbooth/pipeline/core/rasterizer.h"
#include "headbooth/pipeline/core/view.h"
#include "headbooth/pipeline/export/gltf.h"
#include "headbooth/pipeline/model/head_template.h"
#include "synthetic_head.h"
#include "test_util.h"

using namespace headbooth;
using namespace headbooth::pipeline;
using namespace headbooth::pipeline::exporter;

namespace {

core::Image8 renderTextured(const core::Mesh& mesh, const core::Image8& tex,
                            const core::View& view) {
    const core::ViewBuffer buf = core::rasterizeView(mesh, view);
    core::Image8 img(view.width, view.height, 3, 0);
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x) {
            const int t = buf.triangleAt(x, y);
            if (t == core::kNoTriangle) continue;
            const auto& tri = mesh.triangles[t];
            const Eigen::Vector2f b = buf.baryAt(x, y);
            const core::Vec2f uv = (1 - b.x() - b.y()) * mesh.uvs[tri[0]] +
                                   b.x() * mesh.uvs[tri[1]] + b.y() * mesh.uvs[tri[2]];
            const core::Vec3f n = ((1 - b.x() - b.y()) * mesh.normals[tri[0]] +
                                   b.x() * mesh.normals[tri[1]] + b.y() * mesh.normals[tri[2]])
                                      .normalized();
            const Eigen::Vector3d toCam = view.directionToCamera(Eigen::Vector3d::Zero());
            const float shade = 0.3f + 0.7f * std::max(0.0f, n.dot(toCam.cast<float>()));
            const int tx = std::clamp(static_cast<int>(uv.x() * tex.width), 0, tex.width - 1);
            const int ty =
                std::clamp(static_cast<int>((1.0f - uv.y()) * tex.height), 0, tex.height - 1);
            for (int c = 0; c < 3; ++c)
                img.at(x, y, c) = static_cast<std::uint8_t>(std::lround(tex.at(tx, ty, c) * shade));
        }
    return img;
}

}  // namespace

TEST(GlbRender, ReimportedTemplateHeadRendersLikeTheOriginal) {
    const auto dir = test::scratchDir("render");
    core::HeadModel head;
    head.name = "render_test";
    head.mesh = model::builtinTemplate().mesh;
    head.mesh.vertexAttributes.clear();
    head.texture = test::syntheticTexture(1024);
    ASSERT_GE(head.mesh.triangleCount(), 30000u);
    GlbOptions opt;
    opt.baseColor.format = TextureFormat::Png;  // lossless, so any difference is geometry/UV
    const auto path = (dir / "head.glb").string();
    ASSERT_TRUE(writeGlb(path, head, opt).ok());
    auto back = readGlb(path);
    ASSERT_TRUE(back.ok()) << back.error().message;

    const auto b = core::bounds(head.mesh);
    const double scale = 480.0 / b.size().y();
    for (const auto& [name, R] :
         {std::pair{std::string("front"), core::View::frontRotation()},
          std::pair{std::string("profile"),
                    core::View::profileRotation(core::ProfileSide::Left)}}) {
        const auto view =
            core::View::orthographic(name, 400, 500, R, scale, b.centre().cast<double>(), 200, 250);
        const core::Image8 a = renderTextured(head.mesh, head.texture, view);
        const core::Image8 c = renderTextured(back->mesh, back->texture, view);
        if (std::getenv("HEADBOOTH_KEEP_TEST_FILES") != nullptr) {
            (void)core::writeImage((dir / (name + "_original.png")).string(), a);
            (void)core::writeImage((dir / (name + "_reimported.png")).string(), c);
        }
        std::size_t covered = 0, differing = 0;
        double sum = 0;
        for (std::size_t i = 0; i < a.data.size(); i += 3) {
            const bool on = a.data[i] + a.data[i + 1] + a.data[i + 2] > 0;
            covered += on;
            int d = 0;
            for (int k = 0; k < 3; ++k)
                d = std::max(d, std::abs(int(a.data[i + k]) - int(c.data[i + k])));
            sum += d;
            differing += d > 8;
        }
        ASSERT_GT(covered, 400u * 500u / 4) << name << ": the head should fill the frame";
        // Float round trip (mm → m → mm) may move a silhouette or texel edge by a hair.
        EXPECT_LT(static_cast<double>(differing) / covered, 0.002) << name;
        EXPECT_LT(sum / (a.data.size() / 3), 0.5) << name;
    }
}
