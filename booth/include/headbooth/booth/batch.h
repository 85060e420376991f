#pragma once
// Unattended reprocessing of stored sessions (docs/architecture.md §8, `headbooth batch`).
//
// Selection: a session needs work when it is captured but has no report, its report carries an
// error, or its report names another pipeline version or config hash. Sessions whose raw files
// are missing or truncated are reported, never touched. Each session is processed under its
// SessionLock (two runners never clash), into a fresh staging directory that is swapped in only
// when complete (SessionStore::publishOutput); a failure never replaces earlier good outputs.
// Killed at any point, the next run finds every session either with its old or its new complete
// outputs and continues with what is still to do.

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "headbooth/booth/session_store.h"
#include "headbooth/result.h"

namespace headbooth::booth {

/// Cooperative cancellation for a session in hand: the processor polls it between stages.
struct CancelToken {
    std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max();
    const std::atomic<bool>* abort = nullptr;  ///< set on a second SIGTERM
    /// Optional: stage progress for the booth screen ("detect", 0.2); called on the worker.
    std::function<void(const std::string& stage, double fraction)> progress;
    void report(const std::string& stage, double fraction) const {
        if (progress) progress(stage, fraction);
    }
    bool cancelled() const {
        return (abort && abort->load()) || std::chrono::steady_clock::now() > deadline;
    }
};

/// Processes one session into `outputDir` (empty staging directory). It must write
/// `report.json` last — with `"error": null` on success or `{"code", "message"}` on failure —
/// and return the same outcome. One instance per worker thread (models loaded once per worker).
class SessionProcessor {
  public:
    virtual ~SessionProcessor() = default;
    virtual Result<void> process(const SessionInfo& session, const fs::path& outputDir,
                                 const CancelToken& cancel) = 0;
};
using ProcessorFactory = std::function<std::unique_ptr<SessionProcessor>()>;

struct Shard {
    int index = 1;  ///< K in K/N, 1-based
    int count = 1;  ///< N
};
/// Parses "K/N" (1 <= K <= N).
Result<Shard> parseShard(const std::string& text);
/// Stable shard membership from the session id (FNV-1a), the same on every machine.
bool inShard(const std::string& sessionId, const Shard& shard);

struct BatchOptions {
    fs::path root;                        ///< sessions root
    int jobs = 0;                         ///< workers; 0 = number of cores
    bool onlyMissing = false;             ///< only sessions without any report
    bool onlyFailed = false;              ///< only sessions whose report has an error
    bool force = false;                   ///< everything with a readable raw capture
    std::optional<std::string> since;     ///< "YYYY-MM-DD": sessions of that day or later
    std::vector<std::string> sessionIds;  ///< restrict to these ids
    Shard shard;
    std::chrono::seconds sessionTimeout{300};
    std::string pipelineVersion;  ///< current, compared with each report
    std::string configHash;       ///< current, compared with each report
    fs::path reportDir;           ///< where batch-*.json and index.html go (default: root)
    fs::path boothBusyLock;       ///< if set: wait while the booth daemon holds it (flock)
    bool progressBar = false;     ///< terminal progress bar instead of plain lines
    /// Where progress lines go (default: stderr); the progress bar always goes to stderr.
    std::function<void(const std::string&)> log;
};

enum class Outcome { Processed, Failed, Skipped, Locked, Broken };
const char* toString(Outcome o);

struct SessionResult {
    std::string id;
    Outcome outcome = Outcome::Skipped;
    std::string reason;  ///< why skipped / failed / broken; for processed, why it was selected
    std::optional<Errc> errorCode;  ///< failed / broken: the error's code
    double seconds = 0;
    nlohmann::json metrics;  ///< report.json "metrics", if any
    fs::path previewImage;   ///< contact sheet / preview inside the session, if any
};

struct BatchSummary {
    std::vector<SessionResult> sessions;
    int processed = 0, failed = 0, skipped = 0, locked = 0, broken = 0;
    double seconds = 0;
    bool interrupted = false;  ///< stopped early by SIGTERM/SIGINT
    fs::path summaryJson;
    fs::path galleryHtml;
    bool anyFailed() const { return failed > 0 || broken > 0; }
};

/// Why (or whether) a session needs work under `options`; empty when it does not.
std::optional<std::string> needsWork(const SessionInfo& session, const BatchOptions& options);

class BatchRunner {
  public:
    BatchRunner(BatchOptions options, ProcessorFactory factory);
    /// Runs to completion (or until requestStop) and writes the summary JSON and gallery.
    BatchSummary run();
    /// First call: finish sessions in hand, take no new ones. Second call: cancel those too.
    void requestStop();

  private:
    void log(const std::string& line);
    BatchOptions options_;
    ProcessorFactory factory_;
    std::atomic<bool> stop_{false};
    std::atomic<bool> abort_{false};
};

/// Writes the offline HTML gallery (failed sessions first) to `path`; images are referenced
/// relative to the gallery's directory.
Result<void> writeGallery(const fs::path& path, const BatchSummary& summary);

}  // namespace headbooth::booth
