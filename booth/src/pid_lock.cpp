#include "headbooth/booth/pid_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace headbooth::booth {

long PidLock::holder(const std::filesystem::path& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return 0;
    char buf[32] = {};
    const ssize_t n = ::read(fd, buf, sizeof buf - 1);
    ::close(fd);
    if (n <= 0) return 0;
    char* end = nullptr;
    const long pid = std::strtol(buf, &end, 10);
    return pid > 0 && (*end == '\n' || *end == '\0') ? pid : 0;
}

Result<PidLock> PidLock::acquire(const std::filesystem::path& path) {
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0640);
    if (fd < 0)
        return makeError(Errc::WriteFailed,
                         path.string() + ": cannot create the lock file: " + std::strerror(errno));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
        const int err = errno;
        ::close(fd);
        if (err != EWOULDBLOCK)
            return makeError(Errc::WriteFailed,
                             path.string() + ": cannot lock: " + std::strerror(err));
        const long pid = holder(path);
        return makeError(Errc::Busy, path.string() + " is held by " +
                                         (pid > 0 ? "pid " + std::to_string(pid)
                                                  : std::string("another process")));
    }
    const std::string text = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, text.data(), text.size(), 0) < 0) {
        const int err = errno;
        ::close(fd);
        return makeError(Errc::WriteFailed,
                         path.string() + ": cannot write the pid: " + std::strerror(err));
    }
    return PidLock(fd);
}

}  // namespace headbooth::booth
