// Booth screens: every screen draws its text (glyph pixels where the layout puts them), texts are
// configurable, the preview shows, progress fills the bar; the display thread takes messages
// without blocking and shows what it was told.
#include <chrono>
#include <cstdlib>

#include <gtest/gtest.h>

#include "headbooth/display/display_thread.h"
#include "render_fixture.h"
#include "test_scene.h"

using namespace headbooth;
using namespace headbooth::display;
using headbooth::pipeline::core::Image8;

namespace {

constexpr int kW = 640, kH = 360;

/// Pixels in rows [y0, y1) that are much brighter than the background (text is light on dark).
std::size_t brightPixels(const Image8& img, int y0, int y1, int x0 = 0, int x1 = -1) {
    if (x1 < 0) x1 = img.width;
    std::size_t n = 0;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) n += img.at(x, y, 0) > 150 && img.at(x, y, 1) > 110;
    return n;
}

class Screens : public ::testing::Test {
  protected:
    static void SetUpTestSuite() { gl_ = new test::Gl(test::makeGl(kW, kH)); }
    static void TearDownTestSuite() {
        delete gl_;
        gl_ = nullptr;
    }
    void SetUp() override { ASSERT_TRUE(gl_ && gl_->renderer); }
    Image8 draw(const Screen& s, double t = 0) {
        auto r = gl_->renderer->renderScreen(test::targetOf(*gl_->surface), s, t);
        EXPECT_TRUE(r.ok()) << r.error().message;
        auto img = *gl_->surface->readFrame();
        if (const char* dump = std::getenv("HEADBOOTH_DUMP_DIR")) {
            static int counter = 0;
            (void)pipeline::core::writeImage(std::string(dump) + "/screen_" +
                                                 std::to_string(counter++) + "_" +
                                                 toString(s.kind) + ".png",
                                             img);
        }
        return img;
    }
    static test::Gl* gl_;
};
test::Gl* Screens::gl_ = nullptr;

}  // namespace

TEST_F(Screens, IdleShowsTitleInstructionsAndPreview) {
    gl_->renderer->setPreview({});
    Screen s;
    const Image8 noPreview = draw(s);
    EXPECT_GT(brightPixels(noPreview, 0, kH / 8), 300u) << "title";
    EXPECT_GT(brightPixels(noPreview, kH - kH / 7, kH), 300u) << "instructions";
    Image8 cam(160, 120, 3);
    for (int y = 0; y < 120; ++y)
        for (int x = 0; x < 160; ++x) cam.at(x, y, 2) = 255;  // pure blue frame
    gl_->renderer->setPreview(cam);
    const Image8 withPreview = draw(s);
    const auto* c = &withPreview.at(kW / 2, kH / 2);
    EXPECT_GT(c[2], 200);
    EXPECT_LT(c[0], 40);
    gl_->renderer->setPreview({});
}

TEST_F(Screens, TextsAreConfigurable) {
    Screen s;
    const Image8 a = draw(s);
    ScreenTexts t;
    t.idleTitle = "Dein eigener 3D-Kopf — drück den Knopf!";
    gl_->renderer->setTexts(t);
    const Image8 b = draw(s);
    gl_->renderer->setTexts(ScreenTexts{});
    std::size_t changed = 0;
    for (int y = 0; y < kH / 8; ++y)
        for (int x = 0; x < kW; ++x) changed += a.at(x, y, 0) != b.at(x, y, 0);
    EXPECT_GT(changed, 200u);
}

TEST_F(Screens, CountdownShowsALargeNumber) {
    Screen s;
    s.kind = ScreenKind::Countdown;
    s.countdown = 3;
    const Image8 three = draw(s);
    EXPECT_GT(brightPixels(three, kH / 4, 3 * kH / 4, kW / 3, 2 * kW / 3), 3000u);
    s.countdown = 1;
    const Image8 one = draw(s);
    EXPECT_LT(brightPixels(one, kH / 4, 3 * kH / 4, kW / 3, 2 * kW / 3),
              brightPixels(three, kH / 4, 3 * kH / 4, kW / 3, 2 * kW / 3));
}

TEST_F(Screens, CapturingIsAWhiteFlash) {
    Screen s;
    s.kind = ScreenKind::Capturing;
    const Image8 img = draw(s);
    for (std::uint8_t v : img.data) ASSERT_EQ(v, 255);
}

TEST_F(Screens, ProcessingBarFollowsProgress) {
    Screen s;
    s.kind = ScreenKind::Processing;
    s.stage = "fit";
    auto filled = [&](const Image8& img) {
        const int y = int(0.6 * kH) + 5;
        int n = 0;
        for (int x = 0; x < kW; ++x) n += img.at(x, y, 0) > 200 && img.at(x, y, 2) < 120;
        return n;
    };
    s.progress = 0.25;
    const Image8 a = draw(s);
    s.progress = 0.75;
    const Image8 b = draw(s);
    EXPECT_NEAR(filled(a), 0.25 * 0.6 * kW, 4);
    EXPECT_NEAR(filled(b), 0.75 * 0.6 * kW, 4);
    EXPECT_GT(brightPixels(a, int(0.28 * kH), int(0.4 * kH)), 300u) << "title";
}

TEST_F(Screens, ErrorSaysWhatHappenedAndWhatToDo) {
    Screen s;
    s.kind = ScreenKind::Error;
    s.errorCode = Errc::NoFace;
    const Image8 known = draw(s);
    s.errorCode = Errc::GlError;  // operator-only: the generic text
    const Image8 generic = draw(s);
    EXPECT_GT(brightPixels(known, int(0.28 * kH), int(0.5 * kH)), 500u);
    std::size_t changed = 0;
    for (std::size_t i = 0; i < known.data.size(); ++i) changed += known.data[i] != generic.data[i];
    EXPECT_GT(changed, 1000u) << "the NoFace text differs from the generic one";
}

TEST_F(Screens, ResultShowsTheTurningHeadAndTheId) {
    ASSERT_TRUE(gl_->renderer->setModel(test::sphereModel(test::skinTexture(128))).ok());
    Screen s;
    s.kind = ScreenKind::Result;
    s.sessionId = "K7Q2";
    const Image8 img = draw(s, 0);
    // Head in the middle (skin colour), id text near the bottom.
    const auto* c = &img.at(kW / 2, kH / 2);
    EXPECT_GT(c[0], 120);
    EXPECT_GT(c[0], c[2]);
    EXPECT_GT(brightPixels(img, kH - kH / 6 - 10, kH - kH / 12), 200u);
    // The head turns below the title: no skin-coloured pixel in the title band (the title is
    // white, the background dark grey; layouts scale with height from 1280×720, band 105 px).
    const int titleBand = kH * 105 / 720;
    std::size_t skinInTitle = 0;
    for (int y = 0; y < titleBand; ++y)
        for (int x = 0; x < kW; ++x) skinInTitle += img.at(x, y, 0) > img.at(x, y, 2) + 40;
    EXPECT_EQ(skinInTitle, 0u) << "the turning head overlaps the title";
    s.sessionId.clear();
    const Image8 noId = draw(s, 0);
    EXPECT_LT(brightPixels(noId, kH - kH / 6 - 10, kH - kH / 12),
              brightPixels(img, kH - kH / 6 - 10, kH - kH / 12));
}

TEST(DisplayThread, TakesMessagesAndShowsThem) {
    DisplayOptions o;
    o.surfaceOptions.width = 320;
    o.surfaceOptions.height = 180;
    auto d = DisplayThread::start(o);
    ASSERT_TRUE(d.ok()) << d.error().message;
    DisplayThread& dt = **d;
    EXPECT_EQ(dt.width(), 320);
    Screen flash;
    flash.kind = ScreenKind::Capturing;
    const auto t0 = std::chrono::steady_clock::now();
    dt.showScreen(flash);
    for (int i = 0; i < 50; ++i) dt.previewFrame(Image8(640, 480, 3, 10));  // coalesced
    const auto posting = std::chrono::steady_clock::now() - t0;
    EXPECT_LT(std::chrono::duration<double>(posting).count(), 0.5) << "post() must not block";
    auto f = dt.captureFrame();
    ASSERT_EQ(f.wait_for(std::chrono::seconds(10)), std::future_status::ready);
    auto frame = f.get();
    ASSERT_TRUE(frame.ok());
    EXPECT_EQ(frame->at(160, 90, 0), 255);

    dt.showModel(
        std::make_shared<pipeline::core::HeadModel>(test::sphereModel(test::skinTexture(128))));
    Screen result;
    result.kind = ScreenKind::Result;
    result.sessionId = "AB12";
    dt.showScreen(result);
    auto g = dt.captureFrame();
    ASSERT_EQ(g.wait_for(std::chrono::seconds(10)), std::future_status::ready);
    auto shown = g.get();
    ASSERT_TRUE(shown.ok());
    EXPECT_GT(shown->at(160, 90, 0), 120) << "head in the middle";
    const auto st = dt.stats();
    EXPECT_EQ(st.screen, ScreenKind::Result);
    EXPECT_TRUE(st.hasModel);
    EXPECT_TRUE(st.lastError.empty()) << st.lastError;
}

TEST(DisplayThread, StartFailureIsReturned) {
    DisplayOptions o;
    o.surface = "nonexistent";
    auto d = DisplayThread::start(o);
    ASSERT_FALSE(d.ok());
    EXPECT_EQ(d.error().code, Errc::UnknownSurface);
}
