// headboothd end to end: camera faults recovered without a restart, and the systemd protocol
// (notify socket, watchdog, reload, stop).
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <atomic>
#include <cstdio>
#include <mutex>

#include "booth_harness.h"
#include "store_check.h"
#include "test_processor.h"

namespace headbooth::booth::test {
namespace {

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
    // The default rig but a short settle: the faults strike every 31 and 40 delivered frames, and
    // the default 500 ms settle (15 frames, counted from the previous capture or a reopen) puts a
    // fault into most captures (129 of 188 failed) and takes 0.96 s a capture instead of 0.37 s,
    // so the 200 captures do not fit the budget. The default settle: DaemonDefaults.
    cfg.rig = "settle_time = \"100ms\"";
    b.writeConfig(cfg);
    NotifySocket notify(b.dir() / "notify.sock");
    b.start({"NOTIFY_SOCKET=" + (b.dir() / "notify.sock").string()});
    ASSERT_TRUE(b.waitReady()) << b.log();

    const char* env = std::getenv("HEADBOOTH_SOAK_CAPTURES");
    const int target = env ? std::atoi(env) : 200;
    const auto budget = 180s;  // a safety stop: 200 captures take ≈ 75 s here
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
        const int done = Booth::capturesFinished(s);
        auto t = b.request("trigger");
        ASSERT_TRUE(t.value("ok", false)) << t.dump();
        if (!t.value("accepted", false)) {  // a camera failed (e.g. in the preview) meanwhile
            ++refused;
            --attempts;
            ASSERT_LT(refused, 200) << t.dump() << b.log();
            continue;
        }
        ASSERT_TRUE(b.waitCapturedAfter(done, 30s, &s)) << s.dump() << b.log();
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
    const std::string log = b.log();
    std::printf(
        "[soak] %d triggered captures in %.1f s (%.2f s each): %d ok, %d failed, %llu "
        "camera recoveries, faults %s, %d flash retries, %d NoFlash, %d presses refused, %d "
        "processed; fds %d→%d (peak %d), threads %d→%d (peak %d), VmRSS %ld→%ld KiB (peak "
        "%ld)\n",
        attempts, secs, secs / std::max(1, attempts), ok, failed,
        static_cast<unsigned long long>(s.value("camera_recoveries", 0ULL)),
        s["camera_faults"].dump().c_str(), occurrences(log, "retrying the flash"),
        occurrences(log, "capture failed: NoFlash"), refused, s["processing"].value("ok", 0),
        warm.fds,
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
    EXPECT_NE(log.find("disconnected (injected fault)"), std::string::npos);
    EXPECT_NE(log.find("(injected stall)"), std::string::npos);
    EXPECT_NE(log.find("cameras are back"), std::string::npos);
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

}  // namespace
}  // namespace headbooth::booth::test
