// Fixture camera replay and the CaptureRig with fixture cameras + sim GPIO.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "headbooth/capture/camera_factory.h"
#include "headbooth/capture/clock.h"
#include "headbooth/capture/rig.h"
#include "headbooth/capture/sim_gpio.h"
#include "sequence_fixture.h"

namespace headbooth::capture {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

TEST(Sequence, ReadsTheManifest) {
    const auto root = test::tempDir("seq");
    const std::string dir = test::writeSequence(root, "front");
    auto m = readSequence(dir);
    ASSERT_TRUE(m.ok()) << m.error().message;
    EXPECT_EQ(m->camera, "front");
    EXPECT_EQ(m->frames.size(), 6u);
    EXPECT_EQ(m->flashIndex, 4);
    EXPECT_EQ(m->frames[2].timestampUs, 66666);
    EXPECT_EQ(m->frames[2].exposureUs, 8000);
    fs::remove_all(root);
}

TEST(Sequence, BadManifestsNameTheFileAndKey) {
    const auto root = test::tempDir("seqbad");
    const std::string dir = test::writeSequence(root, "front");
    std::ofstream(fs::path(dir) / "manifest.json")
        << R"({"format": "headbooth-sequence/2", "frames": []})";
    auto a = readSequence(dir);
    ASSERT_FALSE(a.ok());
    EXPECT_NE(a.error().message.find("manifest.json"), std::string::npos);
    EXPECT_NE(a.error().message.find("'format'"), std::string::npos) << a.error().message;
    std::ofstream(fs::path(dir) / "manifest.json")
        << R"({"format": "headbooth-sequence/1", "frames": [{"file": "frames/999.png"}]})";
    auto b = readSequence(dir);
    ASSERT_FALSE(b.ok());
    EXPECT_NE(b.error().message.find("frames[0].file"), std::string::npos) << b.error().message;
    std::ofstream(fs::path(dir) / "manifest.json") << "{not json";
    EXPECT_FALSE(readSequence(dir).ok());
    auto c = readSequence((root / "absent").string());
    ASSERT_FALSE(c.ok());
    EXPECT_TRUE((c.error().code == Errc::NoDevice));
    fs::remove_all(root);
}

TEST(FixtureCamera, ReplaysAtTheRecordedTimestamps) {
    const auto root = test::tempDir("replay");
    FixtureOptions o;
    o.path = test::writeSequence(root, "front");
    FixtureCamera cam(o);  // no timeline: plain replay, in manifest order
    ASSERT_TRUE(cam.start().ok());
    std::vector<Frame> got;
    for (int i = 0; i < 7; ++i) {
        auto f = cam.grab(500ms, GrabMode::Next);
        ASSERT_TRUE(f.ok()) << f.error().message;
        got.push_back(std::move(*f));
    }
    for (int i = 0; i < 7; ++i) {
        char want[16];
        std::snprintf(want, sizeof want, "%03d.png", i % 6);
        EXPECT_EQ(fs::path(got[i].source).filename(), want);
        if (i > 0) {
            // Looping after the last frame adds one interval.
            EXPECT_EQ(got[i].timestampUs - got[i - 1].timestampUs, 33333);
        }
    }
    auto rgb = frameToRgb(got[4]);
    ASSERT_TRUE(rgb.ok());
    EXPECT_NEAR(meanLuma(*rgb), 200, 0.5);
    EXPECT_NE(got[6].source.find("000.png"), std::string::npos);
    fs::remove_all(root);
}

TEST(FixtureCamera, DirectoryOfImagesAtAConfiguredRate) {
    const auto root = test::tempDir("imgdir");
    for (int i = 0; i < 3; ++i)
        ASSERT_TRUE(
            pipeline::core::writeImage((root / ("img" + std::to_string(i) + ".png")).string(),
                                       pipeline::core::Image8(32, 24, 3, 10 * i))
                .ok());
    FixtureOptions o;
    o.path = root.string();
    o.fps = 50;
    FixtureCamera cam(o);
    ASSERT_TRUE(cam.start().ok());
    auto a = cam.grab(500ms, GrabMode::Next);
    auto b = cam.grab(500ms, GrabMode::Next);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ(b->timestampUs - a->timestampUs, 20000);
    EXPECT_NE(b->source.find("img1.png"), std::string::npos);
    EXPECT_EQ(cam.info().width, 32);
    fs::remove_all(root);
}

TEST(FixtureCamera, InjectedFaults) {
    const auto root = test::tempDir("faults");
    FixtureOptions o;
    o.path = test::writeSequence(root, "front");
    o.corruptFrames = {1};
    o.disconnectAfterFrames = 3;
    FixtureCamera cam(o);
    ASSERT_TRUE(cam.start().ok());
    std::vector<std::string> sources;
    for (int i = 0; i < 3; ++i) {
        auto f = cam.grab(500ms, GrabMode::Next);
        ASSERT_TRUE(f.ok()) << f.error().message;
        sources.push_back(fs::path(f->source).filename().string());
    }
    EXPECT_EQ(sources, (std::vector<std::string>{"000.png", "002.png", "003.png"}));  // 001 corrupt
    EXPECT_EQ(cam.corruptFrames(), 1u);
    auto d = cam.grab(500ms);
    ASSERT_FALSE(d.ok());
    EXPECT_TRUE((d.error().code == Errc::Disconnected));
    cam.close();  // the device "comes back" on reopen
    ASSERT_TRUE(cam.start().ok());
    EXPECT_TRUE(cam.grab(500ms).ok());

    FixtureOptions s = o;
    s.corruptFrames.clear();
    s.disconnectAfterFrames = -1;
    s.stallAfterFrames = 1;
    FixtureCamera stall(s);
    ASSERT_TRUE(stall.start().ok());
    ASSERT_TRUE(stall.grab(500ms).ok());
    const auto t0 = monotonicUs();
    auto t = stall.grab(120ms);
    ASSERT_FALSE(t.ok());
    EXPECT_TRUE((t.error().code == Errc::Timeout));
    EXPECT_GE(monotonicUs() - t0, 110'000);
    fs::remove_all(root);
}

// ---- rig ---------------------------------------------------------------------------------

/// A sim flash output of `width` recording on `timeline`.
std::unique_ptr<FlashOutput> simFlash(const std::shared_ptr<FlashTimeline>& timeline,
                                      std::chrono::microseconds width) {
    GpioOptions g;
    g.backend = "sim";
    g.flash = LineSpec{};
    g.flashWidth = width;
    auto gpio = openGpio(g, timeline);
    EXPECT_TRUE(gpio.ok());
    return gpio.ok() ? std::move(gpio->flash) : nullptr;
}

struct Booth {
    std::shared_ptr<FlashTimeline> timeline = std::make_shared<FlashTimeline>();
    std::shared_ptr<SimGpio> sim;
    std::unique_ptr<CaptureRig> rig;
};

Booth makeBooth(const fs::path& root,
                std::function<void(const std::string&, FixtureOptions&)> tweak = {},
                RigOptions ro = {}) {
    Booth b;
    GpioOptions g;
    g.backend = "sim";
    g.flash = LineSpec{"gpiochip0", 27, "", false};
    g.flashWidth = 60ms;  // longer than interval + exposure: one exposure always fits inside
    auto gpio = openGpio(g, b.timeline);
    EXPECT_TRUE(gpio.ok());
    b.sim = gpio->sim;
    std::vector<RigCamera> cams;
    for (const std::string role : {"front", "profile"}) {
        CameraOptions co;
        co.role = role;
        co.backend = "fixture";
        co.fixture.path = (root / "sequence" / role).string();
        if (tweak) tweak(role, co.fixture);
        auto cam = makeCamera(co, b.timeline);
        EXPECT_TRUE(cam.ok());
        cams.push_back({role, std::move(*cam)});
    }
    ro.settle = 100ms;
    auto rig = CaptureRig::create(std::move(cams), std::move(gpio->flash), ro);
    EXPECT_TRUE(rig.ok()) << rig.error().message;
    b.rig = std::move(*rig);
    return b;
}

TEST(CaptureRig, SelectsExactlyTheFlashFramesOfBothCameras) {
    const auto root = test::tempDir("rig");
    test::writeSequence(root, "front");
    test::writeSequence(root, "profile");
    Booth b = makeBooth(root);
    auto pair = b.rig->capture();
    ASSERT_TRUE(pair.ok()) << pair.error().message;
    const auto pulses = b.sim->flashPulses();
    ASSERT_EQ(pulses.size(), 1u);
    EXPECT_EQ(pair->attempts, 1);
    for (const CapturedView* v : {&pair->front, &pair->profile}) {
        SCOPED_TRACE(v->meta.role);
        EXPECT_EQ(fs::path(v->meta.source).filename(), "004.png");  // the manifest's flash frame
        EXPECT_EQ(fs::path(v->meta.source).parent_path().parent_path().filename(), v->meta.role);
        EXPECT_NEAR(v->meta.flashLuma, 200, 0.5);
        EXPECT_LT(v->meta.ambientLuma, 60);
        EXPECT_GT(v->meta.brightnessJump, 140);
        // Exposure inside the flash pulse, ambient before it.
        EXPECT_GE(v->meta.timestampUs, pair->flash.startUs);
        EXPECT_LE(v->meta.timestampUs + v->meta.exposureUs, pair->flash.endUs);
        EXPECT_LT(v->meta.ambientTimestampUs, pair->flash.startUs);
        EXPECT_EQ(v->meta.backend, "fixture");
        EXPECT_EQ(v->meta.width, 64);
        EXPECT_EQ(v->image.width, 64);
        EXPECT_NEAR(pipeline::core::Image8(v->ambient).data[0], 40, 10);
        ASSERT_TRUE(v->meta.controls.autoExposure.has_value());
        EXPECT_FALSE(*v->meta.controls.autoExposure);  // locked for the flash
    }
    EXPECT_FALSE(pair->profileAlt.has_value());
    // The sim saw one pulse of the configured width.
    EXPECT_EQ(pulses[0].endUs - pulses[0].startUs >= 60000, true);

    // Written as a session-style directory.
    const fs::path out = root / "session";
    ASSERT_TRUE(writeCapture(out.string(), *pair).ok());
    for (const char* f :
         {"front.png", "profile.png", "front_ambient.png", "profile_ambient.png", "capture.json"})
        EXPECT_TRUE(fs::exists(out / f)) << f;
    std::ifstream in(out / "capture.json");
    auto j = nlohmann::json::parse(in);
    EXPECT_EQ(j["format"], "headbooth-capture/1");
    EXPECT_EQ(j["views"]["profile"]["image"], "profile.png");
    EXPECT_GT(j["views"]["front"]["brightness_jump"].get<double>(), 140);
    auto img = pipeline::core::readImage((out / "front.png").string());
    ASSERT_TRUE(img.ok());
    EXPECT_EQ(img->at(10, 10, 0), 200);

    // A second capture works too (auto modes unlocked in between).
    auto again = b.rig->capture();
    ASSERT_TRUE(again.ok()) << again.error().message;
    EXPECT_EQ(fs::path(again->profile.meta.source).filename(), "004.png");
    fs::remove_all(root);
}

TEST(CaptureRig, MissingFlashFrameRetriesThenNamesTheCamera) {
    const auto root = test::tempDir("noflash");
    test::writeSequence(root, "front");
    test::writeSequence(root, "profile");
    Booth b = makeBooth(root, [](const std::string& role, FixtureOptions& o) {
        if (role == "profile") o.dropFlashFrame = true;
    });
    auto pair = b.rig->capture();
    ASSERT_FALSE(pair.ok());
    EXPECT_TRUE((pair.error().code == Errc::NoFlash)) << pair.error().code;
    EXPECT_NE(pair.error().message.find("camera 'profile'"), std::string::npos)
        << pair.error().message;
    EXPECT_EQ(pair.error().message.find("camera 'front'"), std::string::npos)
        << pair.error().message;
    EXPECT_NE(pair.error().message.find("brightness jump"), std::string::npos);
    EXPECT_EQ(b.sim->flashPulses().size(), 2u);  // first try + one retry
    fs::remove_all(root);
}

TEST(CaptureRig, StalledCameraTimesOutWithinTheConfiguredTime) {
    const auto root = test::tempDir("stall");
    test::writeSequence(root, "front");
    test::writeSequence(root, "profile");
    RigOptions ro;
    ro.frameTimeout = 300ms;
    ro.captureTimeout = 800ms;
    Booth b = makeBooth(
        root,
        [](const std::string& role, FixtureOptions& o) {
            if (role == "front") o.stallAfterFrames = 2;
        },
        ro);
    const auto t0 = monotonicUs();
    auto pair = b.rig->capture();
    const auto elapsedMs = (monotonicUs() - t0) / 1000;
    ASSERT_FALSE(pair.ok());
    EXPECT_TRUE((pair.error().code == Errc::Timeout))
        << pair.error().code << " " << pair.error().message;
    EXPECT_NE(pair.error().message.find("camera 'front'"), std::string::npos)
        << pair.error().message;
    EXPECT_LE(elapsedMs, 800 + 150);
    fs::remove_all(root);
}

TEST(CaptureRig, ThirdCameraAndValidation) {
    const auto root = test::tempDir("alt");
    test::writeSequence(root, "front");
    test::writeSequence(root, "profile");
    test::writeSequence(root, "profile_alt");
    auto timeline = std::make_shared<FlashTimeline>();
    std::vector<RigCamera> cams;
    for (const std::string role : {"front", "profile", "profile_alt"}) {
        FixtureOptions fo;
        fo.path = (root / "sequence" / role).string();
        cams.push_back({role, std::make_unique<FixtureCamera>(fo, timeline)});
    }
    RigOptions ro;
    ro.settle = 50ms;
    auto rig = CaptureRig::create(std::move(cams), simFlash(timeline, 60ms), ro);
    ASSERT_TRUE(rig.ok());
    auto pair = (*rig)->capture();
    ASSERT_TRUE(pair.ok()) << pair.error().message;
    ASSERT_TRUE(pair->profileAlt.has_value());
    EXPECT_EQ(fs::path(pair->profileAlt->meta.source).filename(), "004.png");

    std::vector<RigCamera> one;
    FixtureOptions fo;
    fo.path = (root / "sequence" / "front").string();
    one.push_back({"front", std::make_unique<FixtureCamera>(fo)});
    auto bad = CaptureRig::create(std::move(one), nullptr);
    ASSERT_FALSE(bad.ok());
    EXPECT_TRUE((bad.error().code == Errc::BadInput));
    fs::remove_all(root);
}

TEST(CameraFactory, PicksBackendsByName) {
    CameraOptions o;
    o.role = "front";
    o.backend = "v4l2";
    EXPECT_TRUE(makeCamera(o).ok());
    o.backend = "fixture";
    EXPECT_TRUE(makeCamera(o).ok());
    o.backend = "gphoto";
    auto r = makeCamera(o);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("gphoto"), std::string::npos);
}

}  // namespace
}  // namespace headbooth::capture

namespace headbooth::capture {
namespace {
TEST(FlashWindow, LitMeansOneIntervalContainsTheOther) {
    const FlashPulse led{1000, 101000};  // 100 ms LED pulse
    EXPECT_TRUE(litByPulse(5000, 8000, led));
    EXPECT_FALSE(litByPulse(500, 8000, led));      // started before the light
    EXPECT_FALSE(litByPulse(95000, 8000, led));    // still exposing when it went off
    const FlashPulse xenon{10000, 11000};          // 1 ms pulse
    EXPECT_TRUE(litByPulse(5000, 8000, xenon));    // whole pulse inside the exposure
    EXPECT_FALSE(litByPulse(10500, 8000, xenon));  // half the pulse
}
}  // namespace
}  // namespace headbooth::capture

namespace headbooth::capture {
namespace {
using namespace std::chrono_literals;
namespace fs = std::filesystem;

TEST(FixtureCamera, FixtureRootAndCorruptEvery) {
    const auto root = test::tempDir("root");
    test::writeSequence(root, "profile");
    FixtureOptions o;
    o.path = root.string();  // the fixture root, as config gives it
    o.camera = "profile";
    o.corruptEvery = 2;
    FixtureCamera cam(o);
    ASSERT_TRUE(cam.start().ok());
    EXPECT_EQ(fs::path(cam.info().device), root / "sequence" / "profile");
    std::vector<std::string> got;
    for (int i = 0; i < 3; ++i) {
        auto f = cam.grab(500ms, GrabMode::Next);
        ASSERT_TRUE(f.ok()) << f.error().message;
        got.push_back(fs::path(f->source).filename().string());
    }
    EXPECT_EQ(got, (std::vector<std::string>{"000.png", "002.png", "004.png"}));
    EXPECT_EQ(cam.corruptFrames(), 2u);
    fs::remove_all(root);
}

TEST(CaptureRig, RelativeBrightnessThreshold) {
    const auto root = test::tempDir("relative");
    test::writeSequence(root, "front");
    test::writeSequence(root, "profile");
    RigOptions ro;
    ro.minRelativeJump = 10.0;  // +1000 %: the fixture's flash (≈ 200 over ≈ 45) is not enough
    ro.retries = 0;
    Booth b = makeBooth(root, {}, ro);
    auto pair = b.rig->capture();
    ASSERT_FALSE(pair.ok());
    EXPECT_TRUE((pair.error().code == Errc::NoFlash));
    EXPECT_NE(pair.error().message.find("% over ambient"), std::string::npos)
        << pair.error().message;
    EXPECT_EQ(b.sim->flashPulses().size(), 1u);  // no retry asked
    fs::remove_all(root);
}
}  // namespace
}  // namespace headbooth::capture

#include "headbooth/capture/from_config.h"

namespace headbooth::capture {
namespace {
using namespace std::chrono_literals;
namespace fs = std::filesystem;

TEST(FromConfig, BuildsAFixtureBoothFromToml) {
    const auto root = test::tempDir("config");
    test::writeSequence(root, "front");
    test::writeSequence(root, "profile");
    const std::string toml = R"(
[cameras.front]
backend = "fixture"
[cameras.front.fixture]
directory = ")" + root.string() +
                             R"("
[cameras.profile]
backend = "fixture"
[cameras.profile.fixture]
directory = ")" + root.string() +
                             R"("
[gpio]
backend = "sim"
[rig]
settle_time = "100ms"
flash_pulse = "60ms"
)";
    auto loaded = config::loadString(toml, "test.toml");
    auto setup = buildCapture(loaded.config);
    ASSERT_TRUE(setup.ok()) << setup.error().message;
    ASSERT_TRUE(setup->button);
    ASSERT_TRUE(setup->led);
    EXPECT_EQ(setup->rig->flash().width(), 60ms);
    EXPECT_EQ(setup->rig->options().settle, 100ms);
    EXPECT_DOUBLE_EQ(setup->rig->options().minRelativeJump, 0.2);
    auto pair = setup->rig->capture();
    ASSERT_TRUE(pair.ok()) << pair.error().message;
    EXPECT_EQ(fs::path(pair->front.meta.source).filename(), "004.png");
    EXPECT_EQ(fs::path(pair->profile.meta.device), root / "sequence" / "profile");

    const auto opts = cameraOptionsFromConfig(loaded.config.cameras.front, "front");
    EXPECT_EQ(opts.fixture.stallAfterFrames, -1);  // config 0 = never
    fs::remove_all(root);
}
}  // namespace
}  // namespace headbooth::capture

namespace headbooth::capture {
namespace {
TEST(PlanFlash, CentresOneExposureAndLightsAllCameras) {
    // Two 30 fps cameras, 8 ms exposures, 2.1 ms apart; a 20 ms pulse covers both.
    const std::vector<FrameClock> clocks{{0, 33333, 8000}, {2100, 33333, 8000}};
    auto at = planFlash(clocks, 20000, 0, 1000, 200000);
    ASSERT_TRUE(at.has_value());
    const FlashPulse light{*at, *at + 20000};
    EXPECT_TRUE(litByPulse(33333, 8000, light) || litByPulse(33333 + 2100, 8000, light));
    bool a = false, b = false;
    for (int k = 0; k < 8; ++k) {
        a = a || litByPulse(k * 33333, 8000, light);
        b = b || litByPulse(2100 + k * 33333, 8000, light);
    }
    EXPECT_TRUE(a && b);
    EXPECT_GE(*at, 1000);
    // Out of phase by half a frame: a 20 ms pulse cannot light both; a 60 ms one can.
    const std::vector<FrameClock> apart{{0, 33333, 8000}, {16666, 33333, 8000}};
    EXPECT_FALSE(planFlash(apart, 20000, 0, 0, 200000).has_value());
    EXPECT_TRUE(planFlash(apart, 60000, 0, 0, 200000).has_value());
    // A 1 ms xenon pulse lands inside an exposure.
    auto x = planFlash({{0, 33333, 8000}}, 1000, 0, 5000, 200000);
    ASSERT_TRUE(x.has_value());
    EXPECT_TRUE(litByPulse(33333, 8000, FlashPulse{*x, *x + 1000}));
}

TEST(CaptureRig, ShortSyncedPulseHitsTheFlashFrames) {
    const auto root = test::tempDir("short");
    test::writeSequence(root, "front");
    test::writeSequence(root, "profile");
    // A 20 ms pulse (the config default): the cameras start microseconds apart, so one timed
    // pulse covers an exposure of both.
    auto timeline = std::make_shared<FlashTimeline>();
    GpioOptions g;
    g.backend = "sim";
    g.flash = LineSpec{};
    g.flashWidth = std::chrono::milliseconds(20);
    auto gpio = openGpio(g, timeline);
    ASSERT_TRUE(gpio.ok());
    std::vector<RigCamera> cams;
    for (const std::string role : {"front", "profile"}) {
        FixtureOptions fo;
        fo.path = (root / "sequence" / role).string();
        cams.push_back({role, std::make_unique<FixtureCamera>(fo, timeline)});
    }
    RigOptions ro;
    ro.settle = std::chrono::milliseconds(100);
    auto rig = CaptureRig::create(std::move(cams), std::move(gpio->flash), ro);
    ASSERT_TRUE(rig.ok());
    int ok = 0;
    for (int i = 0; i < 3; ++i) {
        auto pair = (*rig)->capture();
        if (!pair.ok()) continue;  // a starved machine can wake too late twice in a row
        ++ok;
        EXPECT_EQ(fs::path(pair->front.meta.source).filename(), "004.png");
        EXPECT_EQ(fs::path(pair->profile.meta.source).filename(), "004.png");
    }
    // Without timing, a 20 ms pulse lights a whole 8 ms exposure of both cameras in about one
    // try of three; timed, (nearly) every capture succeeds.
    EXPECT_GE(ok, 2);
    fs::remove_all(root);
}
}  // namespace
}  // namespace headbooth::capture

namespace headbooth::capture {
namespace {
using namespace std::chrono_literals;
namespace fs = std::filesystem;

/// Two 30 fps sequences recorded 2.1 ms apart (as `fixtures synth` writes them), the second
/// camera started `gap` after the first: what opening a large first frame costs.
std::vector<RigCamera> startedApart(const fs::path& root, std::chrono::milliseconds gap,
                                    const std::shared_ptr<FlashTimeline>& timeline) {
    test::SequenceSpec front, profile;
    profile.clockOffsetUs = 2100;
    test::writeSequence(root, "front", front);
    test::writeSequence(root, "profile", profile);
    std::vector<RigCamera> cams;
    for (const std::string role : {"front", "profile"}) {
        FixtureOptions fo;
        fo.path = (root / "sequence" / role).string();
        auto cam = std::make_unique<FixtureCamera>(fo, timeline);
        EXPECT_TRUE(cam->start().ok());
        if (role == "front") std::this_thread::sleep_for(gap);
        cams.push_back({role, std::move(cam)});
    }
    return cams;
}

TEST(FixtureCamera, FramesCarryTheRecordedPhaseNotTheStartTime) {
    const auto root = test::tempDir("phase");
    auto cams = startedApart(root, 15ms, std::make_shared<FlashTimeline>());
    for (int i = 0; i < 3; ++i) {
        auto a = cams[0].camera->grab(500ms, GrabMode::Newest);
        auto b = cams[1].camera->grab(500ms, GrabMode::Newest);
        ASSERT_TRUE(a.ok() && b.ok());
        // Exposure starts on the recording's grid: k * 33333 (+ 2100 for the profile) on
        // CLOCK_MONOTONIC, 15 ms of start-up in between or not.
        EXPECT_EQ(a->timestampUs % 33333, 0);
        EXPECT_EQ(b->timestampUs % 33333, 2100);
    }
    EXPECT_EQ(nextOnGrid(100, 7, 10), 107);
    EXPECT_EQ(nextOnGrid(107, 7, 10), 107);
    EXPECT_EQ(nextOnGrid(108, -3, 10), 117);
    fs::remove_all(root);
}

TEST(CaptureRig, DefaultPulseLightsCamerasStartedApart) {
    // The default rig (20 ms pulse, 8 ms exposures): cameras recorded 2.1 ms apart need a pulse
    // of 10.1 ms, however far apart they were started (15 ms here: with frame clocks starting at
    // start() that needed 23 ms and every capture missed one camera).
    const auto root = test::tempDir("apart");
    auto timeline = std::make_shared<FlashTimeline>();
    RigOptions ro;
    ro.settle = 100ms;
    ro.retries = 2;
    auto rig = CaptureRig::create(startedApart(root, 15ms, timeline), simFlash(timeline, 20ms), ro);
    ASSERT_TRUE(rig.ok());
    for (int i = 0; i < 3; ++i) {
        auto pair = (*rig)->capture();
        ASSERT_TRUE(pair.ok()) << pair.error().message;
        EXPECT_EQ(fs::path(pair->front.meta.source).filename(), "004.png");
        EXPECT_EQ(fs::path(pair->profile.meta.source).filename(), "004.png");
        EXPECT_EQ((pair->profile.meta.timestampUs - pair->front.meta.timestampUs) % 33333, 2100);
    }
    fs::remove_all(root);
}
}  // namespace
}  // namespace headbooth::capture
