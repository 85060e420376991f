#include "headbooth/capture/v4l2_device.h"

#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>

namespace headbooth::capture {

namespace {
class SystemV4l2Device final : public V4l2Device {
  public:
    int open(const std::string& path, int flags) override { return ::open(path.c_str(), flags); }
    int close(int fd) override { return ::close(fd); }
    int ioctl(int fd, unsigned long request, void* arg) override {
        int rc;
        do {
            rc = ::ioctl(fd, request, arg);
        } while (rc == -1 && errno == EINTR);
        return rc;
    }
    void* mmap(std::size_t length, int prot, int flags, int fd, off_t offset) override {
        return ::mmap(nullptr, length, prot, flags, fd, offset);
    }
    int munmap(void* addr, std::size_t length) override { return ::munmap(addr, length); }
    int poll(pollfd* fds, nfds_t count, int timeoutMs) override {
        return ::poll(fds, count, timeoutMs);
    }
};
}  // namespace

std::shared_ptr<V4l2Device> systemV4l2Device() {
    static const auto device = std::make_shared<SystemV4l2Device>();
    return device;
}

}  // namespace headbooth::capture
