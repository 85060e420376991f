#pragma once
// An exclusive flock(2) on a file that holds the holder's pid: one instance per directory (one
// daemon per state directory, one batch runner per report directory). The lock goes with the
// process (killed, it is released by the kernel); a stale file is harmless.

#include <filesystem>
#include <string>

#include "headbooth/result.h"
#include "headbooth/unique_fd.h"

namespace headbooth::booth {

/// Move-only: the lock is held by the descriptor's owner (headbooth/unique_fd.h) and released
/// when it closes.
class PidLock {
  public:
    /// Takes the lock on `path` without waiting: the file is created (0640, never through a
    /// symbolic link) and this process's pid written into it. Errors: "Busy" when another
    /// process holds it (the message names the path and the holder's pid, if it wrote one);
    /// "WriteFailed" when the file cannot be created.
    static Result<PidLock> acquire(const std::filesystem::path& path);
    /// The pid written into `path`, or 0 when there is none.
    static long holder(const std::filesystem::path& path);

  private:
    explicit PidLock(int fd) : fd_(fd) {}
    UniqueFd fd_;
};

}  // namespace headbooth::booth
