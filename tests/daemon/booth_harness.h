#pragma once
// Runs the daemon binary (headboothd_test: runDaemon + the cheap test processor) in a temp dir
// with fixture cameras, sim GPIO and a headless display, and talks to it over its control socket.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "headbooth/booth/control_socket.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth_test/paths.h"

namespace headbooth::booth::test {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

inline fs::path binary(const char* name) {
    const char* dir = std::getenv("HEADBOOTH_BINARY_DIR");
    return (dir ? fs::path(dir) : headbooth::test::binaryDir()) / "tests" / name;
}

/// Runs the operator CLI (bin/headbooth) with `args`; its output, stderr included.
inline std::string runCli(const std::string& args, int* status) {
    const char* cli = std::getenv("HEADBOOTH_CLI");
    const std::string bin = cli ? cli : (headbooth::test::binaryDir() / "bin/headbooth").string();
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
inline std::set<std::string> dumpedScreens(const fs::path& dir) {
    std::set<std::string> shown;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.path().extension() == ".png" && e.path().filename().string()[0] != '.')
            shown.insert(e.path().stem().string().substr(5));
    return shown;
}

/// How often `what` occurs in `text` (a daemon log).
inline int occurrences(const std::string& text, const std::string& what) {
    int n = 0;
    for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
}

/// A recorded sequence (docs/architecture.md §12.2) of `frames` frames, the one at `flashIndex`
/// flash-lit: a textured gradient (so PNGs cost what real frames cost), ambient dim, flash bright;
/// `gain` scales the R, G, B channels (a tinted camera, to recognise its image on the screen).
inline void writeSequence(const fs::path& root, const std::string& camera, int w, int h,
                          int frames = 6, int flashIndex = 4,
                          std::array<double, 3> gain = {1, 1, 1}) {
    const fs::path dir = root / "sequence" / camera;
    fs::create_directories(dir / "frames");
    nlohmann::json list = nlohmann::json::array();
    std::mt19937 rng(camera == "front" ? 1 : 2);
    for (int i = 0; i < frames; ++i) {
        const bool flash = i == flashIndex;
        pipeline::core::Image8 img(w, h, 3);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const int base = flash ? 150 : 40 + i;
                const int dx = x - w / 2, dy = y - h / 2;
                const bool head = dx * dx + dy * dy * 2 < (h * h) / 8;
                const int v = base + (head ? 50 : 0) + (x * 30) / w + static_cast<int>(rng() % 8);
                for (int c = 0; c < 3; ++c)
                    img.at(x, y, c) = static_cast<std::uint8_t>(std::min(
                        255, static_cast<int>((v + c * 5) * gain[static_cast<std::size_t>(c)])));
            }
        char name[32];
        std::snprintf(name, sizeof name, "frames/%03d.png", i);
        if (auto r = pipeline::core::writeImage((dir / name).string(), img); !r)
            throw std::runtime_error(r.error().message);
        list.push_back(
            {{"file", name}, {"timestamp_us", i * 33333}, {"exposure_us", 8000}, {"flash", flash}});
    }
    nlohmann::json m{
        {"format", "headbooth-sequence/1"}, {"camera", camera}, {"width", w}, {"height", h},
        {"frame_interval_us", 33333},       {"frames", list}};
    std::ofstream(dir / "manifest.json") << m.dump(2);
}

/// What Booth::config writes. The rig is the shipped one ([rig] defaults: settle_time 500 ms,
/// flash_pulse 20 ms, retries 2 after 500 ms, capture_timeout 5 s) unless `rig` says otherwise.
struct BoothSettings {
    int width = 640, height = 480;
    std::string countdown = "1s";   ///< display.countdown; empty: the default (3 s)
    std::string resultTime = "1s";  ///< display.result_time; empty: the default (20 s)
    std::string minFree = "1MiB";
    std::string grabTimeout = "400ms";
    std::string rig;  ///< lines of the [rig] table; empty: the defaults
    /// The display as shipped but headless (mode auto = 1280×720, TSD shading, antialias auto,
    /// MSAA 4) instead of the cheap 320×240 unlit screen without MSAA.
    bool defaultDisplay = false;
    int frontStallAfter = 0, profileDisconnectAfter = 0, frontCorruptEvery = 0;
    std::string extra;  ///< appended TOML
};

class Booth {
  public:
    explicit Booth(const std::string& name) {
        dir_ = fs::temp_directory_path() / ("hb-daemon-" + name + "-" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    ~Booth() {
        if (pid_ > 0) {
            ::kill(pid_, SIGKILL);
            ::waitpid(pid_, nullptr, 0);
        }
        if (!std::getenv("HEADBOOTH_KEEP_TEST_DIRS")) fs::remove_all(dir_);
    }
    const fs::path& dir() const { return dir_; }
    fs::path sessions() const { return dir_ / "state" / "sessions"; }
    fs::path socket() const { return dir_ / "run" / "control.sock"; }
    fs::path frames() const { return dir_ / "frames"; }
    fs::path configFile() const { return dir_ / "headbooth.toml"; }
    fs::path logFile() const { return dir_ / "daemon.log"; }
    pid_t pid() const { return pid_; }

    void fixtures(int w, int h, std::array<double, 3> frontGain = {1, 1, 1}) {
        writeSequence(dir_ / "fixture", "front", w, h, 6, 4, frontGain);
        writeSequence(dir_ / "fixture", "profile", w, h);
    }
    fs::path fixtureDir() const { return dir_ / "fixture"; }
    /// Runs the real headboothd (bin/headboothd: the pipeline) instead of headboothd_test.
    void useRealDaemon() {
        const char* dir = std::getenv("HEADBOOTH_BINARY_DIR");
        daemon_ = (dir ? fs::path(dir) : headbooth::test::binaryDir()) / "bin" / "headboothd";
    }

    std::string config(const BoothSettings& s) const {
        const std::string fx = (dir_ / "fixture").string();
        std::string t;
        auto camera = [&](const char* role, int stall, int disconnect, int corrupt) {
            t += std::string("[cameras.") + role +
                 "]\nbackend = \"fixture\"\nwidth = " + std::to_string(s.width) +
                 "\nheight = " + std::to_string(s.height) + "\ngrab_timeout = \"" + s.grabTimeout +
                 "\"\n";
            t += std::string("[cameras.") + role + ".fixture]\ndirectory = \"" + fx +
                 "\"\nstall_after = " + std::to_string(stall) +
                 "\ndisconnect_after = " + std::to_string(disconnect) +
                 "\ncorrupt_every = " + std::to_string(corrupt) + "\n";
        };
        camera("front", s.frontStallAfter, 0, s.frontCorruptEvery);
        camera("profile", 0, s.profileDisconnectAfter, 0);
        t += "[gpio]\nbackend = \"sim\"\n";
        if (!s.rig.empty()) t += "[rig]\n" + s.rig + "\n";
        t += "[display]\nsurface = \"headless\"\n";
        if (!s.defaultDisplay) t += "mode = \"320x240\"\nshading = \"unlit\"\nmsaa = 0\n";
        if (!s.countdown.empty()) t += "countdown = \"" + s.countdown + "\"\n";
        if (!s.resultTime.empty()) t += "result_time = \"" + s.resultTime + "\"\n";
        t += "[storage]\nstate_dir = \"" + (dir_ / "state").string() + "\"\n";
        t += "[storage.retention]\nmin_free = \"" + s.minFree + "\"\n";
        t += "[booth]\ncontrol_socket = \"" + socket().string() + "\"\n";
        t += s.extra;
        return t;
    }
    void writeConfig(const BoothSettings& s) const { std::ofstream(configFile()) << config(s); }

    /// Starts the daemon; `env` adds NAME=VALUE entries; `pidEnv` names variables set to the
    /// child's own pid (WATCHDOG_PID).
    void start(std::vector<std::string> env = {}, std::vector<std::string> pidEnv = {},
               bool dumpFrames = false) {
        const std::string bin =
            daemon_.empty() ? binary("headboothd_test").string() : daemon_.string();
        const std::string cfg = configFile().string(), fr = frames().string(),
                          log = logFile().string();
        pid_ = ::fork();
        if (pid_ == 0) {
            for (const auto& e : env) ::putenv(const_cast<char*>(e.c_str()));
            for (const auto& e : pidEnv) ::setenv(e.c_str(), std::to_string(::getpid()).c_str(), 1);
            const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
            if (fd >= 0) {
                ::dup2(fd, 1);
                ::dup2(fd, 2);
                ::close(fd);
            }
            if (dumpFrames)
                ::execl(bin.c_str(), bin.c_str(), "--config", cfg.c_str(), "--dump-frames",
                        fr.c_str(), nullptr);
            else
                ::execl(bin.c_str(), bin.c_str(), "--config", cfg.c_str(), nullptr);
            ::_exit(127);
        }
    }

    bool alive() const { return pid_ > 0 && ::waitpid(pid_, nullptr, WNOHANG) == 0; }

    nlohmann::json request(const std::string& r) const {
        auto j = controlRequest(socket().string(), r, 5s);
        return j ? *j : nlohmann::json{{"ok", false}, {"client_error", j.error().message}};
    }
    nlohmann::json status() const { return request("status"); }

    bool waitFor(const std::function<bool(const nlohmann::json&)>& pred,
                 std::chrono::milliseconds timeout, nlohmann::json* last = nullptr) const {
        const auto end = std::chrono::steady_clock::now() + timeout;
        while (std::chrono::steady_clock::now() < end) {
            auto s = status();
            if (last) *last = s;
            if (s.value("ok", false) && pred(s)) return true;
            std::this_thread::sleep_for(50ms);
        }
        return false;
    }
    /// Captures finished (ok + failed) according to a status answer.
    static int capturesFinished(const nlohmann::json& s) {
        return s["captures"].value("ok", 0) + s["captures"].value("failed", 0);
    }
    /// Waits until more than `done` captures have finished and the booth is past capturing and
    /// processing (on the result, error or idle screen).
    bool waitCapturedAfter(int done, std::chrono::milliseconds timeout,
                           nlohmann::json* last) const {
        return waitFor(
            [done](const nlohmann::json& j) {
                const std::string st = j["state"];
                return capturesFinished(j) > done && st != "processing" && st != "capturing";
            },
            timeout, last);
    }
    bool waitReady(std::chrono::milliseconds timeout = 30s) const {
        return waitFor([](const nlohmann::json& s) { return s.value("ready", false); }, timeout);
    }

    /// Sends `sig` and waits for the exit; returns the exit code (128+signal when killed).
    int stop(int sig = SIGTERM, std::chrono::milliseconds timeout = 30s) {
        if (pid_ <= 0) return -1;
        ::kill(pid_, sig);
        const auto end = std::chrono::steady_clock::now() + timeout;
        int st = 0;
        while (std::chrono::steady_clock::now() < end) {
            const pid_t r = ::waitpid(pid_, &st, WNOHANG);
            if (r == pid_) {
                pid_ = -1;
                return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
            }
            std::this_thread::sleep_for(20ms);
        }
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &st, 0);
        pid_ = -1;
        return -2;  // did not stop in time
    }

    std::string log() const {
        std::ifstream in(logFile());
        return std::string(std::istreambuf_iterator<char>(in), {});
    }

  private:
    fs::path dir_;
    fs::path daemon_;
    pid_t pid_ = -1;
};

/// Entries of /proc/PID/fd, /proc/PID/task, and VmRSS in KiB.
struct ProcUsage {
    int fds = 0, threads = 0;
    long rssKiB = 0;
};
ProcUsage procUsage(pid_t pid);
/// The fewest fds and threads over a few samples: a control connection or notify datagram in
/// flight is not a leak.
inline ProcUsage steadyUsage(pid_t pid) {
    ProcUsage m = procUsage(pid);
    for (int i = 0; i < 5; ++i) {
        std::this_thread::sleep_for(30ms);
        const ProcUsage u = procUsage(pid);
        m.fds = std::min(m.fds, u.fds);
        m.threads = std::min(m.threads, u.threads);
        m.rssKiB = u.rssKiB;
    }
    return m;
}
inline ProcUsage procUsage(pid_t pid) {
    ProcUsage u;
    const fs::path p = fs::path("/proc") / std::to_string(pid);
    std::error_code ec;
    for (auto it = fs::directory_iterator(p / "fd", ec); !ec && it != fs::end(it); it.increment(ec))
        ++u.fds;
    for (auto it = fs::directory_iterator(p / "task", ec); !ec && it != fs::end(it);
         it.increment(ec))
        ++u.threads;
    std::ifstream st(p / "status");
    std::string line;
    while (std::getline(st, line))
        if (line.rfind("VmRSS:", 0) == 0) u.rssKiB = std::atol(line.c_str() + 6);
    return u;
}

/// The 320×240 fixture cameras most tests use: writes them, returns settings to adjust.
inline BoothSettings smallBooth(Booth& b) {
    b.fixtures(320, 240);
    BoothSettings s;
    s.width = 320;
    s.height = 240;
    return s;
}

}  // namespace headbooth::booth::test
