#pragma once
// A V4L2 test double that plays a UVC-like driver behind the V4l2Device seam: formats and sizes,
// mmap buffers, a frame source, a stall, a vanished device, corrupt frames, source-change events.
// Every open() hands out a real fd (an eventfd) so /proc/self/fd counts catch leaks.

#include <linux/videodev2.h>
#include <sys/eventfd.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "headbooth/capture/clock.h"
#include "headbooth/capture/v4l2_device.h"

namespace headbooth::capture::test {

class FakeV4l2Driver final : public V4l2Device {
  public:
    struct Format {
        std::uint32_t fourcc;
        std::vector<std::pair<int, int>> sizes;
    };
    struct Payload {
        std::vector<std::uint8_t> bytes;
        bool errorFlag = false;
    };

    // ---- what the test controls ----
    std::vector<Format> formats;
    bool present = true;  ///< false: open() → ENOENT; while open: ioctl → ENODEV, poll → POLLERR
    bool stalled = false;  ///< poll() times out, no frame is produced
    /// Produces frame `sequence` when the stream needs one (null: only queued payloads).
    std::function<Payload(std::uint32_t sequence, int width, int height)> generator;
    std::deque<Payload> queued;  ///< explicit next payloads (served before the generator)
    int sourceChangeEvents = 0;  ///< pending V4L2_EVENT_SOURCE_CHANGE events
    std::map<std::uint32_t, std::int32_t> ctrls{
        {V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_APERTURE_PRIORITY},
        {V4L2_CID_EXPOSURE_ABSOLUTE, 156},
        {V4L2_CID_GAIN, 64},
        {V4L2_CID_AUTO_WHITE_BALANCE, 1},
        {V4L2_CID_WHITE_BALANCE_TEMPERATURE, 4600}};

    // ---- what the test observes ----
    int opens = 0;
    int width = 0, height = 0;
    std::uint32_t fourcc = 0;
    std::size_t openFds() const { return fds_.size(); }
    std::size_t liveMappings() const { return maps_.size(); }
    std::size_t buffersQueued() const { return queue_.size(); }
    std::size_t bufferCount() const { return buffers_.size(); }
    bool streaming() const { return streaming_; }

    ~FakeV4l2Driver() override {
        for (int fd : fds_) ::close(fd);
    }

    int open(const std::string&, int) override {
        if (!present) return fail(ENOENT);
        const int fd = ::eventfd(0, EFD_CLOEXEC);
        fds_.insert(fd);
        ++opens;
        return fd;
    }
    int close(int fd) override {
        if (!fds_.erase(fd)) return fail(EBADF);
        streaming_ = false;
        queue_.clear();
        done_.clear();
        return ::close(fd);
    }
    void* mmap(std::size_t length, int, int, int fd, off_t offset) override {
        if (!fds_.count(fd)) {
            errno = EBADF;
            return MAP_FAILED;
        }
        const std::size_t index = static_cast<std::size_t>(offset) >> 16;
        if (index >= buffers_.size() || length > buffers_[index]->size()) {
            errno = EINVAL;
            return MAP_FAILED;
        }
        void* addr = buffers_[index]->data();
        maps_.insert(addr);
        keep_[addr] = buffers_[index];  // the memory outlives REQBUFS(0) while mapped
        return addr;
    }
    int munmap(void* addr, std::size_t) override {
        if (!maps_.erase(addr)) return fail(EINVAL);
        keep_.erase(addr);
        return 0;
    }
    int poll(pollfd* fds, nfds_t n, int timeoutMs) override {
        if (n != 1 || !fds_.count(fds[0].fd)) return fail(EBADF);
        fds[0].revents = 0;
        if (!present) {
            fds[0].revents = POLLERR;
            return 1;
        }
        if (sourceChangeEvents > 0) fds[0].revents |= POLLPRI;
        if (!stalled) fill();
        if (!done_.empty()) fds[0].revents |= POLLIN;
        if (fds[0].revents) return 1;
        std::this_thread::sleep_for(std::chrono::milliseconds(timeoutMs));
        return 0;
    }

    int ioctl(int fd, unsigned long request, void* arg) override {
        if (!fds_.count(fd)) return fail(EBADF);
        if (!present) return fail(ENODEV);
        switch (request) {
            case VIDIOC_QUERYCAP: {
                auto* cap = static_cast<v4l2_capability*>(arg);
                *cap = v4l2_capability{};
                std::strcpy(reinterpret_cast<char*>(cap->driver), "fake");
                std::strcpy(reinterpret_cast<char*>(cap->card), "Fake UVC Camera");
                std::strcpy(reinterpret_cast<char*>(cap->bus_info), "usb-fake-1");
                cap->device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
                cap->capabilities = cap->device_caps | V4L2_CAP_DEVICE_CAPS;
                return 0;
            }
            case VIDIOC_ENUM_FMT: {
                auto* d = static_cast<v4l2_fmtdesc*>(arg);
                if (d->index >= formats.size()) return fail(EINVAL);
                d->pixelformat = formats[d->index].fourcc;
                std::strcpy(reinterpret_cast<char*>(d->description),
                            d->pixelformat == V4L2_PIX_FMT_MJPEG ? "Motion-JPEG" : "YUYV 4:2:2");
                return 0;
            }
            case VIDIOC_ENUM_FRAMESIZES: {
                auto* s = static_cast<v4l2_frmsizeenum*>(arg);
                const Format* f = find(s->pixel_format);
                if (!f || s->index >= f->sizes.size()) return fail(EINVAL);
                s->type = V4L2_FRMSIZE_TYPE_DISCRETE;
                s->discrete.width = static_cast<std::uint32_t>(f->sizes[s->index].first);
                s->discrete.height = static_cast<std::uint32_t>(f->sizes[s->index].second);
                return 0;
            }
            case VIDIOC_S_FMT: {
                if (!buffers_.empty() && streaming_) return fail(EBUSY);
                auto* fmt = static_cast<v4l2_format*>(arg);
                const Format* f = find(fmt->fmt.pix.pixelformat);
                if (!f) f = &formats.front();
                // Like real drivers: snap to the nearest size on offer.
                auto best = f->sizes.front();
                long bd = 1L << 40;
                for (auto s : f->sizes) {
                    const long d = std::labs(s.first - static_cast<long>(fmt->fmt.pix.width)) +
                                   std::labs(s.second - static_cast<long>(fmt->fmt.pix.height));
                    if (d < bd) {
                        bd = d;
                        best = s;
                    }
                }
                fourcc = f->fourcc;
                width = best.first;
                height = best.second;
                fmt->fmt.pix.pixelformat = fourcc;
                fmt->fmt.pix.width = static_cast<std::uint32_t>(width);
                fmt->fmt.pix.height = static_cast<std::uint32_t>(height);
                fmt->fmt.pix.bytesperline = fourcc == V4L2_PIX_FMT_YUYV ? width * 2 : 0;
                fmt->fmt.pix.sizeimage = static_cast<std::uint32_t>(width * height * 2);
                return 0;
            }
            case VIDIOC_S_PARM:
            case VIDIOC_SUBSCRIBE_EVENT:
                return 0;
            case VIDIOC_DQEVENT: {
                if (sourceChangeEvents <= 0) return fail(ENOENT);
                --sourceChangeEvents;
                auto* ev = static_cast<v4l2_event*>(arg);
                *ev = v4l2_event{};
                ev->type = V4L2_EVENT_SOURCE_CHANGE;
                return 0;
            }
            case VIDIOC_REQBUFS: {
                auto* r = static_cast<v4l2_requestbuffers*>(arg);
                if (streaming_) return fail(EBUSY);
                buffers_.clear();
                queue_.clear();
                done_.clear();
                for (std::uint32_t i = 0; i < r->count; ++i)
                    buffers_.push_back(std::make_shared<std::vector<std::uint8_t>>(
                        static_cast<std::size_t>(width) * height * 2));
                return 0;
            }
            case VIDIOC_QUERYBUF: {
                auto* b = static_cast<v4l2_buffer*>(arg);
                if (b->index >= buffers_.size()) return fail(EINVAL);
                b->length = static_cast<std::uint32_t>(buffers_[b->index]->size());
                b->m.offset = b->index << 16;
                return 0;
            }
            case VIDIOC_QBUF: {
                auto* b = static_cast<v4l2_buffer*>(arg);
                if (b->index >= buffers_.size()) return fail(EINVAL);
                for (auto q : queue_)
                    if (q == b->index) return fail(EINVAL);
                for (const auto& d : done_)
                    if (d.index == b->index) return fail(EINVAL);
                queue_.push_back(b->index);
                return 0;
            }
            case VIDIOC_DQBUF: {
                if (done_.empty()) return fail(EAGAIN);
                auto d = done_.front();
                done_.pop_front();
                auto* b = static_cast<v4l2_buffer*>(arg);
                b->index = d.index;
                b->bytesused = d.bytesused;
                b->sequence = d.sequence;
                b->flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_SOE |
                           (d.error ? V4L2_BUF_FLAG_ERROR : 0);
                b->timestamp.tv_sec = d.tUs / 1'000'000;
                b->timestamp.tv_usec = d.tUs % 1'000'000;
                return 0;
            }
            case VIDIOC_STREAMON:
                streaming_ = true;
                return 0;
            case VIDIOC_STREAMOFF:
                streaming_ = false;
                queue_.clear();
                done_.clear();
                return 0;
            case VIDIOC_S_EXT_CTRLS: {
                auto* c = static_cast<v4l2_ext_controls*>(arg);
                for (std::uint32_t i = 0; i < c->count; ++i)
                    if (!ctrls.count(c->controls[i].id)) {
                        c->error_idx = i;
                        return fail(EINVAL);
                    }
                for (std::uint32_t i = 0; i < c->count; ++i)
                    ctrls[c->controls[i].id] = c->controls[i].value;
                return 0;
            }
            case VIDIOC_S_CTRL: {
                auto* c = static_cast<v4l2_control*>(arg);
                if (!ctrls.count(c->id)) return fail(EINVAL);
                ctrls[c->id] = c->value;
                return 0;
            }
            case VIDIOC_G_CTRL: {
                auto* c = static_cast<v4l2_control*>(arg);
                if (!ctrls.count(c->id)) return fail(EINVAL);
                c->value = ctrls[c->id];
                return 0;
            }
            default:
                return fail(ENOTTY);
        }
    }

  private:
    struct Done {
        std::uint32_t index, bytesused, sequence;
        bool error;
        std::int64_t tUs;
    };
    static int fail(int err) {
        errno = err;
        return -1;
    }
    const Format* find(std::uint32_t f) const {
        for (const auto& x : formats)
            if (x.fourcc == f) return &x;
        return nullptr;
    }
    /// The "hardware": fills queued buffers with the next payloads.
    void fill() {
        if (!streaming_) return;
        while (!queue_.empty() && (!queued.empty() || (generator && done_.empty()))) {
            Payload p;
            if (!queued.empty()) {
                p = std::move(queued.front());
                queued.pop_front();
            } else {
                p = generator(sequence_, width, height);
            }
            const std::uint32_t index = queue_.front();
            queue_.pop_front();
            auto& mem = *buffers_[index];
            const std::size_t n = std::min(mem.size(), p.bytes.size());
            std::memcpy(mem.data(), p.bytes.data(), n);
            done_.push_back(
                {index, static_cast<std::uint32_t>(n), sequence_++, p.errorFlag, monotonicUs()});
        }
    }

    std::set<int> fds_;
    std::set<void*> maps_;
    std::map<void*, std::shared_ptr<std::vector<std::uint8_t>>> keep_;
    std::vector<std::shared_ptr<std::vector<std::uint8_t>>> buffers_;
    std::deque<std::uint32_t> queue_;
    std::deque<Done> done_;
    bool streaming_ = false;
    std::uint32_t sequence_ = 0;
};

}  // namespace headbooth::capture::test
