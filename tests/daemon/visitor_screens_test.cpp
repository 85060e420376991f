// End-to-end: a detection refusal reaches the booth visitor as its own sentence from the one
// visitor-text table (headbooth/visitor_text.h). headboothd runs with the test processor,
// which refuses the first runs with the codes the pipeline would report.
#include <gtest/gtest.h>

#include "booth_harness.h"
#include "headbooth/visitor_text.h"

namespace headbooth::booth::test {
namespace {

/// Frames the daemon dumped for `screen` (--dump-frames: "0007-error.png").
int dumpedFrames(const fs::path& dir, const std::string& screen) {
    int n = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
        const std::string stem = e.path().stem().string();
        n += e.path().extension() == ".png" && stem.size() > 5 && stem.substr(5) == screen;
    }
    return n;
}

// What the display thread last drew is in `status` (display.error_screen): the code and the
// two lines of text on the screen.
TEST(DaemonScreens, AmbiguousFaceAndNoHeadShowTheirOwnMessages) {
    Booth b("refusals");
    BoothSettings cfg = smallBooth(b);
    cfg.countdown = "0s";
    b.writeConfig(cfg);
    b.start({"HEADBOOTH_TEST_FAIL_CODES=AmbiguousFace,NoHead"}, {}, /*dumpFrames=*/true);
    ASSERT_TRUE(b.waitReady()) << b.log();
    int failed = 0;
    for (Errc code : {Errc::AmbiguousFace, Errc::NoHead}) {
        SCOPED_TRACE(errcName(code));
        // A press on the error screen starts the next capture, as a visitor retaking would.
        auto t = b.request("trigger");
        ASSERT_TRUE(t.value("accepted", false)) << t.dump();
        ++failed;
        nlohmann::json s;
        ASSERT_TRUE(b.waitFor(
            [&](const nlohmann::json& j) {
                return j["processing"].value("failed", 0) == failed && j.contains("display") &&
                       j["display"]["error_screen"].is_object() &&
                       j["display"]["error_screen"].value("code", "") == errcName(code);
            },
            30s, &s))
            << s.dump(2) << b.log();
        EXPECT_EQ(s["state"], "error");
        const nlohmann::json& screen = s["display"]["error_screen"];
        const auto text = visitorText(code);
        ASSERT_TRUE(text);
        EXPECT_EQ(screen.value("what", ""), text->what);
        EXPECT_EQ(screen.value("todo", ""), text->todo);
        EXPECT_NE(screen.value("what", ""), genericVisitorText().what);
        EXPECT_NE(s.value("last_error", "").find(errcName(code)), std::string::npos);
    }
    // The sentences themselves, so that a change of the table is a visible change here.
    EXPECT_EQ(visitorText(Errc::AmbiguousFace)->what, "We saw more than one face.");
    EXPECT_EQ(visitorText(Errc::NoHead)->what, "The side camera couldn't see your head.");
    EXPECT_GE(dumpedFrames(b.frames(), "error"), 1);
    EXPECT_EQ(b.stop(SIGTERM), 0);
}

}  // namespace
}  // namespace headbooth::booth::test
