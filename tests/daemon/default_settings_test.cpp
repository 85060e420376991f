// headboothd end to end in the settings a booth ships with: the default [rig] (settle_time
// 500 ms, flash_pulse 20 ms, 2 retries 500 ms apart, capture_timeout 5 s) and the default
// [display] (countdown 3 s, result 20 s, mode auto = 1280×720 on the headless surface, TSD
// shading, antialias auto, MSAA 4), with fixture cameras replaying a 972×544 synthetic person
// (`headbooth fixtures synth --size 972x544`: the profile camera's frame clock runs 2.1 ms behind
// the front one's, as recorded) and sim GPIO. The first press comes on the idle screen (live
// preview), every later one on the result screen while the turntable renders, so the flash is
// timed while the display thread draws.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "booth_harness.h"
#include "headbooth/booth/session_store.h"
#include "store_check.h"

namespace headbooth::booth::test {
namespace {

TEST(DaemonDefaults, EveryPressIsCapturedWithTheDefaultRigAndDisplay) {
    Booth b("defaults");
    int st = -1;
    const std::string synth = runCli(
        "fixtures synth --seed 1 --size 972x544 --out " + b.fixtureDir().string(), &st);
    ASSERT_EQ(st, 0) << synth;
    BoothSettings cfg;
    cfg.width = 972;
    cfg.height = 544;
    cfg.countdown.clear();
    cfg.resultTime.clear();
    cfg.defaultDisplay = true;
    b.writeConfig(cfg);
    b.start({}, {}, /*dumpFrames=*/true);
    ASSERT_TRUE(b.waitReady()) << b.log();

    const char* env = std::getenv("HEADBOOTH_DEFAULTS_PRESSES");
    const int presses = env ? std::max(1, std::atoi(env)) : 6;
    nlohmann::json s;
    for (int i = 0; i < presses; ++i) {
        SCOPED_TRACE("press " + std::to_string(i + 1));
        const std::string want = i == 0 ? "idle" : "result";
        ASSERT_TRUE(b.waitFor(
            [&](const auto& j) {
                return j["state"] == want || j["state"] == "error" ||
                       (want == "result" && j["state"] == "idle");
            },
            60s, &s))
            << s.dump() << b.log();
        const int done = Booth::capturesFinished(s);
        auto t = b.request("trigger");
        ASSERT_TRUE(t.value("accepted", false)) << t.dump() << s.dump();
        ASSERT_TRUE(b.waitCapturedAfter(done, 60s, &s)) << s.dump() << b.log();
    }
    const int ok = s["captures"].value("ok", 0), failed = s["captures"].value("failed", 0);

    // The flash attempts each stored capture took (capture.json "attempts").
    int firstTime = 0, attempts = 0;
    for (const SessionInfo& info : SessionStore(b.sessions()).scan()) {
        const int a = info.capture.value("attempts", 0);
        attempts += a;
        firstTime += a == 1;
    }
    const std::string log = b.log();
    std::printf(
        "[defaults] %d presses: %d captured (%d with the first flash, %d flash pulses in all), "
        "%d failed (%d NoFlash); %d processed; %llu display frames drawn\n",
        presses, ok, firstTime, attempts, failed, occurrences(log, "capture failed: NoFlash"),
        s["processing"].value("ok", 0),
        static_cast<unsigned long long>(s["display"].value("frames", 0ULL)));
    EXPECT_EQ(failed, 0) << s.value("last_error", "") << "\n" << log;
    EXPECT_EQ(ok, presses);
    EXPECT_EQ(firstTime, ok) << "a flash was missed and retried:\n" << log;

    // The result screen was drawn in the default mode and shading, not blank.
    ASSERT_TRUE(b.waitFor([](const auto& j) { return j["state"] == "result"; }, 30s, &s))
        << s.dump();
    EXPECT_TRUE(s["display"].value("has_model", false)) << s.dump();
    EXPECT_EQ(s["display"].value("last_error", ""), "") << s.dump();
    bool sawResult = false;
    for (int i = 0; i < 100 && !sawResult; ++i) {
        sawResult = dumpedScreens(b.frames()).count("result") > 0;
        if (!sawResult) std::this_thread::sleep_for(100ms);
    }
    ASSERT_TRUE(sawResult);
    for (const auto& e : fs::directory_iterator(b.frames())) {
        if (e.path().stem().string().find("-result") == std::string::npos ||
            e.path().filename().string()[0] == '.')
            continue;
        auto img = pipeline::core::readImage(e.path().string());
        ASSERT_TRUE(img) << img.error().message;
        EXPECT_EQ(img->width, 1280);
        EXPECT_EQ(img->height, 720);
        int lo = 255, hi = 0;
        for (auto v : img->data) lo = std::min<int>(lo, v), hi = std::max<int>(hi, v);
        EXPECT_GT(hi - lo, 60) << e.path();
    }
    int captured = 0, processed = 0;
    checkStore(b.sessions(), &captured, &processed);
    EXPECT_EQ(captured, ok);
    EXPECT_EQ(b.stop(SIGTERM), 0) << b.log();
}

}  // namespace
}  // namespace headbooth::booth::test
