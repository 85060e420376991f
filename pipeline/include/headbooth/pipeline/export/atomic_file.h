#pragma once
// Crash- and reader-safe file output: every file is written to a temporary name in the target
// directory, fsync'ed, then renamed over the final name, and the directory is fsync'ed. A reader
// therefore sees either the old file, or the complete new one — never half a file — and a failed
// write (full disk, unwritable directory) leaves nothing under the final name.
//
// AtomicFileSet stages several files (head.obj + head.mtl + texture.jpg) and renames them only
// when all were written, so a multi-file export fails as a whole.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "headbooth/result.h"

namespace headbooth::pipeline::exporter {

/// The system calls the writer uses, replaceable in tests to inject ENOSPC, EIO or a failed
/// rename. Each has POSIX semantics (return -1 and set errno on failure).
struct FileOps {
    std::function<long(int fd, const void* data, std::size_t size)> write;
    std::function<int(int fd)> fsync;
    std::function<int(const char* from, const char* to)> rename;
};

/// The real system calls.
const FileOps& systemFileOps();

/// Writes `bytes` to `path` atomically. Errors (the message names the path and errno text):
/// "NotWritable" (directory missing or not writable), "DiskFull" (ENOSPC/EDQUOT), "WriteFailed".
Result<void> writeFileAtomically(const std::string& path, const std::uint8_t* bytes,
                                 std::size_t size, const FileOps& ops = systemFileOps());
Result<void> writeFileAtomically(const std::string& path, const std::string& text,
                                 const FileOps& ops = systemFileOps());

/// Stages files to temporaries; commit() renames them into place in the order they were added
/// (add dependencies such as textures first). Destroying an uncommitted set removes its
/// temporaries.
class AtomicFileSet {
  public:
    explicit AtomicFileSet(const FileOps& ops = systemFileOps()) : ops_(ops) {}
    ~AtomicFileSet();
    AtomicFileSet(const AtomicFileSet&) = delete;
    AtomicFileSet& operator=(const AtomicFileSet&) = delete;

    /// Writes and fsyncs a temporary next to `path`. Same errors as writeFileAtomically.
    Result<void> add(const std::string& path, const std::uint8_t* bytes, std::size_t size);
    Result<void> add(const std::string& path, const std::string& text);
    /// Renames all staged files into place and fsyncs their directories.
    Result<void> commit();
    /// Removes all temporaries (also done by the destructor).
    void abort();

  private:
    struct Staged {
        std::string temp;
        std::string target;
    };
    FileOps ops_;
    std::vector<Staged> staged_;
};

}  // namespace headbooth::pipeline::exporter
