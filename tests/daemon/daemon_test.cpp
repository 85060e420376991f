// End-to-end tests of headboothd: the daemon binary runs with fixture cameras, sim GPIO and the
// headless display in a temp dir; tests drive it through the control socket (and the sim button)
// and check what it stored, showed and reported. Camera faults and systemd notifications:
// daemon_recovery_test.cpp; the control socket under abuse and the live preview:
// daemon_control_test.cpp.
#include <gtest/gtest.h>

#include <cstdio>
#include <set>

#include "booth_harness.h"
#include "headbooth/booth/session_store.h"
#include "headbooth/pipeline/export/gltf.h"
#include "store_check.h"
#include "test_processor.h"
#include "headbooth_test/paths.h"

namespace headbooth::booth::test {
namespace {

namespace core = pipeline::core;

// End to end: the real headboothd (bin/headboothd, the real pipeline) with fixture cameras
// replaying a synthetic person (headbooth fixtures synth), sim GPIO and the headless display.
TEST(Daemon, EndToEndButtonToResult) {
    Booth b("e2e");
    int st = -1;
    const std::string synth =
        runCli("fixtures synth --seed 1 --out " + b.fixtureDir().string(), &st);
    ASSERT_EQ(st, 0) << synth;
    b.useRealDaemon();
    BoothSettings cfg;
    cfg.width = 1600;  // the synthetic fixture's size
    cfg.height = 1200;
    cfg.extra = "[pipeline.texture]\nsize = 512\n";  // as test_process: seconds, not minutes
    b.writeConfig(cfg);
    b.start({}, {}, /*dumpFrames=*/true);
    ASSERT_TRUE(b.waitReady()) << b.log();
    EXPECT_EQ(b.status()["state"], "idle");
    // The models load on the processing worker at start-up; a visitor on a quiet booth comes
    // after that (on this loaded 2-core machine the load would starve the capture).
    nlohmann::json s;
    ASSERT_TRUE(
        b.waitFor([](const auto& j) { return j["processor"]["state"] != "loading"; }, 120s, &s))
        << s.dump();
    ASSERT_EQ(s["processor"]["state"], "ready") << s.dump() << b.log();
    const std::string pipelineVersion = b.status().value("pipeline_version", "");
    EXPECT_FALSE(pipelineVersion.empty());
    EXPECT_NE(pipelineVersion, kTestPipelineVersion);

    // The sim button, through the debouncer, as a visitor would.
    auto pressed = b.request("press");
    ASSERT_TRUE(pressed.value("ok", false)) << pressed.dump();
    ASSERT_TRUE(b.waitFor(
        [](const auto& j) {
            return j["processing"].value("ok", 0) + j["processing"].value("failed", 0) == 1 ||
                   j["captures"].value("failed", 0) > 0;
        },
        240s, &s))
        << s.dump() << b.log();
    ASSERT_EQ(s["captures"].value("failed", 0), 0) << s.dump() << b.log();
    ASSERT_EQ(s["processing"].value("ok", 0), 1) << s.dump() << b.log();
    ASSERT_TRUE(b.waitFor([](const auto& j) { return j["state"] == "idle"; }, 30s, &s)) << s.dump();
    EXPECT_GE(s["screens"].value("countdown", 0), 1);
    EXPECT_GE(s["screens"].value("result", 0), 1);
    EXPECT_EQ(s["captures"].value("ok", 0), 1);
    // The result model reached the display (a failed readGlb or upload is in the log). The
    // display's figures are those of its last drawn frame, which on a loaded machine can lag
    // behind the daemon's state: wait for it rather than sample once.
    EXPECT_TRUE(b.waitFor(
        [](const auto& j) {
            return j.contains("display") && j["display"].value("has_model", false);
        },
        30s, &s))
        << s.dump() << b.log();

    // The frames the headless surface drew for each screen.
    std::set<std::string> shown;
    for (int i = 0; i < 100; ++i) {  // the dump worker writes shortly after the draw
        shown = dumpedScreens(b.frames());
        if (shown.count("countdown") && shown.count("result") && shown.count("idle")) break;
        std::this_thread::sleep_for(100ms);
    }
    EXPECT_TRUE(shown.count("countdown"));
    EXPECT_TRUE(shown.count("capturing"));
    EXPECT_TRUE(shown.count("processing"));
    EXPECT_TRUE(shown.count("result"));
    for (const auto& e : fs::directory_iterator(b.frames())) {
        if (e.path().stem().string().find("result") == std::string::npos) continue;
        auto img = core::readImage(e.path().string());
        ASSERT_TRUE(img) << img.error().message;
        EXPECT_EQ(img->width, 320);
        // Not a blank frame: the head and the texts differ from the background.
        int lo = 255, hi = 0;
        for (auto v : img->data) lo = std::min<int>(lo, v), hi = std::max<int>(hi, v);
        EXPECT_GT(hi - lo, 60);
    }

    int captured = 0, processed = 0;
    checkStore(b.sessions(), &captured, &processed, pipelineVersion);
    EXPECT_EQ(captured, 1);
    EXPECT_EQ(processed, 1);
    const std::string last = s.value("last_session", "");
    const fs::path session = b.sessions() / last;
    EXPECT_TRUE(fs::exists(session / "capture.json")) << last;
    for (const char* f : {"head.glb", "texture.png", "report.json"})
        EXPECT_TRUE(fs::exists(session / "output" / f)) << f;
    std::ifstream rin(session / "output" / "report.json");
    const auto report = nlohmann::json::parse(rin, nullptr, false);
    ASSERT_TRUE(report.is_object());
    EXPECT_TRUE(report["error"].is_null()) << report.dump(2);
    EXPECT_EQ(report.value("session_id", ""), last);
    EXPECT_EQ(report.value("pipeline_version", ""), pipelineVersion);

    // The operator CLI against the same socket.
    const std::string out = runCli("status --socket " + b.socket().string(), &st);
    EXPECT_EQ(st, 0) << out;
    EXPECT_NE(out.find("state:        idle"), std::string::npos) << out;
    const std::string trig = runCli("trigger --socket " + b.socket().string(), &st);
    EXPECT_EQ(st, 0) << trig;
    EXPECT_NE(trig.find("triggered"), std::string::npos) << trig;
    ASSERT_TRUE(b.waitFor([](const auto& j) { return j["captures"].value("ok", 0) == 2; }, 60s, &s))
        << s.dump();

    // SIGTERM during the second processing: abandoned cleanly, left "captured" for batch.
    EXPECT_EQ(b.stop(SIGTERM), 0) << b.log();
    checkStore(b.sessions(), &captured, &processed, pipelineVersion);
    EXPECT_EQ(captured, 2);
    const std::string none = runCli("status --socket " + b.socket().string(), &st);
    EXPECT_EQ(st, 1) << none;
    EXPECT_NE(none.find("NoDaemon"), std::string::npos) << none;
}

TEST(Daemon, KillNineDuringCaptureAndProcessingLosesNothing) {
    Booth b("crash");
    b.fixtures(640, 480);
    BoothSettings cfg;
    cfg.countdown = "0s";
    b.writeConfig(cfg);
    std::mt19937 rng(7);
    const int runs = 20;
    int killedProcessing = 0, killedCapturing = 0;
    for (int run = 0; run < runs; ++run) {
        SCOPED_TRACE("run " + std::to_string(run));
        b.start({"HEADBOOTH_TEST_PROCESS_MS=600"});
        ASSERT_TRUE(b.waitReady()) << b.log();
        auto t = b.request("trigger");
        ASSERT_TRUE(t.value("accepted", false)) << t.dump();
        // Capture ≈ 0.5–0.9 s (the 500 ms settle counts from the cameras' start), processing
        // ≥ 0.6 s: kill anywhere in the first 1.6 s.
        std::this_thread::sleep_for(std::chrono::milliseconds(rng() % 1600));
        const std::string state = b.status().value("state", "");
        killedProcessing += state == "processing";
        killedCapturing += state == "capturing";
        EXPECT_EQ(b.stop(SIGKILL), 128 + SIGKILL);
        checkStore(b.sessions());
        if (HasFatalFailure()) return;
    }
    // A final clean start finds everything in order.
    b.start();
    ASSERT_TRUE(b.waitReady()) << b.log();
    int captured = 0, processed = 0;
    checkStore(b.sessions(), &captured, &processed);
    EXPECT_EQ(b.stop(SIGTERM), 0);
    std::printf(
        "[crash] %d kill -9 runs: %d while capturing, %d while processing; %d sessions "
        "stored, %d processed\n",
        runs, killedCapturing, killedProcessing, captured, processed);
    EXPECT_GT(killedCapturing + killedProcessing, 0);
    EXPECT_GT(captured, 0);
}

TEST(Daemon, DiskFullGoesOutOfOrderAndKeepsSessions) {
    Booth b("diskfull");
    b.fixtures(320, 240);
    BoothSettings cfg;
    cfg.width = 320;
    cfg.height = 240;
    cfg.countdown = "0s";
    b.writeConfig(cfg);
    // Processing fails: the session stays unprocessed, which retention must never delete.
    b.start({"HEADBOOTH_TEST_FAIL_EVERY=1"});
    ASSERT_TRUE(b.waitReady()) << b.log();
    b.request("trigger");
    nlohmann::json s;
    ASSERT_TRUE(
        b.waitFor([](const auto& j) { return j["processing"].value("failed", 0) == 1; }, 30s, &s))
        << s.dump();
    // More free space demanded than any disk has: out of order, nothing deleted.
    cfg.minFree = "1000000TiB";
    b.writeConfig(cfg);
    EXPECT_TRUE(b.request("reload").value("ok", false));
    ASSERT_TRUE(b.waitFor([](const auto& j) { return j["state"] == "out-of-order"; }, 10s, &s))
        << s.dump();
    EXPECT_TRUE(s["disk"].value("full", false));
    auto t = b.request("trigger");
    EXPECT_FALSE(t.value("accepted", true)) << t.dump();
    int captured = 0, processed = 0;
    checkStore(b.sessions(), &captured, &processed);
    EXPECT_EQ(captured, 1);
    EXPECT_EQ(processed, 0);
    cfg.minFree = "1MiB";
    b.writeConfig(cfg);
    EXPECT_TRUE(b.request("reload").value("ok", false));
    ASSERT_TRUE(b.waitFor([](const auto& j) { return j["state"] == "idle"; }, 10s, &s)) << s.dump();
    EXPECT_EQ(b.stop(SIGTERM), 0);
}

}  // namespace
}  // namespace headbooth::booth::test
