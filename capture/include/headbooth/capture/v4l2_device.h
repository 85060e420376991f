#pragma once
// The thin seam under the V4L2 backend: every open/ioctl/mmap/munmap/poll/close goes through a
// V4l2Device, so a test double can play a driver (formats, buffers, a stall, a vanished device).
// Calls follow the kernel convention: -1 (MAP_FAILED for mmap) with errno set on failure.

#include <poll.h>
#include <sys/types.h>

#include <cstddef>
#include <memory>
#include <string>

#include "headbooth/unique_fd.h"

namespace headbooth::capture {

class V4l2Device {
  public:
    virtual ~V4l2Device() = default;
    virtual int open(const std::string& path, int flags) = 0;
    virtual int close(int fd) = 0;
    virtual int ioctl(int fd, unsigned long request, void* arg) = 0;
    virtual void* mmap(std::size_t length, int prot, int flags, int fd, off_t offset) = 0;
    virtual int munmap(void* addr, std::size_t length) = 0;
    virtual int poll(pollfd* fds, nfds_t count, int timeoutMs) = 0;
};

/// The real kernel (retries ioctl on EINTR).
std::shared_ptr<V4l2Device> systemV4l2Device();

/// Closes an fd through the V4l2Device it was opened with (no device: nothing to close).
struct V4l2Close {
    std::shared_ptr<V4l2Device> dev;
    void operator()(int fd) const {
        if (dev) dev->close(fd);
    }
};

/// Owns one fd opened through a V4l2Device (headbooth/unique_fd.h, closed through the seam).
class V4l2Fd : public BasicUniqueFd<V4l2Close> {
  public:
    V4l2Fd() = default;
    V4l2Fd(std::shared_ptr<V4l2Device> dev, int fd) : BasicUniqueFd(fd, V4l2Close{std::move(dev)}) {}
};

/// Owns one mmap()ed region obtained through a V4l2Device.
class V4l2Mapping {
  public:
    V4l2Mapping(std::shared_ptr<V4l2Device> dev, void* addr, std::size_t length)
        : dev_(std::move(dev)), addr_(addr), length_(length) {}
    V4l2Mapping(const V4l2Mapping&) = delete;
    V4l2Mapping& operator=(const V4l2Mapping&) = delete;
    ~V4l2Mapping() {
        if (addr_ && dev_) dev_->munmap(addr_, length_);
    }
    const unsigned char* data() const { return static_cast<const unsigned char*>(addr_); }
    std::size_t length() const { return length_; }

  private:
    std::shared_ptr<V4l2Device> dev_;
    void* addr_;
    std::size_t length_;
};

}  // namespace headbooth::capture
