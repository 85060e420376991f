// Yielding to the booth: while the daemon holds its busy lock (LOCK_EX), a
// batch runner takes no new session; once released it goes on. A stop request while waiting
// ends the run with the sessions left for the next one. Also: a processor factory that cannot
// load its models fails the sessions with its reason instead of terminating the process.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <atomic>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "headbooth/booth/batch.h"

using namespace headbooth;
using namespace headbooth::booth;
using namespace std::chrono_literals;

namespace {

/// Counts calls and writes a minimal successful report.
class CountingProcessor : public SessionProcessor {
  public:
    explicit CountingProcessor(std::atomic<int>& n) : n_(n) {}
    Result<void> process(const SessionInfo&, const fs::path& out, const CancelToken&) override {
        ++n_;
        std::ofstream(out / "report.json")
            << R"({"pipeline_version":"v","config_hash":"h","error":null})";
        return {};
    }

  private:
    std::atomic<int>& n_;
};

class batch_yield : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() /
               ("headbooth-batch-yield-" + std::to_string(::getpid()) + "-" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir_);
        SessionStore store(dir_ / "sessions");
        for (int i = 0; i < 4; ++i)
            ASSERT_TRUE(store.create({{"front.png", {1}}, {"profile.png", {2}}}, {{"n", i}}).ok());
        lockFile_ = dir_ / "busy.lock";
        busyFd_ = ::open(lockFile_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
        ASSERT_GE(busyFd_, 0);
    }
    void TearDown() override {
        if (busyFd_ >= 0) ::close(busyFd_);
        fs::remove_all(dir_);
    }
    BatchOptions options() const {
        BatchOptions o;
        o.root = dir_ / "sessions";
        o.jobs = 2;
        o.pipelineVersion = "v";
        o.configHash = "h";
        o.reportDir = dir_ / "report";
        o.boothBusyLock = lockFile_;
        return o;
    }
    fs::path dir_, lockFile_;
    int busyFd_ = -1;
};

TEST_F(batch_yield, WaitsWhileTheBoothIsBusyThenContinues) {
    ASSERT_EQ(::flock(busyFd_, LOCK_EX), 0);  // the daemon serving a visitor
    std::atomic<int> calls{0};
    BatchRunner runner(options(), [&] { return std::make_unique<CountingProcessor>(calls); });
    BatchSummary summary;
    ::testing::internal::CaptureStderr();
    std::thread t([&] { summary = runner.run(); });
    std::this_thread::sleep_for(800ms);
    EXPECT_EQ(calls.load(), 0) << "processed while the booth was busy";
    ASSERT_EQ(::flock(busyFd_, LOCK_UN), 0);  // visitor done
    t.join();
    const std::string log = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(calls.load(), 4);
    EXPECT_EQ(summary.processed, 4);
    // The wait is reported, not a silent stall: when it starts, and when it ends.
    EXPECT_NE(log.find("waiting: the booth is serving a visitor (" + lockFile_.string() +
                       " is locked)"),
              std::string::npos)
        << log;
    EXPECT_NE(log.find("the booth is idle again after"), std::string::npos) << log;
    // A processed session records why it was selected.
    for (const auto& r : summary.sessions) EXPECT_EQ(r.reason, "not processed") << r.id;
}

TEST_F(batch_yield, StopWhileWaitingLeavesTheRestForTheNextRun) {
    ASSERT_EQ(::flock(busyFd_, LOCK_EX), 0);
    std::atomic<int> calls{0};
    BatchRunner runner(options(), [&] { return std::make_unique<CountingProcessor>(calls); });
    BatchSummary summary;
    std::thread t([&] { summary = runner.run(); });
    std::this_thread::sleep_for(300ms);
    runner.requestStop();  // SIGTERM during the wait
    t.join();
    EXPECT_EQ(calls.load(), 0);
    EXPECT_TRUE(summary.interrupted);
    EXPECT_FALSE(summary.anyFailed());
    ASSERT_EQ(::flock(busyFd_, LOCK_UN), 0);
    auto next =
        BatchRunner(options(), [&] { return std::make_unique<CountingProcessor>(calls); }).run();
    EXPECT_EQ(next.processed, 4);
}

TEST_F(batch_yield, FactoryThatThrowsFailsSessionsWithItsReason) {
    BatchOptions o = options();
    o.boothBusyLock.clear();
    BatchSummary summary = BatchRunner(o, []() -> std::unique_ptr<SessionProcessor> {
                               throw std::runtime_error("ModelMissing: no shape predictor");
                           }).run();
    EXPECT_EQ(summary.failed, 4);
    EXPECT_TRUE(summary.anyFailed());
    for (const auto& r : summary.sessions) {
        EXPECT_EQ(r.errorCode, "ProcessorUnavailable");
        EXPECT_NE(r.reason.find("no shape predictor"), std::string::npos) << r.reason;
    }
    // Nothing was recorded in the sessions: they are still due for the next run.
    for (const auto& s : SessionStore(dir_ / "sessions").scan())
        EXPECT_EQ(s.state, SessionState::Captured);
}

}  // namespace
