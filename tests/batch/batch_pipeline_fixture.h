#pragma once
// The fixture of the `headbooth batch` end-to-end tests (batch_pipeline_test.cpp,
// batch_interrupt_test.cpp): the CLI binary started without a shell, sessions stored from
// synthetic fixtures the way the booth daemon stores a capture, and the checks of a published
// output.
//
// Speed: the tests set `[pipeline.texture] size = 256` (docs/config.md) in their config
// directory; the atlas is the most expensive stage at the default 2048, and 256 keeps one session
// at a few seconds on a loaded 2-core machine while still running every stage. The fixtures are
// rendered at 640x480 (the pipeline's cost grows with the image size too) and cached in the
// build tree.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <regex>
#include <set>
#include <thread>

#include <gtest/gtest.h>

#include "batch_test_util.h"
#include "headbooth/booth/batch.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth_test/paths.h"

extern char** environ;

namespace headbooth::booth::test {

namespace core = headbooth::pipeline::core;
using namespace std::chrono_literals;

using Clock = std::chrono::steady_clock;

inline double secondsSince(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

/// A started `headbooth` process (no shell in between, so the pid is the batch runner itself).
struct Child {
    pid_t pid = -1;
    fs::path out, err;
};

inline Child spawnCli(const std::vector<std::string>& args, const fs::path& logStem) {
    Child c;
    c.out = logStem.string() + ".out";
    c.err = logStem.string() + ".err";
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, c.out.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, c.err.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<std::string> argv{cliPath()};
    argv.insert(argv.end(), args.begin(), args.end());
    std::vector<char*> cargv;
    for (auto& a : argv) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    if (posix_spawn(&c.pid, cargv[0], &fa, nullptr, cargv.data(), environ) != 0) c.pid = -1;
    posix_spawn_file_actions_destroy(&fa);
    return c;
}

/// Exit status, or 128 + signal when killed.
inline int waitChild(const Child& c) {
    int st = 0;
    if (c.pid <= 0 || ::waitpid(c.pid, &st, 0) != c.pid) return -1;
    if (WIFEXITED(st)) return WEXITSTATUS(st);
    if (WIFSIGNALED(st)) return 128 + WTERMSIG(st);
    return -1;
}

struct CliRun {
    int status = -1;
    std::string out, err;
    double seconds = 0;
};

inline CliRun runCli(const std::vector<std::string>& args, const fs::path& logStem) {
    const auto t0 = Clock::now();
    const Child c = spawnCli(args, logStem);
    CliRun r;
    r.status = waitChild(c);
    r.seconds = secondsSince(t0);
    r.out = readText(c.out);
    r.err = readText(c.err);
    return r;
}

inline std::map<std::string, nlohmann::json> sessionsById(const nlohmann::json& summary) {
    std::map<std::string, nlohmann::json> m;
    if (summary.is_object() && summary.contains("sessions"))
        for (const auto& s : summary["sessions"]) m[s["id"].get<std::string>()] = s;
    return m;
}

inline std::set<std::string> idsWithOutcome(const nlohmann::json& summary, const std::string& outcome) {
    std::set<std::string> ids;
    for (const auto& [id, s] : sessionsById(summary))
        if (s["outcome"] == outcome) ids.insert(id);
    return ids;
}

/// Every regular file under `dir` (relative name -> bytes), hidden staging dirs excluded.
inline std::map<std::string, std::vector<std::uint8_t>> snapshot(const fs::path& dir) {
    std::map<std::string, std::vector<std::uint8_t>> m;
    std::error_code ec;
    for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::end(it);
         it.increment(ec))
        if (it->is_regular_file())
            m[fs::relative(it->path(), dir).string()] = readBytes(it->path());
    return m;
}

class batch_pipeline : public ::testing::Test {
  protected:
    void SetUp() override {
        if (::access(cliPath().c_str(), X_OK) != 0) GTEST_SKIP() << "no CLI at " << cliPath();
        dir_ =
            fs::temp_directory_path() / ("headbooth-batch-pipeline-" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_ / "logs");
        if (runCli(std::vector<std::string>{"batch", "--help"}, dir_ / "logs" / "help").status != 0)
            GTEST_SKIP() << "`headbooth batch` is not in this build (needs the pipeline processor)";
        root_ = dir_ / "sessions";
        fs::create_directories(root_);
        writeConfig("etc", 256);
    }
    void TearDown() override {
        // Kept on failure, or on request (to look at the gallery): HEADBOOTH_KEEP_TEST_DIR=1.
        if (!dir_.empty() && !HasFailure() && !std::getenv("HEADBOOTH_KEEP_TEST_DIR"))
            fs::remove_all(dir_);
    }

    /// A config directory: small texture (speed), and no waiting for a booth daemon's busy
    /// lock (this machine may run a daemon test at the same time).
    fs::path writeConfig(const std::string& name, int textureSize) {
        const fs::path etc = dir_ / name;
        fs::create_directories(etc);
        std::ofstream(etc / "headbooth.toml") << "[pipeline.texture]\nsize = " << textureSize
                                              << "\n\n[batch]\nyield_to_booth = false\n";
        return etc;
    }

    /// `headbooth fixtures synth` for `seed` at 640x480. Rendering one takes ~5 s of CPU, so
    /// fixtures are cached in the build tree (they are inputs only; a rendering is identical for
    /// the same seed): synthesized into a temp dir under an flock, then renamed into place, so
    /// tests running in parallel render each seed once and never see a half-written one.
    fs::path fixture(int seed) {
        const fs::path cache = headbooth::test::binaryDir() / "tests" / "batch" / "fixtures";
        const fs::path out = cache / ("seed-" + std::to_string(seed) + "-640x480");
        if (fs::exists(out / "fixture.json")) return out;
        fs::create_directories(cache);
        const int fd = ::open((cache / ".lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
        EXPECT_GE(fd, 0);
        ::flock(fd, LOCK_EX);
        if (!fs::exists(out / "fixture.json")) {
            const fs::path tmp = cache / (".tmp-" + std::to_string(::getpid()));
            fs::remove_all(tmp);
            const CliRun r = runCli({"fixtures", "synth", "--seed", std::to_string(seed), "--out",
                                     tmp.string(), "--size", "640x480"},
                                    dir_ / "logs" / ("synth-" + std::to_string(seed)));
            EXPECT_EQ(r.status, 0) << r.err;
            if (r.status == 0) fs::rename(tmp, out);
        }
        ::flock(fd, LOCK_UN);
        ::close(fd);
        return out;
    }

    /// Stores the fixture's front + profile as a new session, the way the daemon stores a
    /// capture: raw files durable first, capture.json naming which file is which view.
    SessionInfo storeSession(int seed, int n) {
        const fs::path fx = fixture(seed);
        SessionStore store(root_);
        // Distinct capture times so that the ids sort in creation order.
        const auto when =
            std::chrono::system_clock::time_point(std::chrono::seconds(1'796'000'000 + 61 * n));
        auto s = store.create({{"front.png", readBytes(fx / "front.png")},
                               {"profile.png", readBytes(fx / "profile.png")}},
                              {{"images", {{"front", "front.png"}, {"profile", "profile.png"}}},
                               {"profile_side", "left"},
                               {"fixture_seed", seed}},
                              when);
        EXPECT_TRUE(s.ok()) << (s ? "" : s.error().message);
        return s.ok() ? *s : SessionInfo{};
    }

    std::vector<SessionInfo> storeSessions(int count, const std::vector<int>& seeds) {
        std::vector<SessionInfo> out;
        for (int i = 0; i < count; ++i) out.push_back(storeSession(seeds[i % seeds.size()], i));
        return out;
    }

    std::vector<std::string> batchArgs(const std::string& etc, const std::string& reportName,
                                       std::vector<std::string> extra = {}) {
        std::vector<std::string> a{"--config",
                                   (dir_ / etc).string(),
                                   "batch",
                                   "--root",
                                   root_.string(),
                                   "--report-dir",
                                   (dir_ / "reports" / reportName).string()};
        a.insert(a.end(), extra.begin(), extra.end());
        return a;
    }
    CliRun batch(const std::string& etc, const std::string& reportName,
                 std::vector<std::string> extra = {}) {
        CliRun r = runCli(batchArgs(etc, reportName, std::move(extra)),
                          dir_ / "logs" / ("batch-" + reportName));
        return r;
    }
    nlohmann::json summary(const std::string& reportName) {
        return latestSummary(dir_ / "reports" / reportName);
    }

    /// The current pipeline_version and config_hash of config `etc`, from a run that selects
    /// nothing (it loads no model).
    std::pair<std::string, std::string> versionAndHash(const std::string& etc) {
        const std::string name = "probe-" + etc;
        const CliRun r = batch(etc, name, {"--since", "9999-12-31"});
        EXPECT_EQ(r.status, 0) << r.err;
        const auto j = summary(name);
        return {j.value("pipeline_version", ""), j.value("config_hash", "")};
    }

    fs::path dir_, root_;
};

/// A published output/ that the pipeline wrote completely: report.json without error, of the
/// given config, every file it lists present and non-empty, nothing else, and the texture atlas
/// of `textureSize` texels. Returns the problem, or "" when complete.
inline std::string completeOutputProblem(const fs::path& output, const std::string& configHash,
                                  int textureSize) {
    const fs::path reportPath = output / "report.json";
    if (!fs::exists(reportPath)) return "no report.json";
    const auto report = nlohmann::json::parse(readText(reportPath), nullptr, false);
    if (!report.is_object()) return "report.json unreadable";
    if (!report.contains("error") || !report["error"].is_null())
        return "report has an error: " + report.value("error", nlohmann::json()).dump();
    if (report.value("config_hash", "") != configHash)
        return "config_hash " + report.value("config_hash", "") + ", expected " + configHash;
    if (!report.contains("outputs") || !report["outputs"].is_object() ||
        !report["outputs"].contains("texture"))
        return "report lists no texture output";
    std::set<std::string> listed{"report.json"};
    for (const auto& [key, name] : report["outputs"].items()) {
        if (!name.is_string()) continue;
        listed.insert(name.get<std::string>());
        std::error_code ec;
        if (fs::file_size(output / name.get<std::string>(), ec) == 0 || ec)
            return key + " output " + name.get<std::string>() + " missing or empty";
    }
    for (const auto& e : fs::directory_iterator(output))
        if (!listed.count(e.path().filename().string()))
            return "unlisted file " + e.path().filename().string();
    auto tex = core::readImage((output / report["outputs"]["texture"].get<std::string>()).string());
    if (!tex) return "texture does not decode: " + tex.error().message;
    if (tex->width != textureSize || tex->height != textureSize)
        return "texture is " + std::to_string(tex->width) + "x" + std::to_string(tex->height) +
               ", expected " + std::to_string(textureSize);
    return "";
}

}  // namespace headbooth::booth::test
