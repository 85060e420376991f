// The fit's overlap test compares the head where a head template can follow the photo
// silhouette. Below the chin the silhouette is the neck plus whatever hangs beside or covers it
// (long hair down to the shoulders, a collar, the shoulders of a shirt); between the eyes and
// the chin it also holds hair hanging beside the face: there the head must only stay inside the
// silhouette. On the real development set the whole-mask figure is 0.73–0.75 on fitted heads
// (024, 039), and that silhouette pulled the jaw's sides out onto the shoulders.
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

/// Fills the front mask's rows fromRow..toRow-1 out to `widen` × the face's width beyond the jaw
/// points on each side.
void fillBesideTheJaw(registration::Observations& obs, int fromRow, int toRow, double widen) {
    const double faceW = (obs.front[16] - obs.front[0]).norm();
    const int x0 = std::max(0, static_cast<int>(obs.front[0].x() - widen * faceW)),
              x1 = std::min(obs.frontMask.width - 1,
                            static_cast<int>(obs.front[16].x() + widen * faceW));
    for (int y = std::max(0, fromRow); y < std::min(obs.frontMask.height, toRow); ++y)
        for (int x = x0; x <= x1; ++x) obs.frontMask.at(x, y) = 255;
}

/// The front mask filled from `fromRow` down: long hair over the shoulders, or a shirt joined
/// to the neck.
void addBelowChin(registration::Observations& obs, int fromRow, double widen) {
    fillBesideTheJaw(obs, fromRow, obs.frontMask.height, widen);
}

/// Hair hanging beside the face: the front mask filled from the eye line down (the real
/// development set's long hair, 029, 037, 038: it falls from the temples past the cheeks to the
/// shoulders).
void addHairBesideTheFace(registration::Observations& obs, double widen) {
    const int eyeRow = static_cast<int>(std::lround(0.5 * (obs.front[36].y() + obs.front[45].y())));
    fillBesideTheJaw(obs, eyeRow, obs.frontMask.height, widen);
}

/// Fixture 1 fitted as it is and with its observations changed by `change`.
template <typename Change>
std::pair<headbooth::Result<fit::FitResult>, headbooth::Result<fit::FitResult>> fitBoth(
    Change&& change) {
    auto fx = loadFixture(1);
    const auto& tmpl = model::builtinTemplate();
    auto obs = fx.obs;
    change(obs);
    return {fit::fitHead(fx.obs, tmpl), fit::fitHead(obs, tmpl)};
}

}  // namespace

TEST(FitHeadRegion, SilhouetteBelowTheChinNeitherFailsNorShapesTheHead) {
    auto [clean, r] = fitBoth([](registration::Observations& obs) {
        const double faceH = (obs.front[8] - obs.front[27]).norm();
        addBelowChin(obs, static_cast<int>(std::lround(obs.front[8].y() + 0.15 * faceH)), 0.6);
    });
    ASSERT_TRUE(clean.ok()) << clean.error().message;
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
    // (a pull onto the added silhouette, 0.6 face widths outside the jaw, would move it by tens of
    // mm)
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

TEST(FitHeadRegion, LongHairBesideTheFaceDoesNotFailTheFit) {
    auto [clean, r] =
        fitBoth([](registration::Observations& obs) { addHairBesideTheFace(obs, 0.45); });
    ASSERT_TRUE(clean.ok()) << clean.error().message;
    ASSERT_TRUE(r.ok()) << r.error().message;
    const auto& a = clean->final();
    const auto& b = r->final();
    auto width = [](const headbooth::pipeline::core::Mesh& m) {
        float lo = 1e9f, hi = -1e9f;
        for (const auto& p : m.positions) lo = std::min(lo, p.x()), hi = std::max(hi, p.x());
        return hi - lo;
    };
    // Between the eye line and the nose's base the rim still follows the silhouette outwards
    // (there it is the ears and the hair over them): the hair widens the head there
    // (docs/fit.md).
    std::printf(
        "front above the chin %.4f -> %.4f, above the eyes %.4f -> %.4f, inside below "
        "them %.4f -> %.4f; head width %.1f -> %.1f mm\n",
        a.frontHeadIoU, b.frontHeadIoU, a.frontUpperIoU, b.frontUpperIoU, a.frontLowerInside,
        b.frontLowerInside, width(clean->mesh), width(r->mesh));
    // The whole overlap above the chin falls below 0.8 (the profile's bound); the
    // two parts of the test stay where they were.
    EXPECT_LT(b.frontHeadIoU, 0.8);
    EXPECT_GE(b.frontUpperIoU, 0.95);
    EXPECT_NEAR(b.frontUpperIoU, a.frontUpperIoU, 0.01);
    EXPECT_GE(b.frontLowerInside, 0.97);
    EXPECT_GE(b.frontFaceCovered, 0.97);
    // The rim follows the hair out between the eye line and the nose's base (docs/fit.md):
    // 30 mm here; more would be the contour step reaching further.
    EXPECT_LT(width(r->mesh) - width(clean->mesh), 35.f) << "mm";
}

TEST(FitHeadRegion, HeadOutsideTheFaceOutlineFails) {
    auto fx = loadFixture(1);
    auto obs = fx.obs;
    // Between the eyes and the chin the silhouette keeps only the middle half of the face: the
    // fitted head there lies mostly on the backdrop.
    const double faceW = (obs.front[16] - obs.front[0]).norm();
    const double mid = 0.5 * (obs.front[0].x() + obs.front[16].x());
    const int fromRow =
        static_cast<int>(std::lround(0.5 * (obs.front[36].y() + obs.front[45].y())));
    const int toRow = static_cast<int>(std::lround(obs.front[8].y()));
    for (int y = fromRow; y < toRow; ++y)
        for (int x = 0; x < obs.frontMask.width; ++x)
            if (std::abs(x - mid) > 0.2 * faceW) obs.frontMask.at(x, y) = 0;
    auto r = fit::fitHead(obs, model::builtinTemplate());
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::FitFailed);
    EXPECT_NE(r.error().message.find("reaches outside the front photograph"), std::string::npos)
        << r.error().message;
}

TEST(FitHeadRegion, FaceOutlineTheHeadDoesNotCoverFails) {
    // The jaw line (landmarks 0–16) twice as wide as the face, and the silhouette with it: between
    // the eyes and the chin the fitted head leaves face inside that line uncovered.
    auto fx = loadFixture(1);
    auto obs = fx.obs;
    const double mid = 0.5 * (obs.front[0].x() + obs.front[16].x());
    for (int i = 0; i <= 16; ++i) obs.front[i].x() = mid + 2.0 * (obs.front[i].x() - mid);
    addHairBesideTheFace(obs, 1.0);
    auto r = fit::fitHead(obs, model::builtinTemplate());
    ASSERT_FALSE(r.ok()) << "accepted, face covered " << r->final().frontFaceCovered;
    EXPECT_EQ(r.error().code, Errc::FitFailed);
    EXPECT_NE(r.error().message.find("face uncovered"), std::string::npos) << r.error().message;
}
