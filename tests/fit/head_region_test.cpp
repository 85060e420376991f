// The fit's overlap test compares the head above the chin line: below the chin the photo
// silhouette is the neck plus whatever hangs beside or covers it (long hair down to the
// shoulders, a collar, the shoulders of a shirt), which no head template reaches. On the real
// development set the whole-mask figure is 0.73–0.75 on fitted heads (024, 039), and that
// silhouette pulled the jaw's sides out onto the shoulders.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "fixture_loader.h"
#include "headbooth/pipeline/fit/fit.h"
#include "headbooth/pipeline/model/head_template.h"

using namespace headbooth::pipeline;
using headbooth::Errc;
using headbooth::testing::loadFixture;

namespace {

/// Fills the front mask from `fromRow` down, `widen` × the face's width beyond the jaw points
/// on each side: long hair over the shoulders, or a shirt joined to the neck.
void addBelowChin(registration::Observations& obs, int fromRow, double widen) {
    const double faceW = (obs.front[16] - obs.front[0]).norm();
    const int x0 = std::max(0, static_cast<int>(obs.front[0].x() - widen * faceW)),
              x1 = std::min(obs.frontMask.width - 1,
                            static_cast<int>(obs.front[16].x() + widen * faceW));
    for (int y = std::max(0, fromRow); y < obs.frontMask.height; ++y)
        for (int x = x0; x <= x1; ++x) obs.frontMask.at(x, y) = 255;
}

}  // namespace

TEST(FitHeadRegion, SilhouetteBelowTheChinNeitherFailsNorShapesTheHead) {
    auto fx = loadFixture(1);
    const auto& tmpl = model::builtinTemplate();
    auto clean = fit::fitHead(fx.obs, tmpl);
    ASSERT_TRUE(clean.ok()) << clean.error().message;
    auto obs = fx.obs;
    const double faceH = (fx.obs.front[8] - fx.obs.front[27]).norm();
    addBelowChin(obs, static_cast<int>(std::lround(fx.obs.front[8].y() + 0.15 * faceH)), 0.6);
    auto r = fit::fitHead(obs, tmpl);
    ASSERT_TRUE(r.ok()) << r.error().message;
    const auto& a = clean->final();
    const auto& b = r->final();
    std::printf("whole-mask IoU front %.4f -> %.4f, above the chin %.4f -> %.4f\n", a.frontIoU,
                b.frontIoU, a.frontHeadIoU, b.frontHeadIoU);
    // The added silhouette is far outside the head: the whole-mask figure would refuse the fit.
    EXPECT_LT(b.frontIoU, 0.8);
    EXPECT_GE(b.frontHeadIoU, 0.97);
    EXPECT_NEAR(b.frontHeadIoU, a.frontHeadIoU, 0.002);
    // Below the chin the rim only moves inwards: the neck and jaw are not pulled onto it.
    double maxMove = 0;
    for (std::size_t i = 0; i < r->mesh.positions.size(); ++i)
        maxMove = std::max(
            maxMove, static_cast<double>((r->mesh.positions[i] - clean->mesh.positions[i]).norm()));
    // (a pull onto the added silhouette, 0.6 face widths outside the jaw, would move it by tens of mm)
    EXPECT_LT(maxMove, 1.0) << "mm";
}

TEST(FitHeadRegion, HeadThatMissesTheFrontSilhouetteStillFails) {
    auto fx = loadFixture(1);
    auto obs = fx.obs;
    // The front silhouette keeps only a block below the chin: the head above it is not there.
    for (auto& v : obs.frontMask.data) v = 0;
    const double faceH = (fx.obs.front[8] - fx.obs.front[27]).norm();
    addBelowChin(obs, static_cast<int>(std::lround(fx.obs.front[8].y() + 0.15 * faceH)), 0.6);
    auto r = fit::fitHead(obs, model::builtinTemplate());
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::FitFailed);
    EXPECT_NE(r.error().message.find("front"), std::string::npos) << r.error().message;
}
