// Batch runner tests. The processor here does real, checkable work (decodes the raw images,
// writes a downscaled preview, a marker with a generation number, then report.json) so that
// corrupt inputs fail for real and half-written outputs would be detectable.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <random>
#include <set>
#include <thread>

#include <gtest/gtest.h>

#include "headbooth/booth/batch.h"
#include "headbooth/pipeline/core/image.h"

using namespace headbooth;
using namespace headbooth::booth;
namespace core = headbooth::pipeline::core;
using namespace std::chrono_literals;

namespace {

std::vector<std::uint8_t> readBytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

class ImageProcessor : public SessionProcessor {
  public:
    ImageProcessor(std::string generation, std::chrono::milliseconds delay, fs::path countFile = {})
        : generation_(std::move(generation)), delay_(delay), countFile_(std::move(countFile)) {}

    Result<void> process(const SessionInfo& s, const fs::path& out,
                         const CancelToken& cancel) override {
        if (!countFile_.empty()) {
            std::ofstream(countFile_, std::ios::app) << s.id << "\n";
        }
        nlohmann::json report = {
            {"pipeline_version", generation_}, {"config_hash", "h"}, {"error", nullptr}};
        auto fail = [&](const Error& e) -> Result<void> {
            report["error"] = {{"code", e.code}, {"message", e.message}};
            std::ofstream(out / "report.json") << report.dump();
            return e;
        };
        for (const char* name : {"front.png", "profile.png"}) {
            auto img = core::readImage((s.path / name).string());
            if (!img) return fail(img.error());
            // Write outputs in several steps so a kill can land between them.
            core::Image8 small(img->width / 2, img->height / 2, img->channels);
            if (auto w = core::writeImage((out / (std::string("small_") + name)).string(), small);
                !w)
                return fail(w.error());
            std::this_thread::sleep_for(delay_);
            if (cancel.cancelled()) return fail(makeError(Errc::Cancelled, "cancelled"));
        }
        std::ofstream(out / "generation.txt") << generation_;
        report["metrics"] = {{"size", 42}};
        std::ofstream(out / "report.json") << report.dump();
        return {};
    }

  private:
    std::string generation_;
    std::chrono::milliseconds delay_;
    fs::path countFile_;
};

class batch_runner : public ::testing::Test {
  protected:
    void SetUp() override {
        root_ = fs::temp_directory_path() /
                ("headbooth-batch-" + std::to_string(::getpid()) + "-" +
                 ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(root_);
        fs::create_directories(root_);
        core::Image8 img(64, 48, 3, 128);
        core::writeImage((root_ / "img.png").string(), img);
        png_ = readBytes(root_ / "img.png");
        fs::remove(root_ / "img.png");
    }
    void TearDown() override { fs::remove_all(root_); }

    std::vector<SessionInfo> makeSessions(int n) {
        SessionStore store(root_ / "sessions");
        std::vector<SessionInfo> out;
        for (int i = 0; i < n; ++i) {
            auto s = store.create({{"front.png", png_}, {"profile.png", png_}}, {{"n", i}});
            EXPECT_TRUE(s.ok());
            out.push_back(*s);
        }
        return out;
    }
    BatchOptions options(const std::string& generation = "g1") {
        BatchOptions o;
        o.root = root_ / "sessions";
        o.jobs = 2;
        o.pipelineVersion = generation;
        o.configHash = "h";
        o.reportDir = root_ / "reports";
        return o;
    }
    static ProcessorFactory factory(const std::string& gen, std::chrono::milliseconds delay = 0ms,
                                    fs::path count = {}) {
        return [=] { return std::make_unique<ImageProcessor>(gen, delay, count); };
    }

    fs::path root_;
    std::vector<std::uint8_t> png_;
};

TEST_F(batch_runner, ProcessesGoodSessionsRecordsFailuresAndWritesReports) {
    auto sessions = makeSessions(12);
    // Two corrupt raw images (right size, garbage bytes) and one capture without a profile.
    for (int i : {2, 7}) {
        std::vector<std::uint8_t> junk(png_.size(), 0x5a);
        std::ofstream(sessions[i].path / "front.png", std::ios::binary)
            .write(reinterpret_cast<char*>(junk.data()), static_cast<std::streamsize>(junk.size()));
    }
    fs::remove(sessions[10].path / "profile.png");

    BatchRunner runner(options(), factory("g1"));
    BatchSummary summary = runner.run();
    EXPECT_EQ(summary.processed, 9);
    EXPECT_EQ(summary.failed, 2);
    EXPECT_EQ(summary.broken, 1);
    EXPECT_TRUE(summary.anyFailed());
    std::set<std::string> bad;
    for (const auto& r : summary.sessions)
        if (r.outcome == Outcome::Failed || r.outcome == Outcome::Broken) bad.insert(r.id);
    EXPECT_EQ(bad, (std::set<std::string>{sessions[2].id, sessions[7].id, sessions[10].id}));
    // The failures are recorded in the sessions, the broken one is left untouched.
    SessionStore store(root_ / "sessions");
    EXPECT_EQ(store.open(sessions[2].id)->state, SessionState::Failed);
    EXPECT_EQ(store.open(sessions[10].id)->state, SessionState::Incomplete);
    EXPECT_TRUE(fs::exists(sessions[10].path / "front.png"));
    ASSERT_TRUE(fs::exists(summary.summaryJson));
    auto j = nlohmann::json::parse(std::ifstream(summary.summaryJson));
    EXPECT_EQ(j["counts"]["processed"], 9);
    ASSERT_TRUE(fs::exists(summary.galleryHtml));
    std::ifstream html(summary.galleryHtml);
    const std::string text{std::istreambuf_iterator<char>(html), {}};
    EXPECT_LT(text.find(sessions[2].id), text.find(sessions[0].id)) << "failed sessions come first";
}

TEST_F(batch_runner, RerunSkipsEverythingAndForceRedoes) {
    makeSessions(5);
    EXPECT_EQ(BatchRunner(options(), factory("g1")).run().processed, 5);
    auto again = BatchRunner(options(), factory("g1")).run();
    EXPECT_EQ(again.processed, 0);
    EXPECT_EQ(again.skipped, 5);
    auto o = options();
    o.force = true;
    EXPECT_EQ(BatchRunner(o, factory("g1")).run().processed, 5);
    // A new pipeline version makes everything due again.
    EXPECT_EQ(BatchRunner(options("g2"), factory("g2")).run().processed, 5);
}

TEST_F(batch_runner, FailureNeverReplacesGoodOutputs) {
    auto sessions = makeSessions(1);
    ASSERT_EQ(BatchRunner(options(), factory("g1")).run().processed, 1);
    std::vector<std::uint8_t> junk(png_.size(), 1);
    std::ofstream(sessions[0].path / "profile.png", std::ios::binary)
        .write(reinterpret_cast<char*>(junk.data()), static_cast<std::streamsize>(junk.size()));
    auto s = BatchRunner(options("g2"), factory("g2")).run();
    EXPECT_EQ(s.failed, 1);
    std::ifstream gen(sessions[0].path / "output" / "generation.txt");
    std::string g;
    gen >> g;
    EXPECT_EQ(g, "g1");
    EXPECT_TRUE(fs::exists(sessions[0].path / "last-batch-error.json"));
}

TEST_F(batch_runner, ShardsCoverEverySessionExactlyOnce) {
    auto sessions = makeSessions(12);
    std::multiset<std::string> seen;
    for (int k = 1; k <= 3; ++k) {
        auto o = options();
        o.shard = *parseShard(std::to_string(k) + "/3");
        for (const auto& r : BatchRunner(o, factory("g1")).run().sessions)
            if (r.outcome == Outcome::Processed) seen.insert(r.id);
    }
    EXPECT_EQ(seen.size(), 12u);
    for (const auto& s : sessions) EXPECT_EQ(seen.count(s.id), 1u) << s.id;
    EXPECT_FALSE(parseShard("0/3").ok());
    EXPECT_FALSE(parseShard("4/3").ok());
    EXPECT_FALSE(parseShard("x").ok());
}

TEST_F(batch_runner, ConcurrentRunnersNeverProcessTheSameSession) {
    makeSessions(10);
    const fs::path count = root_ / "count.txt";
    std::vector<std::thread> runners;
    for (int i = 0; i < 2; ++i)
        runners.emplace_back([&] { BatchRunner(options(), factory("g1", 20ms, count)).run(); });
    for (auto& t : runners) t.join();
    std::ifstream in(count);
    std::multiset<std::string> ids;
    for (std::string line; std::getline(in, line);) ids.insert(line);
    EXPECT_EQ(ids.size(), 10u) << "some session was processed twice or not at all";
    for (const auto& id : ids) EXPECT_EQ(ids.count(id), 1u) << id;
}

TEST_F(batch_runner, KilledAtRandomMomentsLeavesCompleteOutputsAndResumes) {
    auto sessions = makeSessions(6);
    ASSERT_EQ(BatchRunner(options("g1"), factory("g1")).run().processed, 6);
    std::mt19937 rng(7);
    for (int round = 0; round < 10; ++round) {
        const pid_t child = ::fork();
        if (child == 0) {
            BatchRunner(options("g2"), factory("g2", 15ms)).run();
            _exit(0);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5 + rng() % 120));
        ::kill(child, SIGKILL);
        int status = 0;
        ::waitpid(child, &status, 0);
        SessionStore store(root_ / "sessions");
        for (const auto& s : store.scan()) {
            ASSERT_EQ(s.state, SessionState::Processed) << s.id;
            const std::string gen = s.report.value("pipeline_version", "");
            std::ifstream g(s.path / "output" / "generation.txt");
            std::string marker;
            g >> marker;
            EXPECT_EQ(marker, gen) << s.id << ": outputs of two generations mixed";
            EXPECT_TRUE(fs::exists(s.path / "output" / "small_front.png"));
        }
    }
    auto finish = BatchRunner(options("g2"), factory("g2")).run();
    SessionStore store(root_ / "sessions");
    for (const auto& s : store.scan()) EXPECT_EQ(s.report.value("pipeline_version", ""), "g2");
    EXPECT_EQ(finish.failed, 0);
}

}  // namespace
