#include <sys/wait.h>
#include <unistd.h>

#include <fstream>

#include <gtest/gtest.h>

#include "headbooth/booth/session_store.h"

using headbooth::Errc;

using namespace headbooth::booth;

namespace {

class SessionStoreTest : public ::testing::Test {
  protected:
    void SetUp() override {
        root_ = fs::temp_directory_path() /
                ("headbooth-store-" + std::to_string(::getpid()) + "-" +
                 ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(root_);
    }
    void TearDown() override { fs::remove_all(root_); }

    static std::vector<RawFile> pair() {
        return {{"front.png", std::vector<std::uint8_t>(1000, 7)},
                {"profile.png", std::vector<std::uint8_t>(800, 9)}};
    }
    static void writeText(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

    fs::path root_;
};

TEST_F(SessionStoreTest, CreateWritesRawFilesAndCaptureJson) {
    SessionStore store(root_);
    auto s = store.create(pair(), {{"camera", "fixture"}});
    ASSERT_TRUE(s.ok()) << s.error().message;
    EXPECT_EQ(s->state, SessionState::Captured);
    EXPECT_TRUE(fs::exists(s->path / "front.png"));
    EXPECT_EQ(fs::file_size(s->path / "profile.png"), 800u);
    EXPECT_EQ(s->capture["camera"], "fixture");
    EXPECT_EQ(s->capture["session_id"], s->id);
    EXPECT_TRUE(fs::is_empty(root_ / ".incoming"));
    auto all = store.scan();
    ASSERT_EQ(all.size(), 1u);
    EXPECT_EQ(all[0].id, s->id);
}

// A recorded capture time beyond what the clock holds (system_clock's 64-bit nanoseconds end in
// 2262) is ignored, not converted with an overflow: the session's age falls back to the
// directory's time. (Found by fuzz_batch_manifest; the sanitizer build runs this test.)
TEST_F(SessionStoreTest, CaptureTimeBeyondTheClockIsIgnored) {
    SessionStore store(root_);
    auto s = store.create(pair(), {});
    ASSERT_TRUE(s.ok()) << s.error().message;
    for (const std::int64_t unix : {std::int64_t{11766577599}, std::int64_t{-5}}) {
        nlohmann::json capture = s->capture;
        capture["created_unix"] = unix;
        writeText(s->path / "capture.json", capture.dump());
        auto again = store.open(s->id);
        ASSERT_TRUE(again.ok()) << again.error().message;
        EXPECT_EQ(again->state, SessionState::Captured) << again->problem;
        const auto age = std::chrono::system_clock::now() - again->created;
        EXPECT_LT(std::chrono::abs(age), std::chrono::hours(24)) << unix;
    }
}

TEST_F(SessionStoreTest, RejectsUnsafeFileNames) {
    SessionStore store(root_);
    auto r = store.create({{"../evil.png", {1, 2}}}, {});
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::BadCapture);
    EXPECT_TRUE(store.scan().empty());
}

TEST_F(SessionStoreTest, TruncatedOrMissingRawFileIsIncompleteNotDeleted) {
    SessionStore store(root_);
    auto s = store.create(pair(), {});
    ASSERT_TRUE(s.ok());
    fs::resize_file(s->path / "front.png", 10);
    auto again = store.open(s->id);
    ASSERT_TRUE(again.ok());
    EXPECT_EQ(again->state, SessionState::Incomplete);
    EXPECT_NE(again->problem.find("front.png"), std::string::npos);
    store.applyRetention({std::chrono::seconds(0), std::uintmax_t{0}});
    EXPECT_TRUE(fs::exists(s->path / "front.png"));
}

TEST_F(SessionStoreTest, PublishSwapsOutputsAtomically) {
    SessionStore store(root_);
    auto s = store.create(pair(), {});
    ASSERT_TRUE(s.ok());

    auto first = store.beginOutput(*s);
    ASSERT_TRUE(first.ok());
    writeText(*first / "head.glb", "v1");
    EXPECT_FALSE(store.publishOutput(*s, *first).ok());  // no report.json yet
    writeText(*first / "report.json", R"({"error": null, "pipeline_version": "1"})");
    ASSERT_TRUE(store.publishOutput(*s, *first).ok());
    EXPECT_EQ(store.open(s->id)->state, SessionState::Processed);

    auto second = store.beginOutput(*s);
    ASSERT_TRUE(second.ok());
    writeText(*second / "head.glb", "v2");
    writeText(*second / "report.json", R"({"error": {"code": "NoFace", "message": "no face"}})");
    ASSERT_TRUE(store.publishOutput(*s, *second).ok());
    auto now = store.open(s->id);
    EXPECT_EQ(now->state, SessionState::Failed);
    EXPECT_EQ(now->problem, "no face");
    std::ifstream in(s->path / "output" / "head.glb");
    std::string content;
    in >> content;
    EXPECT_EQ(content, "v2");
    for (const auto& e : fs::directory_iterator(s->path))
        EXPECT_NE(e.path().filename().string().rfind(".old-output-", 0), 0u);
}

TEST_F(SessionStoreTest, ScanRemovesStaleStagingAndRecoversCompleteIncoming) {
    SessionStore store(root_);
    auto s = store.create(pair(), {});
    ASSERT_TRUE(s.ok());
    auto staging = store.beginOutput(*s);
    ASSERT_TRUE(staging.ok());
    writeText(*staging / "half.glb", "x");
    // Simulate a crash after the raw files were durable but before the final rename.
    const fs::path moved = root_ / ".incoming" / s->path.filename();
    fs::rename(s->path, moved);
    EXPECT_TRUE(store.open(s->id).ok() == false);
    auto all = store.scan();
    ASSERT_EQ(all.size(), 1u);
    EXPECT_EQ(all[0].id, s->id);
    EXPECT_EQ(all[0].state, SessionState::Captured);
    EXPECT_FALSE(fs::exists(all[0].path / staging->filename()));
}

TEST_F(SessionStoreTest, LockIsExclusiveAcrossProcesses) {
    SessionStore store(root_);
    auto s = store.create(pair(), {});
    ASSERT_TRUE(s.ok());
    auto lock = SessionLock::tryAcquire(s->path);
    ASSERT_TRUE(lock.has_value());
    const pid_t child = ::fork();
    if (child == 0) _exit(SessionLock::tryAcquire(s->path).has_value() ? 1 : 0);
    int status = 0;
    ::waitpid(child, &status, 0);
    EXPECT_EQ(WEXITSTATUS(status), 0) << "a second process acquired a held lock";
    lock.reset();
    EXPECT_TRUE(SessionLock::tryAcquire(s->path).has_value());
}

TEST_F(SessionStoreTest, RetentionDeletesOnlyProcessedSessions) {
    SessionStore store(root_);
    const auto old = std::chrono::system_clock::now() - std::chrono::hours(24 * 40);
    auto processed = store.create(pair(), {}, old);
    auto captured = store.create(pair(), {}, old);
    ASSERT_TRUE(processed.ok() && captured.ok());
    auto out = store.beginOutput(*processed);
    writeText(*out / "report.json", R"({"error": null})");
    ASSERT_TRUE(store.publishOutput(*processed, *out).ok());
    auto removed = store.applyRetention({std::chrono::seconds(0), std::nullopt});
    ASSERT_EQ(removed.size(), 1u);
    EXPECT_EQ(removed[0], processed->id);
    EXPECT_TRUE(fs::exists(captured->path / "front.png"));
}

}  // namespace
