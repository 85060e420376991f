#include "headbooth/booth/session_store.h"

#include <fcntl.h>
#include <stdio.h>  // renameat2, RENAME_EXCHANGE (glibc >= 2.28)
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <fstream>
#include <random>
#include <sstream>

#include "headbooth/utf8.h"

namespace headbooth::booth {

namespace {

using json = nlohmann::json;

constexpr const char* kIncoming = ".incoming";
constexpr const char* kOutput = "output";
constexpr const char* kOutputStagingPrefix = ".output-";
constexpr const char* kOutputOldPrefix = ".old-output-";
// Visitors' photos and outputs: readable by the booth's group only.
constexpr mode_t kFileMode = 0640;
constexpr mode_t kDirMode = 0750;
constexpr std::uintmax_t kMaxCaptureJson = 1 << 20;
constexpr std::uintmax_t kMaxReportJson = 64 << 20;

Error ioError(const fs::path& path, int err, const std::string& what) {
    const bool full = err == ENOSPC || err == EDQUOT;
    return makeError(full ? Errc::DiskFull : Errc::WriteFailed,
                     path.string() + ": " + what + ": " + std::strerror(err) +
                         (full ? " (the disk is full; stored sessions are kept intact)" : ""));
}

// Unique-enough session suffix: 6 hex digits from a random device, retried on collision.
std::string randomHex(std::size_t digits) {
    static thread_local std::mt19937_64 rng{std::random_device{}()};
    static const char* hex = "0123456789abcdef";
    std::string s;
    for (std::size_t i = 0; i < digits; ++i) s += hex[rng() & 15];
    return s;
}

std::string formatTime(std::chrono::system_clock::time_point when, const char* fmt) {
    const std::time_t t = std::chrono::system_clock::to_time_t(when);
    std::tm tm{};
    localtime_r(&t, &tm);
    char buf[64];
    std::strftime(buf, sizeof buf, fmt, &tm);
    return buf;
}

bool validName(const std::string& name) {
    return !name.empty() && name.find('/') == std::string::npos && name[0] != '.' &&
           name != kOutput && name != "capture.json";
}

bool isSymlink(const fs::path& p) {
    std::error_code ec;
    return fs::is_symlink(fs::symlink_status(p, ec));
}

/// A session's JSON file: a regular file (never a link, FIFO or device: a FIFO would stall the
/// scan) of at most `maxBytes`. Null with `problem` set when it cannot be used.
nlohmann::json readJson(const fs::path& path, std::uintmax_t maxBytes, std::string& problem) {
    const std::string name = path.filename().string();
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOFOLLOW | O_CLOEXEC | O_NOCTTY);
    if (fd < 0) {
        const int err = errno;
        problem = err == ENOENT  ? name + " is missing"
                  : err == ELOOP ? name + " is a symbolic link (not followed)"
                                 : name + " cannot be read: " + std::strerror(err);
        return nullptr;
    }
    struct stat st {};
    std::string text;
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        problem = name + " is not a regular file";
    } else if (static_cast<std::uintmax_t>(st.st_size) > maxBytes) {
        problem = name + " is larger than " + std::to_string(maxBytes >> 20) + " MiB";
    } else {
        char buf[16384];
        for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) != 0;) {
            if (n < 0 && errno == EINTR) continue;
            if (n < 0) {
                problem = name + " cannot be read: " + std::strerror(errno);
                break;
            }
            text.append(buf, static_cast<std::size_t>(n));
            if (text.size() > maxBytes) break;
        }
    }
    ::close(fd);
    if (!problem.empty()) return nullptr;
    try {
        return nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) {
        // The parser quotes the offending bytes, which need not be UTF-8.
        problem = validUtf8(name + " is not valid JSON: " + e.what());
        return nullptr;
    }
}

/// mkdir with the store's mode; an existing directory (not a link) is fine.
Result<void> makeDirectory(const fs::path& dir) {
    if (::mkdir(dir.c_str(), kDirMode) == 0) return {};
    const int err = errno;
    struct stat st {};
    if (err == EEXIST && ::lstat(dir.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) return {};
    if (err == EEXIST)
        return makeError(Errc::WriteFailed, dir.string() + " exists and is not a directory");
    return ioError(dir, err, "cannot create");
}

std::uintmax_t directoryBytes(const fs::path& dir) {
    std::uintmax_t total = 0;
    std::error_code ec;
    for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::end(it);
         it.increment(ec))
        if (it->is_regular_file(ec)) total += it->file_size(ec);
    return total;
}

}  // namespace

const char* toString(SessionState s) {
    switch (s) {
        case SessionState::Incomplete:
            return "incomplete";
        case SessionState::Captured:
            return "captured";
        case SessionState::Processed:
            return "processed";
        case SessionState::Failed:
            return "failed";
    }
    return "?";
}

Result<void> syncDirectory(const fs::path& dir) {
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return ioError(dir, errno, "cannot open directory");
    const int rc = ::fsync(fd);
    const int err = errno;
    ::close(fd);
    if (rc != 0) return ioError(dir, err, "fsync of directory failed");
    return {};
}

Result<void> writeFileDurably(const fs::path& path, const void* data, std::size_t size) {
    const fs::path tmp = path.parent_path() / ("." + path.filename().string() + ".tmp");
    // A fresh file, never through a link someone placed under the temp name.
    ::unlink(tmp.c_str());
    const int fd =
        ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, kFileMode);
    if (fd < 0) return ioError(tmp, errno, "cannot create");
    const auto* p = static_cast<const std::uint8_t*>(data);
    std::size_t left = size;
    while (left > 0) {
        const ssize_t n = ::write(fd, p, left);
        if (n < 0) {
            if (errno == EINTR) continue;
            const int err = errno;
            ::close(fd);
            ::unlink(tmp.c_str());
            return ioError(path, err, "write failed");
        }
        p += n;
        left -= static_cast<std::size_t>(n);
    }
    if (::fsync(fd) != 0) {
        const int err = errno;
        ::close(fd);
        ::unlink(tmp.c_str());
        return ioError(path, err, "fsync failed");
    }
    ::close(fd);
    if (::rename(tmp.c_str(), path.c_str()) != 0) {
        const int err = errno;
        ::unlink(tmp.c_str());
        return ioError(path, err, "rename into place failed");
    }
    return syncDirectory(path.parent_path());
}

Result<void> writeFileDurably(const fs::path& path, const std::string& text) {
    return writeFileDurably(path, text.data(), text.size());
}

SessionStore::SessionStore(fs::path root) : root_(fs::absolute(std::move(root))) {}

Result<SessionInfo> SessionStore::create(const std::vector<RawFile>& files, nlohmann::json capture,
                                         std::chrono::system_clock::time_point when) {
    if (files.empty()) return makeError(Errc::BadCapture, "a capture needs at least one image");
    for (const RawFile& f : files)
        if (!validName(f.name))
            return makeError(Errc::BadCapture, "invalid raw file name '" + f.name + "'");
    std::error_code ec;
    fs::create_directories(root_, ec);
    if (ec) return ioError(root_, ec.value(), "cannot create");
    const fs::path incoming = root_ / kIncoming;
    if (auto r = makeDirectory(incoming); !r) return r.error();

    const std::string date = formatTime(when, "%Y-%m-%d");
    const fs::path dateDir = root_ / date;
    if (auto r = makeDirectory(dateDir); !r) return r.error();

    std::string name;
    for (int attempt = 0; attempt < 16; ++attempt) {
        name = formatTime(when, "%H%M%S") + "-" + randomHex(6);
        if (!fs::exists(dateDir / name) && !fs::exists(incoming / name)) break;
        name.clear();
    }
    if (name.empty()) return makeError(Errc::WriteFailed, "could not find a free session name");
    const fs::path staging = incoming / name;
    if (::mkdir(staging.c_str(), kDirMode) != 0) return ioError(staging, errno, "cannot create");
    auto fail = [&](Error e) {
        std::error_code ignore;
        fs::remove_all(staging, ignore);
        return e;
    };

    nlohmann::json fileList = nlohmann::json::array();
    for (const RawFile& f : files) {
        if (auto r = writeFileDurably(staging / f.name, f.bytes.data(), f.bytes.size()); !r)
            return fail(r.error());
        fileList.push_back({{"name", f.name}, {"bytes", f.bytes.size()}});
    }
    const std::string id = date + "/" + name;
    capture["session_id"] = id;
    capture["created"] = formatTime(when, "%Y-%m-%dT%H:%M:%S%z");
    capture["created_unix"] =
        std::chrono::duration_cast<std::chrono::seconds>(when.time_since_epoch()).count();
    capture["files"] = fileList;
    if (auto r = writeFileDurably(staging / "capture.json", capture.dump(2) + "\n"); !r)
        return fail(r.error());
    if (::rename(staging.c_str(), (dateDir / name).c_str()) != 0)
        return fail(ioError(dateDir / name, errno, "cannot move the session into place"));
    if (auto r = syncDirectory(dateDir); !r) return r.error();
    if (auto r = syncDirectory(incoming); !r) return r.error();
    return inspect(dateDir / name, id);
}

SessionInfo SessionStore::inspect(const fs::path& dir, const std::string& id) const {
    SessionInfo s;
    s.id = id;
    s.path = dir;
    s.bytes = directoryBytes(dir);
    std::error_code ec;
    const auto mtime = fs::last_write_time(dir, ec);
    if (!ec)
        s.created = std::chrono::time_point_cast<std::chrono::system_clock::duration>(
            mtime - fs::file_time_type::clock::now() + std::chrono::system_clock::now());
    std::string problem;
    if (isSymlink(dir)) {
        // The store never follows a link out of its root (a link's target may be anything).
        s.state = SessionState::Incomplete;
        s.problem = "the session directory is a symbolic link (not followed)";
        return s;
    }
    s.capture = readJson(dir / "capture.json", kMaxCaptureJson, problem);
    if (!s.capture.is_null() && !s.capture.is_object()) {
        s.capture = nullptr;
        problem = "capture.json is not a JSON object";
    }
    // The capture time, when recorded, is the session's age (the directory's mtime changes
    // whenever outputs are published).
    // (Only counts the clock can hold: system_clock counts nanoseconds in 64 bits, up to 2262.)
    const std::int64_t maxUnix =
        std::chrono::duration_cast<std::chrono::seconds>(
            std::chrono::system_clock::time_point::max().time_since_epoch())
            .count();
    if (s.capture.is_object() && s.capture.contains("created_unix") &&
        s.capture["created_unix"].is_number_integer() &&
        s.capture["created_unix"].get<std::int64_t>() >= 0 &&
        s.capture["created_unix"].get<std::int64_t>() < maxUnix)
        s.created = std::chrono::system_clock::time_point(
            std::chrono::seconds(s.capture["created_unix"].get<std::int64_t>()));
    if (s.capture.is_null()) {
        s.state = SessionState::Incomplete;
        s.problem = problem;
        return s;
    }
    if (s.capture.contains("files") && s.capture["files"].is_array()) {
        for (const auto& f : s.capture["files"]) {
            const std::string name = f.is_object() && f.contains("name") && f["name"].is_string()
                                         ? f["name"].get<std::string>()
                                         : std::string();
            const auto expected = f.is_object() && f.contains("bytes") &&
                                          f["bytes"].is_number_unsigned()
                                      ? f["bytes"].get<std::uintmax_t>()
                                      : std::uintmax_t{0};
            const fs::path p = dir / name;
            if (!validName(name)) {
                s.state = SessionState::Incomplete;
                s.problem = "capture.json lists a raw file '" + validUtf8(name) +
                            "' that is not a plain file name of the session";
                return s;
            }
            const fs::file_status type = fs::symlink_status(p, ec);
            if (fs::is_symlink(type)) {
                s.state = SessionState::Incomplete;
                s.problem = "raw file " + name + " is a symbolic link (not followed)";
                return s;
            }
            if (!fs::is_regular_file(type)) {
                s.state = SessionState::Incomplete;
                s.problem = "raw file " + name + " is missing";
                return s;
            }
            if (fs::file_size(p, ec) != expected) {
                s.state = SessionState::Incomplete;
                s.problem = "raw file " + name + " has the wrong size (truncated?)";
                return s;
            }
        }
    }
    const fs::path report = dir / kOutput / "report.json";
    if (isSymlink(dir / kOutput)) {
        s.state = SessionState::Incomplete;
        s.problem = "output is a symbolic link (not followed)";
        return s;
    }
    if (!fs::exists(fs::symlink_status(report, ec))) {
        s.state = SessionState::Captured;
        return s;
    }
    s.report = readJson(report, kMaxReportJson, problem);
    if (!s.report.is_null() && !s.report.is_object()) {
        s.report = nullptr;
        problem = "report.json is not a JSON object";
    }
    if (s.report.is_null()) {
        s.state = SessionState::Failed;
        s.problem = problem;
    } else if (s.report.contains("error") && !s.report["error"].is_null()) {
        s.state = SessionState::Failed;
        const json& error = s.report["error"];
        s.problem = error.is_object() && error.contains("message") && error["message"].is_string()
                        ? error["message"].get<std::string>()
                        : error.dump(-1, ' ', false, json::error_handler_t::replace);
    } else {
        s.state = SessionState::Processed;
    }
    return s;
}

Result<SessionInfo> SessionStore::open(const std::string& idOrPath) const {
    fs::path dir = idOrPath;
    std::error_code ec;
    if (!fs::is_directory(fs::symlink_status(dir, ec))) dir = root_ / idOrPath;
    const std::string shown = validUtf8(idOrPath);
    if (!fs::is_directory(fs::symlink_status(dir, ec)))
        return makeError(Errc::NotFound,
                         "no session '" + shown + "' under " + root_.string() +
                             (isSymlink(dir) ? " (a symbolic link, not followed)" : ""));
    // Inside the root, resolved: no "..", no linked date directory on the way.
    dir = fs::absolute(dir).lexically_normal();
    const fs::path real = fs::canonical(dir, ec);
    const fs::path realRoot = fs::canonical(root_, ec);
    if (ec || real.parent_path().parent_path() != realRoot)
        return makeError(Errc::NotFound,
                         "'" + shown + "' is not a session inside " + root_.string());
    const std::string id = dir.parent_path().filename().string() + "/" + dir.filename().string();
    return inspect(dir, id);
}

void SessionStore::recoverIncoming() const {
    // A crash between the last fsync and the final rename leaves a complete capture in
    // .incoming: move it into place. Anything else there older than an hour is a capture that
    // never became durable (no capture.json) and is removed.
    std::error_code ec;
    const fs::path incoming = root_ / kIncoming;
    if (!fs::is_directory(fs::symlink_status(incoming, ec))) return;
    for (const auto& e : fs::directory_iterator(incoming, ec)) {
        if (!e.is_directory(ec) || e.is_symlink(ec)) continue;
        const SessionInfo s = inspect(e.path(), e.path().filename().string());
        const std::string id = jsonString(s.capture, "session_id");
        const auto slash = id.find('/');
        // The date part names a directory of the root ("..", "a/b" or ".x" do not).
        if (s.state != SessionState::Incomplete && slash != std::string::npos &&
            validName(id.substr(0, slash)) &&
            id.substr(slash + 1) == e.path().filename().string()) {
            const fs::path dateDir = root_ / id.substr(0, slash);
            if (!makeDirectory(dateDir)) continue;
            if (::rename(e.path().c_str(), (dateDir / e.path().filename()).c_str()) == 0)
                syncDirectory(dateDir);
            continue;
        }
        const auto age = fs::file_time_type::clock::now() - fs::last_write_time(e.path(), ec);
        if (!ec && age > std::chrono::hours(1)) fs::remove_all(e.path(), ec);
    }
}

std::vector<SessionInfo> SessionStore::scan() const {
    std::vector<SessionInfo> out;
    std::error_code ec;
    if (!fs::is_directory(root_, ec)) return out;
    recoverIncoming();
    // Directories and links to directories: a link is reported (as an incomplete session that
    // is never touched), not followed.
    auto subdirectories = [](const fs::path& dir) {
        std::vector<fs::path> out;
        std::error_code ec;
        for (auto it = fs::directory_iterator(dir, ec); !ec && it != fs::directory_iterator();
             it.increment(ec))
            if (it->path().filename().string()[0] != '.' && it->is_directory(ec))
                out.push_back(it->path());
        std::sort(out.begin(), out.end());
        return out;
    };
    for (const fs::path& date : subdirectories(root_)) {
        if (isSymlink(date)) {
            SessionInfo s;
            s.id = date.filename().string();
            s.path = date;
            s.problem = "the date directory is a symbolic link (not followed)";
            out.push_back(std::move(s));
            continue;
        }
        for (const fs::path& dir : subdirectories(date)) {
            const std::string id = date.filename().string() + "/" + dir.filename().string();
            if (isSymlink(dir)) {
                out.push_back(inspect(dir, id));
                continue;
            }
            // Hidden output directories belong to a writer that died (or is still running and
            // holds the lock): only remove them when nobody holds the session lock.
            if (auto lock = SessionLock::tryAcquire(dir)) {
                for (const auto& e : fs::directory_iterator(dir, ec)) {
                    const std::string n = e.path().filename().string();
                    if (e.is_directory(ec) && !e.is_symlink(ec) &&
                        (n.rfind(kOutputStagingPrefix, 0) == 0 ||
                                             n.rfind(kOutputOldPrefix, 0) == 0))
                        fs::remove_all(e.path(), ec);
                }
            }
            out.push_back(inspect(dir, id));
        }
    }
    return out;
}

Result<fs::path> SessionStore::beginOutput(const SessionInfo& session) const {
    const fs::path staging = session.path / (std::string(kOutputStagingPrefix) + randomHex(8));
    if (::mkdir(staging.c_str(), kDirMode) != 0)
        return ioError(staging, errno, "cannot create output directory");
    return staging;
}

Result<void> SessionStore::publishOutput(const SessionInfo& session,
                                         const fs::path& staging) const {
    std::error_code ec;
    if (!fs::exists(staging / "report.json", ec))
        return makeError(Errc::BadOutput,
                         staging.string() + ": report.json missing; not publishing");
    // Processors write with ordinary streams: make every output file durable before the swap,
    // so that after a power cut a published output/ never holds empty or torn files; and
    // readable by the booth's group only, whatever the process umask.
    for (auto it = fs::recursive_directory_iterator(staging, ec); !ec && it != fs::end(it);
         it.increment(ec)) {
        if (it->is_symlink(ec)) continue;
        if (it->is_directory(ec)) {
            ::chmod(it->path().c_str(), kDirMode);
            if (auto r = syncDirectory(it->path()); !r) return r;
            continue;
        }
        if (!it->is_regular_file(ec)) continue;
        const int fd = ::open(it->path().c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
        if (fd < 0) return ioError(it->path(), errno, "cannot open for fsync");
        ::fchmod(fd, kFileMode);
        const int rc = ::fsync(fd);
        const int err = errno;
        ::close(fd);
        if (rc != 0) return ioError(it->path(), err, "fsync failed");
    }
    ::chmod(staging.c_str(), kDirMode);
    if (auto r = syncDirectory(staging); !r) return r;
    const fs::path target = session.path / kOutput;
    if (!fs::exists(target, ec)) {
        if (::rename(staging.c_str(), target.c_str()) != 0)
            return ioError(target, errno, "cannot publish outputs");
        return syncDirectory(session.path);
    }
    if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) != 0)
        return ioError(target, errno, "cannot swap outputs");
    if (auto r = syncDirectory(session.path); !r) return r;
    // `staging` now holds the previous outputs: rename to an "old" name first so a crash during
    // removal is recognisable, then delete.
    const fs::path old = session.path / (std::string(kOutputOldPrefix) + randomHex(8));
    if (::rename(staging.c_str(), old.c_str()) == 0) fs::remove_all(old, ec);
    return {};
}

void SessionStore::abandonOutput(const fs::path& staging) const {
    std::error_code ec;
    fs::remove_all(staging, ec);
}

std::vector<std::string> SessionStore::applyRetention(
    const Retention& retention, std::chrono::system_clock::time_point now) const {
    std::vector<std::string> removed;
    auto sessions = scan();
    std::uintmax_t total = 0;
    for (const auto& s : sessions) total += s.bytes;
    for (const SessionInfo& s : sessions) {  // oldest first
        if (s.state != SessionState::Processed) continue;
        const bool tooOld = retention.maxAge && now - s.created > *retention.maxAge;
        const bool tooBig = retention.maxBytes && total > *retention.maxBytes;
        if (!tooOld && !tooBig) continue;
        auto lock = SessionLock::tryAcquire(s.path);
        if (!lock) continue;  // being processed right now
        std::error_code ec;
        fs::remove_all(s.path, ec);
        if (ec) continue;
        total -= std::min(total, s.bytes);
        removed.push_back(s.id);
    }
    return removed;
}

std::optional<SessionLock> SessionLock::tryAcquire(const fs::path& sessionDir) {
    const fs::path path = sessionDir / ".lock";
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, kFileMode);
    if (fd < 0) return std::nullopt;
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
        ::close(fd);
        return std::nullopt;
    }
    return SessionLock(fd);
}

}  // namespace headbooth::booth
