// `headbooth batch` on session data nobody vetted, through the CLI binary: manifests and
// directory names that are not UTF-8, symbolic links out of the sessions root (session, date
// directory, raw file, a manifest naming "../"), `--session` ids that are not ids, a second
// runner on the same report directory, and the modes of what the store creates. Each asserts
// the exit code and message, that nothing outside the root is written or deleted, no crash.
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <map>

#include <gtest/gtest.h>

#include "batch_test_util.h"
#include "headbooth/booth/pid_lock.h"
#include "headbooth/booth/session_store.h"
#include "headbooth/utf8.h"

using namespace headbooth;
using namespace headbooth::booth;
using namespace headbooth::booth::test;

namespace {

/// Every path under `dir` with its size and mtime: what "nothing written there" compares.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
    std::map<std::string, std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
        struct stat st {};
        ::lstat(e.path().c_str(), &st);
        out[e.path().string()] = std::to_string(st.st_size) + "@" +
                                 std::to_string(st.st_mtim.tv_sec) + "." +
                                 std::to_string(st.st_mtim.tv_nsec);
    }
    return out;
}

void writeFile(const fs::path& p, const std::string& bytes) {
    fs::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << bytes;
}

class batch_hostile : public ::testing::Test {
  protected:
    void SetUp() override {
        if (::access(cliPath().c_str(), X_OK) != 0) GTEST_SKIP() << "no CLI at " << cliPath();
        dir_ = fs::temp_directory_path() /
               ("headbooth-batch-hostile-" + std::to_string(::getpid()) + "-" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir_);
        fs::create_directories(dir_ / "etc");
        fs::create_directories(root());
        if (runCli("batch --help", dir_).status != 0)
            GTEST_SKIP() << "`headbooth batch` is not in this build (needs the pipeline processor)";
    }
    void TearDown() override {
        if (!dir_.empty() && !HasFailure()) fs::remove_all(dir_);
    }
    fs::path root() const { return dir_ / "sessions"; }
    CliResult batch(const std::string& extra = "") const {
        return runCli("--config '" + (dir_ / "etc").string() + "' batch --root '" +
                          root().string() + "' --jobs 1 " + extra,
                      dir_);
    }
    fs::path dir_;
};

TEST_F(batch_hostile, SessionDataThatIsNotUtf8IsReportedBrokenNotACrash) {
    writeFile(root() / "2026-12-24" / "120000-abcdef" / "capture.json", "\xff");
    // A session directory whose name is not UTF-8 (and so not an id), without a manifest.
    fs::create_directories(root() / "2026-12-24" / "120000-\xff\xfe");
    for (int round = 0; round < 2; ++round) {  // a later run over the same root as well
        const CliResult r = batch();
        EXPECT_EQ(r.status, 1) << "round " << round << "\n" << r.out << r.err;
        EXPECT_NE(r.out.find("0 processed, 0 skipped (up to date), 0 failed, 2 broken"),
                  std::string::npos)
            << r.out;
        EXPECT_NE(r.out.find("capture.json is not valid JSON"), std::string::npos) << r.out;
        EXPECT_NE(r.out.find("capture.json is missing"), std::string::npos) << r.out;
        const nlohmann::json j = latestSummary(root());
        ASSERT_TRUE(j.is_object()) << "no summary JSON";
        EXPECT_EQ(j["counts"]["broken"], 2);
        bool replaced = false;
        for (const auto& s : j["sessions"])
            replaced |= s["id"].get<std::string>() == "2026-12-24/120000-\xEF\xBF\xBD\xEF\xBF\xBD";
        EXPECT_TRUE(replaced) << j.dump();
        const std::string html = readText(root() / "index.html");
        EXPECT_NE(html.find("2 broken captures"), std::string::npos);
        EXPECT_EQ(firstInvalidUtf8(html), std::string::npos) << "the gallery is not UTF-8";
    }
}

TEST_F(batch_hostile, SymlinksOutOfTheRootAreNeverFollowed) {
    const fs::path elsewhere = dir_ / "elsewhere";
    // A complete, processable-looking session outside the root, linked in as a session and,
    // through a linked date directory, as another.
    const std::string manifest =
        R"({"files":[{"name":"front.png","bytes":3},{"name":"profile.png","bytes":3}],)"
        R"("images":{"front":"front.png","profile":"profile.png"}})";
    for (const char* d : {"sess", "dates/120000-bbbbbb"}) {
        writeFile(elsewhere / d / "capture.json", manifest);
        writeFile(elsewhere / d / "front.png", "abc");
        writeFile(elsewhere / d / "profile.png", "def");
    }
    writeFile(elsewhere / "secret.png", "abc");
    fs::create_directories(root() / "2026-12-24");
    fs::create_directory_symlink(elsewhere / "sess", root() / "2026-12-24" / "120000-aaaaaa");
    fs::create_directory_symlink(elsewhere / "dates", root() / "2026-12-25");
    // Raw files: a link to a file outside, and a manifest naming a path that climbs out.
    const fs::path linked = root() / "2026-12-24" / "120001-cccccc";
    writeFile(linked / "capture.json", manifest);
    writeFile(linked / "profile.png", "def");
    fs::create_symlink(elsewhere / "secret.png", linked / "front.png");
    writeFile(root() / "2026-12-24" / "120002-dddddd" / "capture.json",
              R"({"files":[{"name":"../../../elsewhere/secret.png","bytes":3}]})");
    const auto before = snapshot(elsewhere);

    for (const std::string extra : {"", "--force"}) {
        const CliResult r = batch(extra);
        EXPECT_EQ(r.status, 1) << r.out << r.err;
        EXPECT_NE(r.out.find("0 processed, 0 skipped (up to date), 0 failed, 4 broken"),
                  std::string::npos)
            << r.out;
        const auto says = [&](const std::string& line) {
            EXPECT_NE(r.out.find(line), std::string::npos) << line << "\n" << r.out;
        };
        says(
            "2026-12-24/120000-aaaaaa: BrokenCapture: the session directory is a symbolic link "
            "(not followed)");
        says("2026-12-25: BrokenCapture: the date directory is a symbolic link");
        says("raw file front.png is a symbolic link (not followed)");
        says("lists a raw file '../../../elsewhere/secret.png' that is not a plain file name");
    }
    EXPECT_EQ(snapshot(elsewhere), before) << "something was written or deleted outside the root";
    EXPECT_FALSE(fs::exists(elsewhere / "sess" / ".lock"));
    EXPECT_TRUE(fs::is_symlink(root() / "2026-12-24" / "120000-aaaaaa")) << "the link was removed";
}

TEST_F(batch_hostile, SessionIdsAreValidated) {
    const CliResult bad = batch("--session ../../x");
    EXPECT_EQ(bad.status, 2) << bad.out << bad.err;
    EXPECT_NE(bad.err.find("--session '../../x': not a session id"), std::string::npos) << bad.err;
    const CliResult absent = batch("--session 2026-12-24/120000-a1b2c3");
    EXPECT_EQ(absent.status, 2) << absent.out << absent.err;
    EXPECT_NE(absent.err.find("--session 2026-12-24/120000-a1b2c3: no such session under " +
                              root().string()),
              std::string::npos)
        << absent.err;
    EXPECT_FALSE(fs::exists(dir_ / "x"));
}

TEST_F(batch_hostile, ASecondRunnerOnTheSameReportDirectoryRefusesNamingTheFirst) {
    // This process plays the first runner.
    auto first = PidLock::acquire(root() / ".batch.lock");
    ASSERT_TRUE(first.ok()) << first.error().message;
    const CliResult r = batch();
    EXPECT_EQ(r.status, 1) << r.out << r.err;
    EXPECT_NE(r.err.find("Busy: " + (root() / ".batch.lock").string() + " is held by pid " +
                         std::to_string(::getpid()) +
                         ": another headbooth batch is writing its report into " + root().string()),
              std::string::npos)
        << r.err;
    EXPECT_FALSE(fs::exists(root() / "index.html")) << "the second runner wrote a report";
    // Its own report directory is fine.
    const CliResult other = batch("--report-dir '" + (dir_ / "other").string() + "'");
    EXPECT_EQ(other.status, 0) << other.out << other.err;
    EXPECT_TRUE(fs::exists(dir_ / "other" / "index.html"));
}

TEST_F(batch_hostile, TheStoreCreatesGroupOnlyFilesAndDirectories) {
    const mode_t old = ::umask(022);  // the usual login umask: the store must not rely on 027
    SessionStore store(root());
    auto s = store.create({{"front.png", {1, 2, 3}}, {"profile.png", {4, 5, 6}}}, {{"n", 1}});
    ::umask(old);
    ASSERT_TRUE(s.ok()) << s.error().message;
    auto modeOf = [](const fs::path& p) {
        struct stat st {};
        ::lstat(p.c_str(), &st);
        return st.st_mode & 07777;
    };
    EXPECT_EQ(modeOf(s->path), 0750u);
    EXPECT_EQ(modeOf(s->path.parent_path()), 0750u);
    EXPECT_EQ(modeOf(s->path / "front.png"), 0640u);
    EXPECT_EQ(modeOf(s->path / "capture.json"), 0640u);
    auto staging = store.beginOutput(*s);
    ASSERT_TRUE(staging.ok());
    fs::create_directory(*staging / "sub");
    std::ofstream(*staging / "sub" / "x.txt") << "x";
    std::ofstream(*staging / "report.json") << R"({"error":null})";
    ASSERT_TRUE(store.publishOutput(*s, *staging).ok());
    EXPECT_EQ(modeOf(s->path / "output"), 0750u);
    EXPECT_EQ(modeOf(s->path / "output" / "sub"), 0750u);
    EXPECT_EQ(modeOf(s->path / "output" / "report.json"), 0640u);
    EXPECT_EQ(modeOf(s->path / "output" / "sub" / "x.txt"), 0640u);
}

}  // namespace
