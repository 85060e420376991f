// `headbooth batch` end to end: the real CLI binary running the real pipeline on sessions made
// from synthetic fixtures (`headbooth fixtures synth`) and stored with SessionStore, exactly as
// the booth daemon stores a capture (issue 12, acceptance 1-4).
//
// Speed: the tests set `[pipeline.texture] size = 256` (docs/config.md) in their config
// directory; the atlas is the most expensive stage at the default 2048, and 256 keeps one session
// at a few seconds on a loaded 2-core machine while still running every stage. The fixtures are
// rendered at 640x480 (the pipeline's cost grows with the image size too) and cached in the
// build tree. The kill test uses a
// second generation at size 512 so that a published texture's edge tells which run wrote it.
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

extern char** environ;

using namespace headbooth;
using namespace headbooth::booth;
using namespace headbooth::booth::test;
using namespace std::chrono_literals;
namespace core = headbooth::pipeline::core;

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

/// A started `headbooth` process (no shell in between, so the pid is the batch runner itself).
struct Child {
    pid_t pid = -1;
    fs::path out, err;
};

Child spawnCli(const std::vector<std::string>& args, const fs::path& logStem) {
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
int waitChild(const Child& c) {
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

CliRun runCli(const std::vector<std::string>& args, const fs::path& logStem) {
    const auto t0 = Clock::now();
    const Child c = spawnCli(args, logStem);
    CliRun r;
    r.status = waitChild(c);
    r.seconds = secondsSince(t0);
    r.out = readText(c.out);
    r.err = readText(c.err);
    return r;
}

std::map<std::string, nlohmann::json> sessionsById(const nlohmann::json& summary) {
    std::map<std::string, nlohmann::json> m;
    if (summary.is_object() && summary.contains("sessions"))
        for (const auto& s : summary["sessions"]) m[s["id"].get<std::string>()] = s;
    return m;
}

std::set<std::string> idsWithOutcome(const nlohmann::json& summary, const std::string& outcome) {
    std::set<std::string> ids;
    for (const auto& [id, s] : sessionsById(summary))
        if (s["outcome"] == outcome) ids.insert(id);
    return ids;
}

/// Every regular file under `dir` (relative name -> bytes), hidden staging dirs excluded.
std::map<std::string, std::vector<std::uint8_t>> snapshot(const fs::path& dir) {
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
        if (runCli({"batch", "--help"}, dir_ / "logs" / "help").status != 0)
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
        const fs::path cache = fs::path(HEADBOOTH_BINARY_DIR) / "tests" / "batch" / "fixtures";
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
std::string completeOutputProblem(const fs::path& output, const std::string& configHash,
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

// Acceptance 1 and 2: 12 sessions, two with a corrupt raw front image, one whose profile image
// is gone; `headbooth batch --jobs 2` with the real pipeline; then a rerun and `--force`.
TEST_F(batch_pipeline, TwelveFixtureSessionsThreeErrorsGalleryInChromiumRerunAndForce) {
    const auto t0 = Clock::now();
    auto sessions = storeSessions(12, {1, 2});
    ASSERT_EQ(sessions.size(), 12u);
    std::printf("12 sessions stored: %.1f s\n", secondsSince(t0));
    // (3) bit rot: same size, garbage instead of the PNG; (8) a PNG whose header survives but
    // whose image data is overwritten from the middle on (the decoder must notice).
    {
        const fs::path p = sessions[3].path / "front.png";
        const auto size = fs::file_size(p);
        std::ofstream(p, std::ios::binary | std::ios::trunc) << std::string(size, '\x5a');
    }
    {
        const fs::path p = sessions[8].path / "front.png";
        auto bytes = readBytes(p);
        for (std::size_t i = bytes.size() / 3; i < bytes.size(); ++i) bytes[i] = 0;
        std::ofstream(p, std::ios::binary | std::ios::trunc)
            .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    }
    fs::remove(sessions[5].path / "profile.png");
    const std::set<std::string> bad{sessions[3].id, sessions[5].id, sessions[8].id};
    const auto [version, hash] = versionAndHash("etc");

    const CliRun r = batch("etc", "first", {"--jobs", "2"});
    RecordProperty("first_run_seconds", std::to_string(r.seconds));
    std::printf("first run (12 sessions, --jobs 2): %.1f s\n", r.seconds);
    EXPECT_EQ(r.status, 1) << r.out << r.err;
    EXPECT_NE(r.out.find("9 processed"), std::string::npos) << r.out;
    for (const auto& id : bad) EXPECT_NE(r.out.find(id), std::string::npos) << r.out;

    const auto j = summary("first");
    ASSERT_TRUE(j.is_object()) << "no summary JSON";
    EXPECT_EQ(j["pipeline_version"], version);
    EXPECT_EQ(j["config_hash"], hash);
    EXPECT_EQ(j["counts"]["processed"], 9);
    EXPECT_EQ(j["counts"]["failed"], 2);
    EXPECT_EQ(j["counts"]["broken"], 1);
    EXPECT_EQ(j["sessions"].size(), 12u);
    auto byId = sessionsById(j);
    for (const int i : {3, 8}) {
        const auto& s = byId[sessions[i].id];
        EXPECT_EQ(s["outcome"], "failed") << s.dump();
        EXPECT_EQ(s["error_code"], "CorruptImage") << s.dump();
        EXPECT_NE(s["reason"].get<std::string>().find("front.png"), std::string::npos) << s.dump();
        // Recorded in the session too: output/ holds only the failure report.
        const auto report = nlohmann::json::parse(
            readText(sessions[i].path / "output" / "report.json"), nullptr, false);
        ASSERT_TRUE(report.is_object()) << sessions[i].id;
        EXPECT_EQ(report["error"]["code"], "CorruptImage");
        EXPECT_EQ(snapshot(sessions[i].path / "output").size(), 1u) << sessions[i].id;
    }
    {
        const auto& s = byId[sessions[5].id];
        EXPECT_EQ(s["outcome"], "broken") << s.dump();
        EXPECT_NE(s["reason"].get<std::string>().find("profile.png"), std::string::npos)
            << s.dump();
        // Reported, never touched: no output, the remaining raw files as they were.
        EXPECT_FALSE(fs::exists(sessions[5].path / "output"));
        EXPECT_TRUE(fs::exists(sessions[5].path / "front.png"));
        EXPECT_TRUE(fs::exists(sessions[5].path / "capture.json"));
    }
    std::map<std::string, fs::file_time_type> reportTimes;
    for (std::size_t i = 0; i < sessions.size(); ++i) {
        if (bad.count(sessions[i].id)) continue;
        EXPECT_EQ(byId[sessions[i].id]["outcome"], "processed") << sessions[i].id;
        EXPECT_EQ(completeOutputProblem(sessions[i].path / "output", hash, 256), "")
            << sessions[i].id;
        reportTimes[sessions[i].id] = fs::last_write_time(sessions[i].path / "output/report.json");
    }

    // The gallery: failed and broken first, one preview per processed session, and every
    // preview really loads in a browser.
    const fs::path gallery = dir_ / "reports" / "first" / "index.html";
    ASSERT_TRUE(fs::exists(gallery));
    const std::string html = readText(gallery);
    for (const auto& id : bad) EXPECT_LT(html.find(id), html.find(sessions[0].id)) << id;
    std::vector<std::pair<int, int>> expectedSizes;  // of each <img>, in page order
    const std::regex src(R"re(<img[^>]*src="([^"]+)")re");
    for (auto it = std::sregex_iterator(html.begin(), html.end(), src);
         it != std::sregex_iterator(); ++it) {
        auto img = core::readImage((gallery.parent_path() / (*it)[1].str()).string());
        ASSERT_TRUE(img.ok()) << (*it)[1].str();
        // Each card is the session's turntable contact sheet: 4×2 tiles of 320×240.
        EXPECT_NE((*it)[1].str().find("output/preview.png"), std::string::npos) << (*it)[1].str();
        EXPECT_EQ(img->width, 1280) << (*it)[1].str();
        EXPECT_EQ(img->height, 480) << (*it)[1].str();
        expectedSizes.emplace_back(img->width, img->height);
    }
    EXPECT_EQ(expectedSizes.size(), 9u) << "one preview per processed session";

    if (const std::string chromium = findChromium(); chromium.empty()) {
        ADD_FAILURE()
            << "chromium not installed (Debian package `chromium`, scripts/deps/batch.txt)";
    } else {
        // Same page in the same directory (same relative image paths), plus a script that
        // marks each <img> with its decoded size after the load event, and a control image that
        // does not exist (must read 0: the check can fail).
        std::string page = html;
        page.insert(page.rfind("</body>"),
                    "<img id=\"control\" alt=\"control\" src=\"does-not-exist.png\">"
                    "<script>window.addEventListener('load',function(){"
                    "for(const i of document.images){i.setAttribute('data-nw',String(i."
                    "naturalWidth));i.setAttribute('data-nh',String(i.naturalHeight));}"
                    "document.body.setAttribute('data-checked','yes');});</script>");
        const fs::path check = gallery.parent_path() / "check.html";
        std::ofstream(check) << page;
        fs::create_directories(dir_ / "chromium-profile");
        const CliRun c = [&] {
            const auto t0 = Clock::now();
            Child ch;
            ch.out = dir_ / "logs" / "chromium.out";
            ch.err = dir_ / "logs" / "chromium.err";
            const std::string cmd =
                "timeout 90 " + chromium +
                " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
                " --disable-background-networking --disable-component-update --disable-sync"
                " --virtual-time-budget=5000 --user-data-dir=" +
                (dir_ / "chromium-profile").string() + " --dump-dom file://" + check.string() +
                " >" + ch.out.string() + " 2>" + ch.err.string();
            CliRun res;
            const int st = std::system(cmd.c_str());
            res.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
            res.out = readText(ch.out);
            res.err = readText(ch.err);
            res.seconds = secondsSince(t0);
            return res;
        }();
        std::printf("chromium: %.1f s\n", c.seconds);
        ASSERT_EQ(c.status, 0) << "chromium failed: " << c.err;
        ASSERT_NE(c.out.find("data-checked=\"yes\""), std::string::npos) << c.out.substr(0, 2000);
        const std::regex tag(R"(<img[^>]*>)");
        const std::regex nw(R"re(data-nw="(\d+)")re"), nh(R"re(data-nh="(\d+)")re");
        std::size_t k = 0;
        int control = -1;
        for (auto it = std::sregex_iterator(c.out.begin(), c.out.end(), tag);
             it != std::sregex_iterator(); ++it) {
            const std::string t = it->str();
            std::smatch w, h;
            ASSERT_TRUE(std::regex_search(t, w, nw)) << t;
            ASSERT_TRUE(std::regex_search(t, h, nh)) << t;
            if (t.find("id=\"control\"") != std::string::npos) {
                control = std::stoi(w[1]);
                continue;
            }
            ASSERT_LT(k, expectedSizes.size()) << t;
            EXPECT_EQ(std::stoi(w[1]), expectedSizes[k].first) << "did not load: " << t;
            EXPECT_EQ(std::stoi(h[1]), expectedSizes[k].second) << t;
            ++k;
        }
        EXPECT_EQ(k, expectedSizes.size());
        EXPECT_EQ(control, 0) << "the missing control image must not count as loaded";
    }

    // Acceptance 2a: a rerun skips every processed session (their outputs untouched); the two
    // corrupt ones are tried again (a failed report is selected by default) and fail again at
    // decoding, the broken one is reported again.
    const CliRun again = batch("etc", "rerun", {"--jobs", "2"});
    RecordProperty("rerun_seconds", std::to_string(again.seconds));
    std::printf("rerun: %.1f s\n", again.seconds);
    EXPECT_EQ(again.status, 1) << again.out << again.err;
    const auto j2 = summary("rerun");
    EXPECT_EQ(j2["counts"]["processed"], 0);
    EXPECT_EQ(j2["counts"]["skipped"], 9);
    EXPECT_EQ(j2["counts"]["failed"], 2);
    EXPECT_EQ(j2["counts"]["broken"], 1);
    for (const auto& [id, t] : reportTimes)
        EXPECT_EQ(fs::last_write_time(root_ / id / "output/report.json"), t) << id;
    // Only-missing selects nothing at all here: no model is even loaded.
    const CliRun none = batch("etc", "only-missing", {"--jobs", "2", "--only-missing"});
    std::printf("rerun --only-missing: %.1f s\n", none.seconds);
    EXPECT_EQ(idsWithOutcome(summary("only-missing"), "processed").size(), 0u);

    // Acceptance 2b: --force redoes every readable session (here restricted with --session to
    // three good ones and one corrupt one, to keep the test short; selection is shared).
    std::vector<std::string> forced{"--jobs", "2", "--force"};
    const std::vector<std::string> forcedIds{sessions[0].id, sessions[1].id, sessions[2].id,
                                             sessions[3].id, sessions[5].id};
    for (const auto& id : forcedIds) forced.insert(forced.end(), {"--session", id});
    const CliRun f = batch("etc", "force", forced);
    std::printf("--force on 5 sessions: %.1f s\n", f.seconds);
    EXPECT_EQ(f.status, 1) << f.out << f.err;
    const auto j3 = summary("force");
    EXPECT_EQ(idsWithOutcome(j3, "processed"),
              (std::set<std::string>{sessions[0].id, sessions[1].id, sessions[2].id}));
    EXPECT_EQ(idsWithOutcome(j3, "failed"), (std::set<std::string>{sessions[3].id}));
    EXPECT_EQ(idsWithOutcome(j3, "broken"), (std::set<std::string>{sessions[5].id}));
    EXPECT_EQ(j3["sessions"].size(), 5u);
    for (int i : {0, 1, 2}) {
        EXPECT_NE(fs::last_write_time(sessions[i].path / "output/report.json"),
                  reportTimes[sessions[i].id])
            << "not redone: " << sessions[i].id;
        EXPECT_EQ(completeOutputProblem(sessions[i].path / "output", hash, 256), "");
    }
    EXPECT_EQ(fs::last_write_time(sessions[4].path / "output/report.json"),
              reportTimes[sessions[4].id]);
}

// Acceptance 3: SIGKILL `headbooth batch` at random moments, ten times, while it reprocesses
// sessions after a config change. After each kill every session has either its complete previous
// outputs (byte for byte) or complete new ones, never a mix; the next run finishes the rest.
//
// Two config generations: A (texture 256) and B (texture 512), so a published texture's edge
// tells which run wrote it. The runs go A -> B; whenever every session has reached the current
// target the target flips, so that every round has work to be killed in.
TEST_F(batch_pipeline, SigkillAtRandomMomentsNeverMixesOutputsAndTheNextRunFinishes) {
    auto sessions = storeSessions(4, {1, 2});
    const auto hashA = versionAndHash("etc").second;
    writeConfig("etc-b", 512);
    const auto hashB = versionAndHash("etc-b").second;
    ASSERT_NE(hashA, hashB);
    struct Generation {
        std::string etc, hash;
        int textureSize;
    };
    const Generation gens[2] = {{"etc", hashA, 256}, {"etc-b", hashB, 512}};

    const auto spawnedA = fs::file_time_type::clock::now();
    const CliRun first = batch("etc", "gen-a", {"--jobs", "2"});
    ASSERT_EQ(first.status, 0) << first.out << first.err;
    std::map<std::string, std::map<std::string, std::vector<std::uint8_t>>> previous;
    double firstPublish = first.seconds;
    for (const auto& s : sessions) {
        ASSERT_EQ(completeOutputProblem(s.path / "output", hashA, 256), "") << s.id;
        previous[s.id] = snapshot(s.path / "output");
        firstPublish = std::min(firstPublish,
                                std::chrono::duration<double>(
                                    fs::last_write_time(s.path / "output/report.json") - spawnedA)
                                    .count());
    }

    // Kill moments, measured on generation A's run: even rounds anywhere in a whole run (start,
    // model loading, sessions, publishing, summary), odd rounds in its processing phase (from
    // just before the first publish to the end), where a kill can hit a publish. B's larger
    // atlas makes its runs a little longer; a kill after a run ended is counted, not a failure.
    const unsigned seed = std::random_device{}();
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> anyMoment(0.0, first.seconds);
    std::uniform_real_distribution<double> processingMoment(std::max(0.0, firstPublish - 1.0),
                                                            first.seconds + 1.0);
    std::printf("kill test: seed %u; a whole run takes %.1f s, the first publish at %.1f s\n", seed,
                first.seconds, firstPublish);
    RecordProperty("kill_seed", std::to_string(seed));
    int target = 1, killedMidway = 0, renewedTotal = 0;
    auto atTarget = [&](const SessionInfo& s) {
        return completeOutputProblem(s.path / "output", gens[target].hash,
                                     gens[target].textureSize) == "";
    };
    for (int round = 0; round < 10; ++round) {
        if (std::all_of(sessions.begin(), sessions.end(), atTarget)) target = 1 - target;
        const Generation& g = gens[target];
        const double delay = round % 2 ? processingMoment(rng) : anyMoment(rng);
        const std::string name = "kill-" + std::to_string(round);
        const Child c = spawnCli(batchArgs(g.etc, name, {"--jobs", "2"}), dir_ / "logs" / name);
        ASSERT_GT(c.pid, 0);
        std::this_thread::sleep_for(std::chrono::duration<double>(delay));
        ::kill(c.pid, SIGKILL);
        const int st = waitChild(c);
        if (st == 128 + SIGKILL) ++killedMidway;
        int renewed = 0;
        for (const auto& s : sessions) {
            const fs::path out = s.path / "output";
            const auto now = snapshot(out);
            if (now == previous[s.id]) continue;
            EXPECT_EQ(completeOutputProblem(out, g.hash, g.textureSize), "")
                << "round " << round << " (SIGKILL after " << delay << " s, seed " << seed
                << "): " << s.id << " has neither its previous nor complete new outputs";
            previous[s.id] = now;  // the new complete outputs are "previous" from now on
            ++renewed;
        }
        renewedTotal += renewed;
        std::printf("round %d: texture %d, SIGKILL after %.2f s (%s), %d session(s) renewed\n",
                    round, g.textureSize, delay, st == 128 + SIGKILL ? "killed" : "it had finished",
                    renewed);
    }
    // A round after partial progress has less to do and may end before its kill; still, most
    // kills must land while the runner works (typically 6-9 of 10).
    EXPECT_GE(killedMidway, 3) << "the kills must land while the runner works";
    RecordProperty("kill_rounds_renewed", std::to_string(renewedTotal));

    // The next run does exactly what is left, nothing twice, and leaves no staging behind.
    std::set<std::string> left;
    for (const auto& s : sessions)
        if (!atTarget(s)) left.insert(s.id);
    const CliRun last = batch(gens[target].etc, "after-kills", {"--jobs", "2"});
    EXPECT_EQ(last.status, 0) << last.out << last.err;
    const auto j = summary("after-kills");
    EXPECT_EQ(idsWithOutcome(j, "processed"), left);
    EXPECT_EQ(j["counts"]["skipped"], int(sessions.size() - left.size()));
    for (const auto& s : sessions) {
        EXPECT_TRUE(atTarget(s)) << s.id;
        for (const auto& e : fs::directory_iterator(s.path))
            EXPECT_NE(e.path().filename().string().rfind(".output", 0), 0u)
                << "left behind: " << e.path();
    }
}

// Acceptance 3, the gentle stop: SIGTERM once the first session is published. The runner takes
// no new session, finishes (and publishes) the one in hand, writes its summary marked
// interrupted with what is left, and exits 0; the sessions not started are untouched.
TEST_F(batch_pipeline, SigtermFinishesTheSessionInHandAndLeavesTheRest) {
    auto sessions = storeSessions(4, {1, 2});
    const auto hash = versionAndHash("etc").second;
    const Child c = spawnCli(batchArgs("etc", "term", {"--jobs", "1"}), dir_ / "logs" / "term");
    ASSERT_GT(c.pid, 0);
    const auto t0 = Clock::now();
    auto anyPublished = [&] {
        for (const auto& s : sessions)
            if (fs::exists(s.path / "output" / "report.json")) return true;
        return false;
    };
    while (!anyPublished() && secondsSince(t0) < 120)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ASSERT_TRUE(anyPublished()) << "no session was published within 120 s";
    ::kill(c.pid, SIGTERM);
    EXPECT_EQ(waitChild(c), 0) << readText(c.err);
    const auto j = summary("term");
    ASSERT_TRUE(j.is_object()) << "no summary after SIGTERM";
    EXPECT_EQ(j["interrupted"], true);
    const auto processed = idsWithOutcome(j, "processed");
    std::printf("SIGTERM after the first publish: %zu processed, %d left\n", processed.size(),
                j["left"].get<int>());
    EXPECT_GE(processed.size(), 1u);
    EXPECT_LE(processed.size(), 2u) << "at most the published one and the one in hand";
    EXPECT_EQ(int(processed.size()) + j["left"].get<int>(), int(sessions.size()));
    for (const auto& s : sessions) {
        if (processed.count(s.id))
            EXPECT_EQ(completeOutputProblem(s.path / "output", hash, 256), "") << s.id;
        else
            EXPECT_FALSE(fs::exists(s.path / "output")) << s.id;
        for (const auto& e : fs::directory_iterator(s.path))
            EXPECT_NE(e.path().filename().string().rfind(".output", 0), 0u)
                << "left behind: " << e.path();
    }
}

// Acceptance 4: two `headbooth batch` processes started together on one root never process the
// same session; between them they process each exactly once.
TEST_F(batch_pipeline, TwoConcurrentCliRunnersNeverProcessTheSameSession) {
    auto sessions = storeSessions(6, {1, 2});
    const auto [version, hash] = versionAndHash("etc");
    const Child a = spawnCli(batchArgs("etc", "runner-a", {"--jobs", "1"}), dir_ / "logs" / "a");
    const Child b = spawnCli(batchArgs("etc", "runner-b", {"--jobs", "1"}), dir_ / "logs" / "b");
    ASSERT_GT(a.pid, 0);
    ASSERT_GT(b.pid, 0);
    EXPECT_EQ(waitChild(a), 0) << readText(a.err);
    EXPECT_EQ(waitChild(b), 0) << readText(b.err);
    const auto ja = summary("runner-a"), jb = summary("runner-b");
    const auto pa = idsWithOutcome(ja, "processed"), pb = idsWithOutcome(jb, "processed");
    std::printf("runner A processed %zu, runner B processed %zu\n", pa.size(), pb.size());
    std::set<std::string> both;
    for (const auto& id : pa)
        if (pb.count(id)) both.insert(id);
    EXPECT_TRUE(both.empty()) << "processed by both runners: " << *both.begin();
    EXPECT_EQ(pa.size() + pb.size(), sessions.size());
    // What a runner did not process, it saw locked by or already done by the other one.
    for (const auto& [mine, theirs, j] : {std::tuple{pa, pb, ja}, std::tuple{pb, pa, jb}})
        for (const auto& [id, s] : sessionsById(j))
            if (!mine.count(id)) {
                EXPECT_TRUE(theirs.count(id)) << id;
                EXPECT_TRUE(s["outcome"] == "locked" || s["outcome"] == "skipped") << s.dump();
            }
    for (const auto& s : sessions)
        EXPECT_EQ(completeOutputProblem(s.path / "output", hash, 256), "") << s.id;
}

}  // namespace
