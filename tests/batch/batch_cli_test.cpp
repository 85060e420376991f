// `headbooth batch` through the CLI binary: usage errors, a rerun over up-to-date sessions that
// skips everything without loading a model, `--shard 1/3, 2/3, 3/3` covering every session
// exactly once, and the Slurm array recipe of docs/batch.md run as written. Skipped when the binary
// has no `batch` command (it is built only together with the pipeline-backed session processor, see
// docs/batch.md).
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <set>

#include <gtest/gtest.h>

#include "batch_test_util.h"
#include "headbooth/booth/batch.h"
#include "headbooth_test/paths.h"

using namespace headbooth;
using namespace headbooth::booth;
using namespace headbooth::booth::test;

namespace {

struct CliRun {
    int status = -1;  // exit status, -1 if not exited normally
    std::string out;
};

CliRun run(const std::string& args) {
    const CliResult r = runCli(args, {});
    return {r.status, r.out};
}

class batch_cli : public ::testing::Test {
  protected:
    void SetUp() override {
        if (::access(cliPath().c_str(), X_OK) != 0) GTEST_SKIP() << "no CLI at " << cliPath();
        if (run("batch --help").status != 0)
            GTEST_SKIP() << "`headbooth batch` is not in this build (needs the pipeline processor)";
        dir_ = fs::temp_directory_path() / ("headbooth-batch-cli-" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_ / "etc");
        fs::create_directories(dir_ / "sessions");
        // An empty config directory: the documented defaults, no dependence on /etc/headbooth.
        common_ = "--config " + (dir_ / "etc").string() + " batch --root " +
                  (dir_ / "sessions").string() + " --jobs 2";
    }
    void TearDown() override {
        if (!dir_.empty() && !HasFailure()) fs::remove_all(dir_);
    }

    /// `n` sessions already processed by this very build and config (report with the current
    /// pipeline_version and config_hash, learnt from a run that selects nothing).
    std::vector<SessionInfo> upToDateSessions(int n) {
        SessionStore store(dir_ / "sessions");
        std::vector<SessionInfo> out;
        for (int i = 0; i < n; ++i) {
            auto s =
                store.create({{"front.png", {1, 2, 3}}, {"profile.png", {4, 5, 6}}}, {{"n", i}});
            EXPECT_TRUE(s.ok());
            out.push_back(*s);
        }
        const CliRun probe =
            run(common_ + " --since 9999-12-31 --report-dir " + (dir_ / "probe").string());
        EXPECT_EQ(probe.status, 0) << probe.out;
        const auto j = latestSummary(dir_ / "probe");
        version_ = j.value("pipeline_version", "");
        hash_ = j.value("config_hash", "");
        EXPECT_FALSE(version_.empty());
        EXPECT_FALSE(hash_.empty());
        for (const auto& s : out) {
            auto staging = store.beginOutput(s);
            EXPECT_TRUE(staging.ok());
            std::ofstream(*staging / "report.json") << nlohmann::json{
                {"pipeline_version", version_},
                {"config_hash", hash_},
                {"error", nullptr}}.dump();
            EXPECT_TRUE(store.publishOutput(s, *staging).ok());
        }
        return out;
    }

    fs::path dir_;
    std::string common_;
    std::string version_, hash_;
};

TEST_F(batch_cli, UsageErrorsExit2) {
    EXPECT_EQ(run(common_ + " --shard 4/3").status, 2);
    EXPECT_EQ(run(common_ + " --shard 0/3").status, 2);
    EXPECT_EQ(run(common_ + " --since 2026-13-01").status, 2);
    EXPECT_EQ(run(common_ + " --only-missing --force").status, 2);
    EXPECT_EQ(run(common_ + " --timeout 5").status, 2) << "a duration needs a unit";
    EXPECT_EQ(
        run("--config " + (dir_ / "etc").string() + " batch --root " + (dir_ / "nope").string())
            .status,
        2);
}

TEST_F(batch_cli, RerunOfUpToDateSessionsSkipsEverything) {
    auto sessions = upToDateSessions(12);
    const CliRun r = run(common_ + " --report-dir " + (dir_ / "r").string());
    EXPECT_EQ(r.status, 0) << r.out;
    EXPECT_NE(r.out.find("0 processed, 12 skipped"), std::string::npos) << r.out;
    const auto j = latestSummary(dir_ / "r");
    EXPECT_EQ(j["counts"]["skipped"], 12);
    EXPECT_EQ(j["counts"]["processed"], 0);
    EXPECT_TRUE(fs::exists(dir_ / "r" / "index.html"));
}

TEST_F(batch_cli, ShardsThroughTheCliCoverEverySessionOnce) {
    auto sessions = upToDateSessions(12);
    std::multiset<std::string> seen;
    for (int k = 1; k <= 3; ++k) {
        const fs::path rep = dir_ / ("shard-" + std::to_string(k));
        const CliRun r =
            run(common_ + " --shard " + std::to_string(k) + "/3 --report-dir " + rep.string());
        EXPECT_EQ(r.status, 0) << r.out;
        const auto j = latestSummary(rep);
        EXPECT_EQ(j["shard"], std::to_string(k) + "/3");
        for (const auto& s : j["sessions"]) seen.insert(s["id"].get<std::string>());
    }
    EXPECT_EQ(seen.size(), 12u);
    for (const auto& s : sessions) EXPECT_EQ(seen.count(s.id), 1u) << s.id;
}

/// The sbatch script of docs/batch.md ("Scale-out: a Slurm array job"), character for character.
std::string documentedSbatchScript() {
    const std::string doc = readText(headbooth::test::sourceDir() / "docs/batch.md");
    const std::string begin = "```bash\n#!/bin/bash\n# headbooth-batch.sbatch";
    const auto b = doc.find(begin);
    if (b == std::string::npos) return {};
    const auto e = doc.find("```\n", b + begin.size());
    if (e == std::string::npos) return {};
    return doc.substr(b + 8, e - b - 8);
}

// Slurm cannot run here, so the script's command lines run as Slurm would run them: once per
// array index with the variables Slurm sets, under bash, with only the cluster's paths moved
// into a scratch directory. Every shard must report under reports/<job>/shard-<K> and the shards
// together must cover every session exactly once.
TEST_F(batch_cli, SlurmRecipeAsDocumentedCoversEverySessionOnce) {
    std::string script = documentedSbatchScript();
    ASSERT_FALSE(script.empty()) << "docs/batch.md lost its sbatch script";
    std::smatch m;
    ASSERT_TRUE(std::regex_search(script, m, std::regex(R"(#SBATCH --array=0-(\d+))")));
    const int tasks = std::stoi(m[1]) + 1;
    ASSERT_TRUE(std::regex_search(script, m, std::regex(R"(\nN=(\d+))")));
    EXPECT_EQ(std::stoi(m[1]), tasks) << "N must match --array";
    script = std::regex_replace(script, std::regex("/srv/headbooth/etc"), (dir_ / "etc").string());
    script = std::regex_replace(script, std::regex("/srv/headbooth/sessions"),
                                (dir_ / "sessions").string());
    script = std::regex_replace(script, std::regex("/srv/headbooth/reports"),
                                (dir_ / "reports").string());
    ASSERT_EQ(script.find("/srv/"), std::string::npos) << script;
    std::ofstream(dir_ / "headbooth-batch.sbatch") << script;
    fs::create_directories(dir_ / "reports");  // the doc's `mkdir -p` before sbatch

    auto sessions = upToDateSessions(12);
    const std::string path = fs::path(cliPath()).parent_path().string();
    std::multiset<std::string> seen;
    for (int i = 0; i < tasks; ++i) {
        const std::string cmd = "cd '" + dir_.string() + "' && env PATH='" + path +
                                "':\"$PATH\" SLURM_ARRAY_TASK_ID=" + std::to_string(i) +
                                " SLURM_ARRAY_JOB_ID=4242 SLURM_CPUS_PER_TASK=1 "
                                "bash headbooth-batch.sbatch > task.log 2>&1";
        const int st = std::system(cmd.c_str());
        ASSERT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << "array index " << i << ":\n"
                                                           << readText(dir_ / "task.log");
        const fs::path rep = dir_ / "reports" / "4242" / ("shard-" + std::to_string(i + 1));
        const auto j = latestSummary(rep);
        ASSERT_FALSE(j.is_null()) << "no summary in " << rep;
        EXPECT_EQ(j["shard"], std::to_string(i + 1) + "/" + std::to_string(tasks));
        for (const auto& s : j["sessions"]) seen.insert(s["id"].get<std::string>());
    }
    EXPECT_EQ(seen.size(), sessions.size());
    for (const auto& s : sessions) EXPECT_EQ(seen.count(s.id), 1u) << s.id;
}

}  // namespace
