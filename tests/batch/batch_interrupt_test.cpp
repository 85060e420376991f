// `headbooth batch` end to end, interrupted: SIGKILL at random moments, SIGTERM, and two
// runners on one root. The kill test uses a second config generation at texture size 512, so
// that a published texture's edge tells which run wrote it.

#include "batch_pipeline_fixture.h"

using namespace headbooth;
using namespace headbooth::booth;
using namespace headbooth::booth::test;
using namespace std::chrono_literals;

namespace {

// SIGKILL `headbooth batch` at random moments, ten times, while it reprocesses sessions after a
// config change. After each kill every session has either its complete previous outputs (byte for
// byte) or complete new ones, never a mix; the next run finishes the rest.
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

// The gentle stop: SIGTERM once the first session is published. The runner takes no new session,
// finishes (and publishes) the one in hand, writes its summary marked interrupted with what is
// left, and exits 0; the sessions not started are untouched.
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

// Two `headbooth batch` processes started together on one root never process the same session;
// between them they process each exactly once.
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
