#include "headbooth/pipeline/export/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>

namespace headbooth::pipeline::exporter {

namespace fs = std::filesystem;

namespace {

std::string errnoText(int err) {
    return std::strerror(err);
}

Error ioError(const std::string& path, const std::string& action, int err) {
    const Errc code =
        (err == ENOSPC || err == EDQUOT) ? Errc::DiskFull
        : (err == EACCES || err == EROFS || err == ENOENT || err == ENOTDIR || err == EPERM)
            ? Errc::NotWritable
            : Errc::WriteFailed;
    return makeError(code, path + ": " + action + ": " + errnoText(err));
}

std::string directoryOf(const std::string& path) {
    const fs::path parent = fs::path(path).parent_path();
    return parent.empty() ? std::string(".") : parent.string();
}

// fsync of the directory makes the rename itself durable (ext4/xfs need it after a crash).
void syncDirectory(const std::string& dir, const FileOps& ops) {
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return;
    ops.fsync(fd);
    ::close(fd);
}

// The umask without the set-and-restore race of umask(2): read once from /proc.
mode_t processUmask() {
    static const mode_t mask = [] {
        std::ifstream status("/proc/self/status");
        std::string line;
        while (std::getline(status, line))
            if (line.rfind("Umask:", 0) == 0)
                return static_cast<mode_t>(std::stoul(line.substr(6), nullptr, 8));
        return static_cast<mode_t>(022);
    }();
    return mask;
}

// Writes and fsyncs a fresh temporary in the directory of `target`; returns its path.
Result<std::string> writeTemp(const std::string& target, const std::uint8_t* bytes,
                              std::size_t size, const FileOps& ops) {
    const fs::path t(target);
    if (t.filename().empty()) return makeError(Errc::NotWritable, target + ": not a file name");
    std::string pattern =
        (fs::path(directoryOf(target)) / ("." + t.filename().string() + ".XXXXXX")).string();
    const int fd = ::mkstemp(pattern.data());
    if (fd < 0)
        return ioError(target, "cannot create a temporary file in " + directoryOf(target), errno);
    // mkstemp creates 0600; exports are meant to be shared like any file the user writes.
    ::fchmod(fd, 0666 & ~processUmask());
    std::size_t done = 0;
    while (done < size) {
        const long n = ops.write(fd, bytes + done, size - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            const int err = n < 0 ? errno : ENOSPC;  // a 0-byte write makes no progress: full
            ::close(fd);
            ::unlink(pattern.c_str());
            return ioError(target, "write failed", err);
        }
        done += static_cast<std::size_t>(n);
    }
    if (ops.fsync(fd) != 0) {
        const int err = errno;
        ::close(fd);
        ::unlink(pattern.c_str());
        return ioError(target, "fsync failed", err);
    }
    if (::close(fd) != 0) {
        const int err = errno;
        ::unlink(pattern.c_str());
        return ioError(target, "close failed", err);
    }
    return pattern;
}

}  // namespace

const FileOps& systemFileOps() {
    static const FileOps ops{
        [](int fd, const void* data, std::size_t size) -> long { return ::write(fd, data, size); },
        [](int fd) { return ::fsync(fd); },
        [](const char* from, const char* to) { return std::rename(from, to); },
    };
    return ops;
}

Result<void> writeFileAtomically(const std::string& path, const std::uint8_t* bytes,
                                 std::size_t size, const FileOps& ops) {
    AtomicFileSet set(ops);
    if (auto r = set.add(path, bytes, size); !r) return r;
    return set.commit();
}

Result<void> writeFileAtomically(const std::string& path, const std::string& text,
                                 const FileOps& ops) {
    return writeFileAtomically(path, reinterpret_cast<const std::uint8_t*>(text.data()),
                               text.size(), ops);
}

AtomicFileSet::~AtomicFileSet() {
    abort();
}

Result<void> AtomicFileSet::add(const std::string& path, const std::uint8_t* bytes,
                                std::size_t size) {
    auto temp = writeTemp(path, bytes, size, ops_);
    if (!temp) return temp.error();
    staged_.push_back({std::move(temp.value()), path});
    return {};
}

Result<void> AtomicFileSet::add(const std::string& path, const std::string& text) {
    return add(path, reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
}

Result<void> AtomicFileSet::commit() {
    std::set<std::string> dirs;
    for (std::size_t i = 0; i < staged_.size(); ++i) {
        if (ops_.rename(staged_[i].temp.c_str(), staged_[i].target.c_str()) != 0) {
            const int err = errno;
            // Files renamed so far are complete; the rest are dropped, so nothing partial shows.
            for (std::size_t j = i; j < staged_.size(); ++j) ::unlink(staged_[j].temp.c_str());
            const std::string target = staged_[i].target;
            staged_.clear();
            return ioError(target, "cannot rename into place", err);
        }
        dirs.insert(directoryOf(staged_[i].target));
    }
    staged_.clear();
    for (const auto& dir : dirs) syncDirectory(dir, ops_);
    return {};
}

void AtomicFileSet::abort() {
    for (const auto& s : staged_) ::unlink(s.temp.c_str());
    staged_.clear();
}

}  // namespace headbooth::pipeline::exporter
