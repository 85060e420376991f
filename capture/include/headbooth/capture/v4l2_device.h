#pragma once
// The thin seam under the V4L2 backend: every open/ioctl/mmap/munmap/poll/close goes through a
// V4l2Device, so a test double can play a driver (formats, buffers, a stall, a vanished device).
// Calls follow the kernel convention: -1 (MAP_FAILED for mmap) with errno set on failure.

#include <poll.h>
#include <sys/types.h>

#include <cstddef>
#include <memory>
#include <string>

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

/// Owns one fd opened through a V4l2Device (libcamera's UniqueFD, with the seam).
class V4l2Fd {
  public:
    V4l2Fd() = default;
    V4l2Fd(std::shared_ptr<V4l2Device> dev, int fd) : dev_(std::move(dev)), fd_(fd) {}
    V4l2Fd(V4l2Fd&& o) noexcept : dev_(std::move(o.dev_)), fd_(o.fd_) { o.fd_ = -1; }
    V4l2Fd& operator=(V4l2Fd&& o) noexcept {
        if (this != &o) {
            reset();
            dev_ = std::move(o.dev_);
            fd_ = o.fd_;
            o.fd_ = -1;
        }
        return *this;
    }
    V4l2Fd(const V4l2Fd&) = delete;
    V4l2Fd& operator=(const V4l2Fd&) = delete;
    ~V4l2Fd() { reset(); }
    void reset() {
        if (fd_ >= 0 && dev_) dev_->close(fd_);
        fd_ = -1;
    }
    int get() const { return fd_; }
    bool valid() const { return fd_ >= 0; }

  private:
    std::shared_ptr<V4l2Device> dev_;
    int fd_ = -1;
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
