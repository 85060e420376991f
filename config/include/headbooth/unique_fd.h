#pragma once
// The owner of a file descriptor (header only): the booth's event loop, control socket and busy
// lock, the KMS display surface and the V4L2 camera (which closes through its device seam,
// capture/v4l2_device.h) hold their descriptors in it.

#include <unistd.h>

#include <utility>

namespace headbooth {

/// Closes a descriptor with close(2).
struct CloseFd {
    void operator()(int fd) const { ::close(fd); }
};

/// Owns a file descriptor and closes it once, with `Closer` (close(2) unless given). Move-only.
template <typename Closer = CloseFd>
class BasicUniqueFd {
  public:
    BasicUniqueFd() = default;
    explicit BasicUniqueFd(int fd, Closer closer = Closer()) : closer_(std::move(closer)), fd_(fd) {}
    BasicUniqueFd(BasicUniqueFd&& o) noexcept
        : closer_(std::move(o.closer_)), fd_(std::exchange(o.fd_, -1)) {}
    BasicUniqueFd& operator=(BasicUniqueFd&& o) noexcept {
        if (this != &o) {
            reset();
            closer_ = std::move(o.closer_);
            fd_ = std::exchange(o.fd_, -1);
        }
        return *this;
    }
    BasicUniqueFd(const BasicUniqueFd&) = delete;
    BasicUniqueFd& operator=(const BasicUniqueFd&) = delete;
    ~BasicUniqueFd() { reset(); }

    int get() const { return fd_; }
    bool valid() const { return fd_ >= 0; }
    /// Gives up ownership: returns the descriptor, which the caller then closes.
    int release() { return std::exchange(fd_, -1); }
    /// Closes the descriptor held (if any) and takes `fd` (-1: none).
    void reset(int fd = -1) {
        if (fd_ >= 0) closer_(fd_);
        fd_ = fd;
    }

  private:
    Closer closer_{};
    int fd_ = -1;
};

using UniqueFd = BasicUniqueFd<>;

}  // namespace headbooth
