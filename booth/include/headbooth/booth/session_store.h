#pragma once
// Durable storage of booth sessions (docs/architecture.md §8).
//
// Layout under the sessions root:
//   <root>/<YYYY-MM-DD>/<HHMMSS>-<id>/          one session (id: 6 lowercase hex digits)
//       capture.json, front.*, profile.*, ...   raw capture, written first and durably
//       output/                                 outputs of the last successful publish,
//           report.json, head.glb, ...          report.json is always the last file in
//       .lock                                   flock(2) target for processing
//   <root>/.incoming/                           sessions being written (never scanned)
//   <root>/<date>/<session>/.output-*/          outputs being written (never read)
//
// Durability: every raw file goes to a temp name, is fsynced, renamed, and its directory
// fsynced; a session directory appears under its final name only once all its raw files are
// durable (create in .incoming, then rename). Outputs are written to a fresh hidden directory
// and swapped with `output/` by one renameat2(RENAME_EXCHANGE), so readers see either the old
// complete outputs or the new complete ones, never a mix. A crash at any point leaves at worst
// a hidden temp directory that the next scan removes, or a complete capture in .incoming
// that the next scan moves into place.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "headbooth/result.h"
#include "headbooth/unique_fd.h"

namespace headbooth::booth {

namespace fs = std::filesystem;

enum class SessionState {
    Incomplete,  ///< raw capture missing or unreadable (never deleted automatically)
    Captured,    ///< raw capture durable, no outputs yet
    Processed,   ///< output/report.json present with error == null
    Failed,      ///< output/report.json present with an error
};
const char* toString(SessionState s);

/// One raw file of a capture: its name inside the session (e.g. "front.jpg") and its bytes.
struct RawFile {
    std::string name;
    std::vector<std::uint8_t> bytes;
};

struct SessionInfo {
    std::string id;  ///< "<YYYY-MM-DD>/<HHMMSS>-<hex>", unique within the root
    fs::path path;   ///< absolute session directory
    SessionState state = SessionState::Incomplete;
    std::string problem;       ///< why Incomplete / Failed (operator sentence)
    nlohmann::json capture;    ///< capture.json (null if unreadable)
    nlohmann::json report;     ///< output/report.json (null if absent or unreadable)
    std::uintmax_t bytes = 0;  ///< total size on disk
    std::chrono::system_clock::time_point created;
};

class SessionStore {
  public:
    explicit SessionStore(fs::path root);

    const fs::path& root() const { return root_; }

    /// Stores a new capture durably and returns its session. `capture` becomes capture.json
    /// (the store adds "session_id" and "created"). Files named in `capture["files"]` must be
    /// present in `files`. Errors: "DiskFull", "WriteFailed", "BadCapture".
    Result<SessionInfo> create(
        const std::vector<RawFile>& files, nlohmann::json capture,
        std::chrono::system_clock::time_point when = std::chrono::system_clock::now());

    /// Reads one session by id or path.
    Result<SessionInfo> open(const std::string& idOrPath) const;

    /// All sessions, oldest first. Removes stale hidden temp directories left by crashes.
    std::vector<SessionInfo> scan() const;

    /// A directory to write new outputs into (inside the session, hidden, unique).
    Result<fs::path> beginOutput(const SessionInfo& session) const;
    /// Makes the outputs in `staging` the session's `output/` atomically (report.json must be
    /// among them, written last by the caller). The previous outputs are removed afterwards.
    Result<void> publishOutput(const SessionInfo& session, const fs::path& staging) const;
    /// Drops a staging directory that will not be published.
    void abandonOutput(const fs::path& staging) const;

    struct Retention {
        std::optional<std::chrono::seconds> maxAge;
        std::optional<std::uintmax_t> maxBytes;
    };
    /// Deletes the oldest *processed* sessions beyond the limits; unprocessed (captured, failed,
    /// incomplete) sessions are never deleted. Returns the ids removed.
    std::vector<std::string> applyRetention(
        const Retention& retention,
        std::chrono::system_clock::time_point now = std::chrono::system_clock::now()) const;

  private:
    SessionInfo inspect(const fs::path& dir, const std::string& id) const;
    void recoverIncoming() const;
    fs::path root_;
};

/// Exclusive, non-blocking flock(2) on a session's .lock file; released on destruction. Two
/// processes (or two machines on a shared file system with working flock) never hold it at once.
/// Move-only: the lock is held by the descriptor's owner (headbooth/unique_fd.h).
class SessionLock {
  public:
    static std::optional<SessionLock> tryAcquire(const fs::path& sessionDir);

  private:
    explicit SessionLock(int fd) : fd_(fd) {}
    UniqueFd fd_;
};

/// `object[key]` when `object` is an object and that member a string, else "" (session files
/// are untrusted: nlohmann's value() throws on any other shape).
inline std::string jsonString(const nlohmann::json& object, const char* key) {
    if (!object.is_object()) return {};
    const auto it = object.find(key);
    return it != object.end() && it->is_string() ? it->get<std::string>() : std::string();
}

/// Durable file write: temp file in the same directory, write, fsync, rename, fsync directory.
/// Errors: "DiskFull" (ENOSPC/EDQUOT) or "WriteFailed", naming the path.
Result<void> writeFileDurably(const fs::path& path, const void* data, std::size_t size);
Result<void> writeFileDurably(const fs::path& path, const std::string& text);
/// fsync a directory so that renames inside it survive a power cut.
Result<void> syncDirectory(const fs::path& dir);

}  // namespace headbooth::booth
