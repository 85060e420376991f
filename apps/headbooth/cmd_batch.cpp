// `headbooth batch`: unattended reprocessing of stored sessions (docs/batch.md).
//
// Thin over booth::BatchRunner: options and config defaults, the pipeline processor factory,
// signal handling (first SIGTERM/SIGINT finishes the sessions in hand, a second cancels them),
// progress style (bar on a terminal, plain lines under systemd), summary on stdout, exit status.
//
// The command exists only when the pipeline-backed SessionProcessor is part of the build: a
// batch command that could not run the real pipeline would only pretend to reprocess.
#if __has_include("headbooth/booth/pipeline_processor.h")

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <regex>
#include <thread>

#include "command.h"
#include "headbooth/booth/batch.h"
#include "headbooth/booth/pid_lock.h"
#include "headbooth/booth/pipeline_processor.h"
#include "headbooth/config/config.h"
#include "headbooth/pipeline/pipeline.h"

namespace headbooth::cli {
namespace {

namespace fs = std::filesystem;

struct BatchArgs {
    std::string root;
    int jobs = -1;  // -1: from config (batch.jobs)
    bool onlyMissing = false, onlyFailed = false, force = false;
    std::string since;
    std::vector<std::string> sessions;
    std::string shard = "1/1";
    std::string timeout;  // empty: from config (batch.session_timeout)
    std::string reportDir;
};

// Signals only count; a watcher thread turns counts into requestStop() calls, so the handler
// does nothing but an async-signal-safe atomic increment.
std::atomic<int> gSignals{0};
static_assert(std::atomic<int>::is_always_lock_free);
extern "C" void onStopSignal(int) {
    gSignals.fetch_add(1);
}

int usage(const std::string& message) {
    std::cerr << "headbooth batch: " << message << "\n";
    return kExitUsage;
}

void printSummary(const booth::BatchSummary& s) {
    std::cout << "headbooth batch: " << s.processed << " processed, " << s.skipped
              << " skipped (up to date), " << s.failed << " failed, " << s.broken
              << " broken captures, " << s.locked << " locked by another runner; " << std::fixed
              << std::setprecision(1) << s.seconds << " s"
              << (s.interrupted ? " (interrupted)" : "") << "\n";
    for (const auto& r : s.sessions)
        if (r.outcome == booth::Outcome::Failed || r.outcome == booth::Outcome::Broken)
            std::cout << "  " << booth::toString(r.outcome) << " " << r.id << ": "
                      << (r.errorCode ? errcName(*r.errorCode) + ": " : "") << r.reason << "\n";
    std::cout << "summary: " << s.summaryJson.string() << "\ngallery: " << s.galleryHtml.string()
              << "\n";
}

int runBatch(const BatchArgs& a, const Context& ctx) {
    if (a.onlyMissing + a.onlyFailed + a.force > 1)
        return usage("--only-missing, --only-failed and --force exclude each other");
    config::Loaded loaded;
    try {
        loaded = config::load(ctx.configPath);
    } catch (const config::ConfigError& e) {
        return usage(std::string("config: ") + e.what());
    }
    const config::Config& cfg = loaded.config;

    booth::BatchOptions o;
    o.root = a.root.empty() ? fs::path(cfg.storage.stateDir) / "sessions" : fs::path(a.root);
    if (!fs::is_directory(o.root))
        return usage("--root " + o.root.string() + ": not a directory of sessions");
    o.jobs = a.jobs >= 0 ? a.jobs : cfg.batch.jobs;
    o.onlyMissing = a.onlyMissing;
    o.onlyFailed = a.onlyFailed;
    o.force = a.force;
    if (!a.since.empty()) {
        static const std::regex kDate(R"(\d{4}-(0[1-9]|1[0-2])-(0[1-9]|[12]\d|3[01]))");
        if (!std::regex_match(a.since, kDate))
            return usage("--since '" + a.since + "': expected a date YYYY-MM-DD");
        o.since = a.since;
    }
    // A session id names a directory two levels under the root: anything else ("../../x")
    // is refused before the root is touched.
    static const std::regex kSessionId(R"(\d{4}-\d{2}-\d{2}/\d{6}-[0-9a-f]{6})");
    for (const std::string& id : a.sessions)
        if (!std::regex_match(id, kSessionId))
            return usage("--session '" + id +
                         "': not a session id (<YYYY-MM-DD>/<HHMMSS>-<6 hex digits>, e.g. "
                         "2026-12-24/120000-a1b2c3)");
    o.sessionIds = a.sessions;
    auto shard = booth::parseShard(a.shard);
    if (!shard) return usage(shard.error().message);
    o.shard = *shard;
    config::Duration timeout = cfg.batch.sessionTimeout;
    if (!a.timeout.empty()) {
        auto t = config::parseDuration(a.timeout);
        if (!t || t->count() <= 0)
            return usage("--timeout '" + a.timeout + "': expected a duration, e.g. 300s or 10min");
        timeout = *t;
    }
    o.sessionTimeout = std::max(std::chrono::seconds(1),
                                std::chrono::duration_cast<std::chrono::seconds>(timeout));
    o.reportDir = a.reportDir.empty() ? o.root : fs::path(a.reportDir);
    // The daemon holds this file with LOCK_EX while it serves a visitor: the same path as
    // booth::busyLockPath(config) in the daemon (next to its control socket).
    if (cfg.batch.yieldToBooth)
        o.boothBusyLock = fs::path(cfg.booth.controlSocket).parent_path() / "busy.lock";
    o.pipelineVersion = pipeline::pipelineVersion();
    o.configHash = pipeline::pipelineConfigHash(cfg.pipeline);
    o.progressBar = ::isatty(STDERR_FILENO) && std::getenv("JOURNAL_STREAM") == nullptr;

    // When there is work, load the models once up front so that a missing model is one clear
    // error, not one per session; that first processor goes to the first worker. A run with
    // nothing to do (the usual rerun) loads nothing.
    // The gallery shows each session's turntable contact sheet (preview.png).
    const booth::ProcessorOptions processorOptions{true};
    auto spare = std::make_shared<std::unique_ptr<booth::SessionProcessor>>();
    // One runner per report directory: two would write the same batch-*.json and index.html.
    // (Runners over one root with their own --report-dir are fine: sessions lock one by one.)
    std::error_code ec;
    fs::create_directories(o.reportDir, ec);
    auto reportLock = booth::PidLock::acquire(o.reportDir / ".batch.lock");
    if (!reportLock) {
        std::cerr << "headbooth batch: " << reportLock.error().code << ": "
                  << reportLock.error().message
                  << (reportLock.error().code == Errc::Busy
                          ? ": another headbooth batch is writing its report into " +
                                o.reportDir.string() + " (give this one its own --report-dir)"
                          : std::string())
                  << "\n";
        return kExitFailed;
    }
    bool anyWork = false;
    std::vector<std::string> unseen = a.sessions;
    for (const auto& s : booth::SessionStore(o.root).scan()) {
        std::erase(unseen, s.id);
        if (booth::needsWork(s, o)) anyWork = true;
    }
    if (!unseen.empty())
        return usage("--session " + unseen.front() + ": no such session under " +
                     o.root.string());
    if (anyWork) {
        auto first = booth::PipelineSessionProcessor::create(cfg.pipeline, processorOptions);
        if (!first) {
            std::cerr << "headbooth batch: cannot load the pipeline: " << first.error().code << ": "
                      << first.error().message << "\n";
            return kExitFailed;
        }
        *spare = std::move(*first);
    }
    auto spareMutex = std::make_shared<std::mutex>();
    booth::ProcessorFactory more = booth::pipelineProcessorFactory(cfg.pipeline, processorOptions);
    booth::ProcessorFactory factory = [spare, spareMutex,
                                       more]() -> std::unique_ptr<booth::SessionProcessor> {
        {
            std::lock_guard lock(*spareMutex);
            if (*spare) return std::move(*spare);
        }
        return more();
    };

    booth::BatchRunner runner(o, factory);
    struct sigaction sa {};
    sa.sa_handler = onStopSignal;
    sigemptyset(&sa.sa_mask);
    struct sigaction oldTerm {
    }, oldInt{};
    ::sigaction(SIGTERM, &sa, &oldTerm);
    ::sigaction(SIGINT, &sa, &oldInt);
    std::atomic<bool> finished{false};
    std::jthread watcher([&](const std::stop_token& halt) {
        int seen = 0;
        while (!finished && !halt.stop_requested()) {
            for (const int now = gSignals.load(); seen < now; ++seen) {
                std::cerr << (seen == 0 ? "headbooth batch: stop requested, finishing the "
                                          "sessions in hand (signal again to cancel them)\n"
                                        : "headbooth batch: cancelling the sessions in hand\n");
                runner.requestStop();
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
    });
    // The watcher is joined on every path out of here: an exception from the run must end
    // in a message and exit 1, never in std::terminate of a running thread.
    booth::BatchSummary summary;
    std::string failure;
    try {
        summary = runner.run();
    } catch (const std::exception& e) {
        failure = e.what();
    }
    finished = true;
    watcher.join();
    ::sigaction(SIGTERM, &oldTerm, nullptr);
    ::sigaction(SIGINT, &oldInt, nullptr);
    if (!failure.empty()) {
        std::cerr << "headbooth batch: Internal: the run stopped: " << failure << "\n";
        return kExitFailed;
    }

    printSummary(summary);
    return summary.anyFailed() ? kExitFailed : kExitOk;
}

const RegisterCommand kBatch("batch", order::kBatch, [](CLI::App& parent, Context& ctx) {
    auto args = std::make_shared<BatchArgs>();
    CLI::App* cmd = parent.add_subcommand(
        "batch",
        "Reprocess stored sessions that are unprocessed, failed, or from an older pipeline or "
        "config (docs/batch.md). Exit 0 when nothing failed, 1 otherwise.");
    cmd->add_option("--root", args->root, "Sessions root (default: <storage.state_dir>/sessions)");
    cmd->add_option("--jobs", args->jobs,
                    "Parallel sessions; 0 = one per core (default: batch.jobs)")
        ->check(CLI::Range(0, 256));
    cmd->add_flag("--only-missing", args->onlyMissing, "Only sessions without any report");
    cmd->add_flag("--only-failed", args->onlyFailed, "Only sessions whose last report failed");
    cmd->add_flag("--force", args->force, "Every session with a readable capture");
    cmd->add_option("--since", args->since,
                    "Only sessions captured on this day or later (YYYY-MM-DD)");
    cmd->add_option("--session", args->sessions,
                    "Only this session id (<date>/<time>-<hex>); repeatable");
    cmd->add_option("--shard", args->shard, "Take share K of N (stable hash of the session id)")
        ->capture_default_str();
    cmd->add_option("--timeout", args->timeout,
                    "Time limit per session, e.g. 5min (default: batch.session_timeout)");
    cmd->add_option("--report-dir", args->reportDir,
                    "Where batch-*.json and index.html go (default: the sessions root)");
    cmd->callback([args, &ctx] { ctx.exitCode = runBatch(*args, ctx); });
});

}  // namespace
}  // namespace headbooth::cli

#endif  // pipeline processor available
