// End-to-end tests of headboothd (issue 10 acceptance 1–5): the daemon binary runs with fixture
// cameras, sim GPIO and the headless display in a temp dir; tests drive it through the control
// socket (and the sim button) and check what it stored, showed and reported.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <array>
#include <atomic>
#include <cstdio>
#include <mutex>
#include <set>

#include "booth_harness.h"
#include "headbooth/booth/session_store.h"
#include "headbooth/pipeline/export/gltf.h"
#include "test_processor.h"

namespace headbooth::booth::test {
namespace {

namespace core = pipeline::core;

/// Every stored session: raw pair readable; "processed" only with a readable head.glb.
void checkStore(const fs::path& root, int* captured = nullptr, int* processed = nullptr,
                const std::string& pipelineVersion = kTestPipelineVersion) {
    SessionStore store(root);
    int c = 0, p = 0;
    for (const SessionInfo& s : store.scan()) {
        SCOPED_TRACE(s.id);
        ASSERT_NE(s.state, SessionState::Incomplete) << s.problem;
        ++c;
        for (const char* f :
             {"front.png", "profile.png", "front_ambient.png", "profile_ambient.png"}) {
            auto img = core::readImage((s.path / f).string());
            ASSERT_TRUE(img) << f << ": " << img.error().message;
            EXPECT_GT(img->width, 0);
        }
        EXPECT_EQ(s.capture.value("format", ""), "headbooth-capture/1");
        if (s.state == SessionState::Processed) {
            ++p;
            auto m = pipeline::exporter::readGlb((s.path / "output" / "head.glb").string());
            ASSERT_TRUE(m) << m.error().message;
            EXPECT_GT(m->mesh.triangleCount(), 0u);
            EXPECT_EQ(s.report.value("pipeline_version", ""), pipelineVersion);
            EXPECT_FALSE(s.report.value("config_hash", "").empty());
        }
        // No half-published outputs under the final name.
        std::error_code ec;
        if (fs::exists(s.path / "output", ec)) {
            EXPECT_TRUE(fs::exists(s.path / "output" / "report.json"));
        }
    }
    if (captured) *captured = c;
    if (processed) *processed = p;
}

std::string runCli(const std::string& args, int* status) {
    const char* cli = std::getenv("HEADBOOTH_CLI");
    const std::string bin = cli ? cli : HEADBOOTH_BINARY_DIR "/bin/headbooth";
    std::string out;
    FILE* p = ::popen((bin + " " + args + " 2>&1").c_str(), "r");
    if (!p) return out;
    std::array<char, 4096> buf{};
    while (std::fgets(buf.data(), buf.size(), p)) out += buf.data();
    const int st = ::pclose(p);
    *status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return out;
}

/// Screens whose frames the daemon dumped (--dump-frames): "0003-countdown.png" → "countdown".
std::set<std::string> dumpedScreens(const fs::path& dir) {
    std::set<std::string> shown;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.path().extension() == ".png" && e.path().filename().string()[0] != '.')
            shown.insert(e.path().stem().string().substr(5));
    return shown;
}

// Acceptance 1: the real headboothd (bin/headboothd, the real pipeline) with fixture cameras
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
    cfg.captureTimeout = "10s";  // first decodes of 1600×1200 fixture frames on a loaded machine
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
        // Capture ≈ 0.3–0.6 s, processing ≥ 0.6 s: kill anywhere in the first 1.6 s.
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

/// A datagram socket standing in for systemd's notify socket, read continuously like systemd.
class NotifySocket {
  public:
    explicit NotifySocket(const fs::path& path) : path_(path) {
        fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
        sockaddr_un a{};
        a.sun_family = AF_UNIX;
        std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
        ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
        timeval tv{0, 100000};
        ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
        reader_ = std::thread([this] {
            char buf[4096];
            while (!stop_) {
                const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
                if (n <= 0) continue;
                std::string d(buf, static_cast<std::size_t>(n));
                std::lock_guard lock(mutex_);
                std::size_t start = 0;
                while (start < d.size()) {
                    auto end = d.find('\n', start);
                    if (end == std::string::npos) end = d.size();
                    messages_.push_back(d.substr(start, end - start));
                    start = end + 1;
                }
            }
        });
    }
    ~NotifySocket() {
        stop_ = true;
        reader_.join();
        ::close(fd_);
        ::unlink(path_.c_str());
    }
    /// Waits until `count(prefix)` reaches `n` (the reader thread lags on a loaded machine).
    bool waitCount(const std::string& prefix, int n, std::chrono::milliseconds timeout = 5s) {
        const auto end = std::chrono::steady_clock::now() + timeout;
        while (count(prefix) < n && std::chrono::steady_clock::now() < end)
            std::this_thread::sleep_for(20ms);
        return count(prefix) >= n;
    }
    /// Messages starting with `prefix` and containing `part`.
    int count(const std::string& prefix, const std::string& part = "") {
        std::lock_guard lock(mutex_);
        int n = 0;
        for (const auto& m : messages_)
            n += m.rfind(prefix, 0) == 0 && m.find(part) != std::string::npos;
        return n;
    }

  private:
    fs::path path_;
    int fd_ = -1;
    std::atomic<bool> stop_{false};
    std::mutex mutex_;
    std::vector<std::string> messages_;
    std::thread reader_;
};

TEST(Daemon, CameraFaultsRecoverWithoutRestartAndLeakNothing) {
    Booth b("faults");
    b.fixtures(320, 240);
    BoothSettings cfg;
    cfg.width = 320;
    cfg.height = 240;
    cfg.countdown = "0s";
    cfg.resultTime = "1s";
    // Fault counters restart when a camera is reopened, and the daemon reopens only the camera
    // that failed: the front camera stalls every 40 frames, the profile camera disconnects
    // every 31, each on its own clock, so both faults keep hitting captures (and previews).
    cfg.frontStallAfter = 40;
    cfg.profileDisconnectAfter = 31;
    cfg.frontCorruptEvery = 9;  // corrupt frames skipped throughout (a corrupt flash → retry)
    cfg.grabTimeout = "200ms";  // frames come every 33 ms: a stall is told in 200 ms
    b.writeConfig(cfg);
    NotifySocket notify(b.dir() / "notify.sock");
    b.start({"NOTIFY_SOCKET=" + (b.dir() / "notify.sock").string()});
    ASSERT_TRUE(b.waitReady()) << b.log();

    const char* env = std::getenv("HEADBOOTH_SOAK_CAPTURES");
    const int target = env ? std::atoi(env) : 200;
    const auto budget = 180s;  // a safety stop: 200 captures take ≈ 105 s here
    const auto t0 = std::chrono::steady_clock::now();
    ProcUsage warm{}, peak{};
    int attempts = 0;
    nlohmann::json s;
    int refused = 0;
    for (; attempts < target && std::chrono::steady_clock::now() - t0 < budget; ++attempts) {
        // Result and error screens accept a press; a booth reopening a camera must come back
        // first (its error screen refuses presses meanwhile).
        ASSERT_TRUE(b.waitFor(
            [](const auto& j) {
                const std::string st = j["state"];
                return (st == "idle" || st == "result" || st == "error") &&
                       j.value("camera_problem", "").empty();
            },
            30s, &s))
            << s.dump() << b.log();
        const int done = s["captures"].value("ok", 0) + s["captures"].value("failed", 0);
        auto t = b.request("trigger");
        ASSERT_TRUE(t.value("ok", false)) << t.dump();
        if (!t.value("accepted", false)) {  // a camera failed (e.g. in the preview) meanwhile
            ++refused;
            --attempts;
            ASSERT_LT(refused, 200) << t.dump() << b.log();
            continue;
        }
        ASSERT_TRUE(b.waitFor(
            [done](const auto& j) {
                const std::string st = j["state"];
                return j["captures"].value("ok", 0) + j["captures"].value("failed", 0) > done &&
                       st != "processing" && st != "capturing";
            },
            30s, &s))
            << s.dump() << b.log();
        const ProcUsage u = procUsage(b.pid());
        if (attempts == 10) warm = steadyUsage(b.pid());
        if (attempts >= 10) {
            peak.fds = std::max(peak.fds, u.fds);
            peak.threads = std::max(peak.threads, u.threads);
            peak.rssKiB = std::max(peak.rssKiB, u.rssKiB);
        }
    }
    ASSERT_TRUE(b.waitFor([](const auto& j) { return j["state"] != "unavailable"; }, 30s, &s));
    const ProcUsage end = steadyUsage(b.pid());
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const int ok = s["captures"].value("ok", 0), failed = s["captures"].value("failed", 0);
    std::printf(
        "[soak] %d triggered captures in %.1f s (%.2f s each): %d ok, %d failed, %llu "
        "camera recoveries, faults %s, %d presses refused, %d processed; fds %d→%d (peak %d), "
        "threads %d→%d (peak %d), VmRSS %ld→%ld KiB (peak %ld)\n",
        attempts, secs, secs / std::max(1, attempts), ok, failed,
        static_cast<unsigned long long>(s.value("camera_recoveries", 0ULL)),
        s["camera_faults"].dump().c_str(), refused, s["processing"].value("ok", 0), warm.fds,
        end.fds, peak.fds, warm.threads, end.threads, peak.threads, warm.rssKiB, end.rssKiB,
        peak.rssKiB);
    EXPECT_EQ(attempts, target) << "the captures did not fit the time budget";
    EXPECT_GT(ok, 0);
    EXPECT_GT(failed, 0) << "the injected faults never hit a capture";
    EXPECT_GT(s.value("camera_recoveries", 0), 0);
    EXPECT_GE(s["screens"].value("error", 0), 1);
    // Both kinds of camera fault hit, and each was recovered from without a restart.
    EXPECT_GE(s["camera_faults"].value("Timeout", 0), 1) << s.dump();
    EXPECT_GE(s["camera_faults"].value("Disconnected", 0), 1) << s.dump();
    EXPECT_NE(b.log().find("disconnected (injected fault)"), std::string::npos);
    EXPECT_NE(b.log().find("(injected stall)"), std::string::npos);
    EXPECT_NE(b.log().find("cameras are back"), std::string::npos);
    // systemd's STATUS= said why while a camera was reopened.
    EXPECT_GE(notify.count("STATUS=camera problem: ", "Disconnected") +
                  notify.count("STATUS=unavailable: ", "Disconnected"),
              1);
    EXPECT_GE(notify.count("STATUS=camera problem: ", "Timeout") +
                  notify.count("STATUS=unavailable: ", "Timeout"),
              1);
    // Bounds: no fd or thread growth after warm-up, RSS within 40 MiB of the warm value.
    EXPECT_LE(peak.fds, warm.fds + 3);
    EXPECT_LE(end.fds, warm.fds);
    EXPECT_LE(peak.threads, warm.threads + 1);
    EXPECT_LE(peak.rssKiB, warm.rssKiB + 40 * 1024);
    EXPECT_TRUE(b.alive());
    EXPECT_EQ(b.stop(SIGTERM), 0);
    checkStore(b.sessions());
}

TEST(Daemon, SystemdNotifyWatchdogReloadAndStop) {
    Booth b("notify");
    b.fixtures(320, 240);
    BoothSettings cfg;
    cfg.width = 320;
    cfg.height = 240;
    b.writeConfig(cfg);
    NotifySocket notify(b.dir() / "notify.sock");
    b.start({"NOTIFY_SOCKET=" + (b.dir() / "notify.sock").string(), "WATCHDOG_USEC=400000"},
            {"WATCHDOG_PID"});
    ASSERT_TRUE(b.waitReady()) << b.log();
    std::this_thread::sleep_for(1500ms);
    EXPECT_TRUE(notify.waitCount("READY=1", 1));
    EXPECT_EQ(notify.count("READY=1"), 1);
    EXPECT_TRUE(notify.waitCount("STATUS=idle", 1));
    // Pings every 200 ms: ≥ 5 in 1.5 s even on a loaded machine.
    EXPECT_GE(notify.count("WATCHDOG=1"), 5);

    // A bad new config is refused and the old one kept.
    std::ofstream(b.configFile()) << "[rig]\nretries = \"many\"\n";
    ::kill(b.pid(), SIGHUP);
    nlohmann::json s;
    ASSERT_TRUE(b.waitFor([](const auto& j) { return j.contains("last_reload_error"); }, 10s, &s))
        << s.dump();
    EXPECT_NE(s["last_reload_error"].get<std::string>().find("rig.retries"), std::string::npos);
    EXPECT_EQ(s["state"], "idle");
    EXPECT_TRUE(notify.waitCount("RELOADING=1", 1));
    EXPECT_TRUE(notify.waitCount("READY=1", 2));  // after the (refused) reload
    EXPECT_TRUE(notify.waitCount("STATUS=reload refused", 1));
    EXPECT_EQ(notify.count("READY=1"), 2);
    EXPECT_GE(notify.count("STATUS=reload refused"), 1);
    EXPECT_NE(b.log().find("reload refused"), std::string::npos);
    // The old config still works: a capture goes through.
    auto t = b.request("trigger");
    EXPECT_TRUE(t.value("accepted", false)) << t.dump();
    ASSERT_TRUE(b.waitFor(
        [](const auto& j) {
            return j["captures"].value("ok", 0) + j["captures"].value("failed", 0) == 1 &&
                   j["state"] != "processing";
        },
        30s, &s))
        << s.dump() << b.log();
    // A good config reloads (over the control socket this time).
    b.writeConfig(cfg);
    auto r = b.request("reload");
    EXPECT_TRUE(r.value("ok", false)) << r.dump();
    EXPECT_FALSE(b.status().contains("last_reload_error"));

    EXPECT_EQ(b.stop(SIGTERM), 0) << b.log();
    EXPECT_TRUE(notify.waitCount("STOPPING=1", 1));
    EXPECT_EQ(notify.count("STOPPING=1"), 1);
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

int connectTo(const fs::path& path) {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
        ::close(fd);
        return -1;
    }
    return fd;
}

TEST(Daemon, ControlSocketFuzzLeavesItResponsive) {
    Booth b("fuzz");
    b.fixtures(320, 240);
    BoothSettings cfg;
    cfg.width = 320;
    cfg.height = 240;
    b.writeConfig(cfg);
    b.start();
    ASSERT_TRUE(b.waitReady()) << b.log();
    std::mt19937 rng(42);
    // Random bytes, with and without newlines.
    for (int i = 0; i < 300; ++i) {
        const int fd = connectTo(b.socket());
        ASSERT_GE(fd, 0);
        std::string junk(1 + rng() % 600, '\0');
        for (auto& c : junk) c = static_cast<char>(rng() % 256);
        if (rng() % 2) junk += '\n';
        ::send(fd, junk.data(), junk.size(), MSG_NOSIGNAL);
        if (rng() % 3 == 0) ::shutdown(fd, SHUT_WR);  // half-closed
        ::close(fd);
    }
    // A huge line (4 MiB) is answered with TooLong and the connection keeps working.
    {
        const int fd = connectTo(b.socket());
        ASSERT_GE(fd, 0);
        std::thread reader([fd] {
            char buf[4096];
            while (::recv(fd, buf, sizeof buf, 0) > 0) {
            }
        });
        const std::string chunk(64 * 1024, 'x');
        for (int i = 0; i < 64; ++i) ::send(fd, chunk.data(), chunk.size(), MSG_NOSIGNAL);
        ::send(fd, "\nstatus\n", 8, MSG_NOSIGNAL);
        ::shutdown(fd, SHUT_WR);
        reader.join();
        ::close(fd);
    }
    // Malformed JSON, wrong types, unknown commands.
    for (const char* r : {"{", "{\"cmd\": 5}", "[1,2]", "{\"cmd\": \"nope\"}", "nope", "\r",
                          "{\"cmd\": \"status\", \"x\": [[[[[[[[[[[[]]]]]]]]]]]]}"}) {
        auto j = b.request(r);
        EXPECT_TRUE(j.is_object()) << r;
    }
    EXPECT_EQ(b.request("nope")["error"]["code"], "UnknownCommand");
    EXPECT_EQ(b.request("{\"cmd\": 5}")["error"]["code"], "BadRequest");
    // Many idle connections held open (beyond the server's client limit), then released.
    std::vector<int> idle;
    for (int i = 0; i < 40; ++i)
        if (int fd = connectTo(b.socket()); fd >= 0) idle.push_back(fd);
    for (int fd : idle) ::close(fd);
    // A half-written request left hanging, then the peer vanishes.
    if (int fd = connectTo(b.socket()); fd >= 0) {
        ::send(fd, "sta", 3, MSG_NOSIGNAL);
        ::shutdown(fd, SHUT_WR);
        ::close(fd);
    }
    nlohmann::json s;
    EXPECT_TRUE(b.waitFor([](const auto& j) { return j["state"] == "idle"; }, 10s, &s)) << s.dump();
    EXPECT_TRUE(b.alive());
    const ProcUsage u = procUsage(b.pid());
    EXPECT_LT(u.fds, 64) << "connections leaked";
    EXPECT_EQ(b.stop(SIGTERM), 0) << b.log();
}

/// Mean R, G, B of the w×h box centred at (cx, cy).
std::array<double, 3> meanColour(const core::Image8& img, int cx, int cy, int w, int h) {
    std::array<double, 3> m{0, 0, 0};
    int n = 0;
    for (int y = cy - h / 2; y < cy + h / 2; ++y)
        for (int x = cx - w / 2; x < cx + w / 2; ++x, ++n)
            for (int c = 0; c < 3; ++c) m[static_cast<std::size_t>(c)] += img.at(x, y, c);
    for (auto& v : m) v /= std::max(1, n);
    return m;
}

// Issue item: the idle screen mirrors the front camera (throttled preview grabs on the capture
// worker), and the preview stops while the booth captures and processes.
TEST(Daemon, IdleScreenShowsTheFrontCameraPreview) {
    Booth b("preview");
    // A strongly tinted front camera, so its image is told apart from any screen colour.
    const std::array<double, 3> tint{1.8, 0.35, 1.0};
    b.fixtures(320, 240, tint);
    BoothSettings cfg;
    cfg.width = 320;
    cfg.height = 240;
    cfg.countdown = "0s";
    b.writeConfig(cfg);
    b.start({"HEADBOOTH_TEST_PROCESS_MS=1500"}, {}, /*dumpFrames=*/true);
    ASSERT_TRUE(b.waitReady()) << b.log();
    nlohmann::json s;
    ASSERT_TRUE(
        b.waitFor([](const auto& j) { return j["preview"].value("frames", 0) >= 10; }, 20s, &s))
        << s.dump() << b.log();

    fs::path shot;
    for (int i = 0; i < 100 && shot.empty(); ++i) {
        for (const auto& e : fs::directory_iterator(b.frames()))
            if (e.path().stem().string().find("-idle-preview") != std::string::npos &&
                e.path().filename().string()[0] != '.')
                shot = e.path();
        if (shot.empty()) std::this_thread::sleep_for(100ms);
    }
    ASSERT_FALSE(shot.empty()) << "no idle frame with the preview was dumped";
    auto screen = core::readImage(shot.string());
    ASSERT_TRUE(screen) << screen.error().message;
    auto camera = core::readImage((b.fixtureDir() / "sequence/front/frames/000.png").string());
    ASSERT_TRUE(camera) << camera.error().message;
    // The centre of the screen is the centre of the (mirrored, scaled) camera image.
    const auto want = meanColour(*camera, camera->width / 2, camera->height / 2, 40, 30);
    const auto got = meanColour(*screen, screen->width / 2, screen->height / 2, 20, 16);
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(got[static_cast<std::size_t>(c)], want[static_cast<std::size_t>(c)], 25.0)
            << "channel " << c << " of " << shot << " vs the front fixture";
    EXPECT_GT(got[0] - got[1], 60.0) << "the tint of the front camera is not on the screen";

    // Captures and processing stop the preview; idle resumes it.
    auto t = b.request("trigger");
    ASSERT_TRUE(t.value("accepted", false)) << t.dump();
    ASSERT_TRUE(b.waitFor([](const auto& j) { return j["state"] == "processing"; }, 20s, &s))
        << s.dump();
    std::this_thread::sleep_for(200ms);  // a grab in flight when the press came is delivered
    const auto during = b.status();
    std::this_thread::sleep_for(700ms);
    const auto later = b.status();
    ASSERT_EQ(later["state"], "processing") << later.dump();
    EXPECT_FALSE(later["preview"].value("running", true));
    EXPECT_EQ(later["preview"].value("frames", 0), during["preview"].value("frames", 0));
    ASSERT_TRUE(b.waitFor([](const auto& j) { return j["state"] == "idle"; }, 30s, &s)) << s.dump();
    const int resumed = s["preview"].value("frames", 0);
    EXPECT_TRUE(b.waitFor(
        [resumed](const auto& j) { return j["preview"].value("frames", 0) >= resumed + 5; }, 10s,
        &s))
        << s.dump();
    // Throttled: ≈ 12 frames a second at most.
    const auto a0 = b.status();
    std::this_thread::sleep_for(1000ms);
    const auto a1 = b.status();
    EXPECT_LE(a1["preview"].value("frames", 0) - a0["preview"].value("frames", 0), 16);
    EXPECT_EQ(b.stop(SIGTERM), 0) << b.log();
}

}  // namespace
}  // namespace headbooth::booth::test
