#include "headbooth/capture/v4l2_camera.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/mman.h>

#include <spdlog/spdlog.h>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>

#include "convert.h"
#include "headbooth/capture/clock.h"
#include "v4l2_util.h"

namespace headbooth::capture {

using detail::errnoText;
using detail::fourccString;

/// The buffers of one streaming session. Destroying it turns streaming off (RAII stream-on) and
/// drops this side's references to the mappings; frames still borrowing a buffer keep only its
/// mapping alive and no longer re-queue it (the token is gone).
struct V4l2Camera::Stream {
    std::shared_ptr<V4l2Device> dev;
    int fd = -1;
    std::vector<std::shared_ptr<V4l2Mapping>> buffers;
    std::shared_ptr<int> token = std::make_shared<int>(0);
    bool streaming = false;

    ~Stream() {
        if (streaming) {
            int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
            dev->ioctl(fd, VIDIOC_STREAMOFF, &type);
        }
        buffers.clear();
        v4l2_requestbuffers req{};
        req.count = 0;
        req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        req.memory = V4L2_MEMORY_MMAP;
        dev->ioctl(fd, VIDIOC_REQBUFS, &req);  // may fail (device gone, buffers borrowed): fine
    }

    int queue(std::uint32_t index) const {
        v4l2_buffer buf{};
        buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        buf.memory = V4L2_MEMORY_MMAP;
        buf.index = index;
        return dev->ioctl(fd, VIDIOC_QBUF, &buf);
    }
};

V4l2Camera::V4l2Camera(V4l2Options options, std::shared_ptr<V4l2Device> device)
    : options_(std::move(options)), dev_(std::move(device)) {
    info_.backend = "v4l2";
    info_.device = options_.device;
}

V4l2Camera::~V4l2Camera() {
    closeLocked();
}

Result<void> V4l2Camera::open() {
    if (fd_.valid()) return {};
    return openLocked();
}

Result<void> V4l2Camera::openLocked() {
    auto path = resolveV4l2Device(options_);
    if (!path) return path.error();
    info_.device = *path;
    info_.warnings.clear();
    const int fd = dev_->open(*path, O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        const int err = errno;
        if (err == EACCES)
            return captureError(Errc::IoError, "cannot open " + *path +
                                                   ": permission denied (is the user in group "
                                                   "'video'?)");
        Errc e = errcFromErrno(err);
        if (e == Errc::Disconnected) e = Errc::NoDevice;
        return captureError(e, "cannot open " + *path + ": " + errnoText(err));
    }
    V4l2Fd owned(dev_, fd);

    v4l2_capability cap{};
    if (dev_->ioctl(fd, VIDIOC_QUERYCAP, &cap) < 0)
        return captureError(Errc::Unsupported,
                            *path + " is not a V4L2 device: " + errnoText(errno));
    const std::uint32_t caps =
        (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    if (!(caps & V4L2_CAP_VIDEO_CAPTURE))
        return captureError(Errc::Unsupported, *path + " (" +
                                                   reinterpret_cast<const char*>(cap.card) +
                                                   ") is not a video capture device");
    if (!(caps & V4L2_CAP_STREAMING))
        return captureError(Errc::Unsupported, *path + " does not support streaming I/O");
    info_.model = reinterpret_cast<const char*>(cap.card);

    // Formats on offer.
    std::vector<std::uint32_t> offered;
    for (std::uint32_t i = 0;; ++i) {
        v4l2_fmtdesc desc{};
        desc.index = i;
        desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        if (dev_->ioctl(fd, VIDIOC_ENUM_FMT, &desc) < 0) break;
        offered.push_back(desc.pixelformat);
    }
    auto has = [&](std::uint32_t f) {
        return std::find(offered.begin(), offered.end(), f) != offered.end();
    };
    std::uint32_t fourcc = 0;
    const std::string& want = options_.format;
    if (want == "mjpeg") {
        if (has(V4L2_PIX_FMT_MJPEG)) fourcc = V4L2_PIX_FMT_MJPEG;
    } else if (want == "yuyv") {
        if (has(V4L2_PIX_FMT_YUYV)) fourcc = V4L2_PIX_FMT_YUYV;
    } else if (want == "auto") {
        fourcc = has(V4L2_PIX_FMT_MJPEG)  ? V4L2_PIX_FMT_MJPEG
                 : has(V4L2_PIX_FMT_YUYV) ? V4L2_PIX_FMT_YUYV
                                          : 0;
    } else {
        return captureError(Errc::InvalidArgument,
                            "camera format '" + want + "' unknown (mjpeg, yuyv or auto)");
    }
    if (fourcc == 0) {
        std::string list;
        for (auto f : offered) list += (list.empty() ? "" : ", ") + fourccString(f);
        return captureError(Errc::Unsupported,
                            *path + " offers no " + (want == "auto" ? "MJPEG or YUYV" : want) +
                                " format (it offers: " + (list.empty() ? "none" : list) + ")");
    }

    // Nearest frame size on offer (sum of |dw| + |dh|).
    int w = options_.width, h = options_.height;
    {
        long best = std::numeric_limits<long>::max();
        int bw = w, bh = h;
        bool any = false;
        for (std::uint32_t i = 0;; ++i) {
            v4l2_frmsizeenum fs{};
            fs.index = i;
            fs.pixel_format = fourcc;
            if (dev_->ioctl(fd, VIDIOC_ENUM_FRAMESIZES, &fs) < 0) break;
            int cw, ch;
            if (fs.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
                cw = static_cast<int>(fs.discrete.width);
                ch = static_cast<int>(fs.discrete.height);
            } else {
                const auto& s = fs.stepwise;
                auto clampStep = [](int v, std::uint32_t lo, std::uint32_t hi, std::uint32_t st) {
                    v = std::clamp<int>(v, static_cast<int>(lo), static_cast<int>(hi));
                    if (st > 1) v = static_cast<int>(lo + (v - lo) / st * st);
                    return v;
                };
                cw = clampStep(w, s.min_width, s.max_width, s.step_width);
                ch = clampStep(h, s.min_height, s.max_height, s.step_height);
            }
            const long d =
                std::labs(static_cast<long>(cw) - w) + std::labs(static_cast<long>(ch) - h);
            if (d < best) {
                best = d;
                bw = cw;
                bh = ch;
            }
            any = true;
            if (fs.type != V4L2_FRMSIZE_TYPE_DISCRETE) break;
        }
        if (any && (bw != w || bh != h)) {
            info_.warnings.push_back(*path + ": " + std::to_string(w) + "x" + std::to_string(h) +
                                     " not offered for " + fourccString(fourcc) +
                                     "; using nearest " + std::to_string(bw) + "x" +
                                     std::to_string(bh));
            spdlog::warn("capture: {}", info_.warnings.back());
        }
        w = bw;
        h = bh;
    }

    v4l2_format fmt{};
    fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    fmt.fmt.pix.width = static_cast<std::uint32_t>(w);
    fmt.fmt.pix.height = static_cast<std::uint32_t>(h);
    fmt.fmt.pix.pixelformat = fourcc;
    fmt.fmt.pix.field = V4L2_FIELD_ANY;
    if (dev_->ioctl(fd, VIDIOC_S_FMT, &fmt) < 0) {
        const int err = errno;
        return captureError(err == EBUSY ? Errc::Busy : Errc::Unsupported,
                            "cannot set " + fourccString(fourcc) + " " + std::to_string(w) + "x" +
                                std::to_string(h) + " on " + *path + ": " + errnoText(err));
    }
    if (fmt.fmt.pix.pixelformat != fourcc)
        return captureError(Errc::Unsupported, *path + " refused " + fourccString(fourcc) +
                                                   " (driver chose " +
                                                   fourccString(fmt.fmt.pix.pixelformat) + ")");
    if (static_cast<int>(fmt.fmt.pix.width) != w || static_cast<int>(fmt.fmt.pix.height) != h) {
        info_.warnings.push_back(*path + ": driver adjusted " + std::to_string(w) + "x" +
                                 std::to_string(h) + " to " + std::to_string(fmt.fmt.pix.width) +
                                 "x" + std::to_string(fmt.fmt.pix.height));
        spdlog::warn("capture: {}", info_.warnings.back());
    }
    fourcc_ = fourcc;
    width_ = static_cast<int>(fmt.fmt.pix.width);
    height_ = static_cast<int>(fmt.fmt.pix.height);
    stride_ = fmt.fmt.pix.bytesperline ? static_cast<int>(fmt.fmt.pix.bytesperline) : width_ * 2;
    info_.width = width_;
    info_.height = height_;
    info_.format =
        fourccString(fourcc) + " " + std::to_string(width_) + "x" + std::to_string(height_);

    if (options_.fps > 0) {
        v4l2_streamparm parm{};
        parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        parm.parm.capture.timeperframe.numerator = 1;
        parm.parm.capture.timeperframe.denominator = static_cast<std::uint32_t>(options_.fps);
        dev_->ioctl(fd, VIDIOC_S_PARM, &parm);  // optional: many drivers have fixed rates
    }
    // Resolution/input changes (HDMI grabbers) arrive as an event; not every driver has it.
    v4l2_event_subscription sub{};
    sub.type = V4L2_EVENT_SOURCE_CHANGE;
    dev_->ioctl(fd, VIDIOC_SUBSCRIBE_EVENT, &sub);

    fd_ = std::move(owned);
    // Locked exposure / white balance survive a reopen.
    if (auto r = applyControls(controls_); !r)
        spdlog::warn("capture: {}: {}", info_.device, r.error().message);
    return {};
}

Result<void> V4l2Camera::start() {
    wantStreaming_ = true;
    if (!fd_.valid())
        if (auto r = openLocked(); !r) return r;
    if (stream_) return {};
    return startLocked();
}

Result<void> V4l2Camera::startLocked() {
    auto stream = std::make_unique<Stream>();
    stream->dev = dev_;
    stream->fd = fd_.get();
    v4l2_requestbuffers req{};
    req.count = static_cast<std::uint32_t>(std::max(2, options_.buffers));
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    if (dev_->ioctl(fd_.get(), VIDIOC_REQBUFS, &req) < 0) {
        const int err = errno;
        return captureError(err == EBUSY ? Errc::Busy : errcFromErrno(err),
                            "cannot allocate buffers on " + info_.device + ": " + errnoText(err));
    }
    if (req.count < 2)
        return captureError(Errc::IoError, info_.device + " granted only " +
                                               std::to_string(req.count) + " buffer(s)");
    for (std::uint32_t i = 0; i < req.count; ++i) {
        v4l2_buffer buf{};
        buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        buf.memory = V4L2_MEMORY_MMAP;
        buf.index = i;
        if (dev_->ioctl(fd_.get(), VIDIOC_QUERYBUF, &buf) < 0)
            return captureError(errcFromErrno(errno), "VIDIOC_QUERYBUF failed on " + info_.device +
                                                          ": " + errnoText(errno));
        void* addr = dev_->mmap(buf.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_.get(),
                                static_cast<off_t>(buf.m.offset));
        if (addr == MAP_FAILED)
            return captureError(Errc::IoError, "cannot mmap buffer " + std::to_string(i) + " of " +
                                                   info_.device + ": " + errnoText(errno));
        stream->buffers.push_back(std::make_shared<V4l2Mapping>(dev_, addr, buf.length));
        if (stream->queue(i) < 0)
            return captureError(errcFromErrno(errno),
                                "VIDIOC_QBUF failed on " + info_.device + ": " + errnoText(errno));
    }
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (dev_->ioctl(fd_.get(), VIDIOC_STREAMON, &type) < 0) {
        const int err = errno;
        return captureError(
            err == ENOSPC ? Errc::Busy : errcFromErrno(err),
            "cannot start streaming on " + info_.device + ": " + errnoText(err) +
                (err == ENOSPC ? " (USB bandwidth: use MJPEG or a smaller size)" : ""));
    }
    stream->streaming = true;
    stream_ = std::move(stream);
    return {};
}

void V4l2Camera::stop() {
    wantStreaming_ = false;
    stream_.reset();
}

void V4l2Camera::close() {
    wantStreaming_ = false;
    closeLocked();
}

void V4l2Camera::closeLocked() {
    stream_.reset();
    fd_.reset();
}

void V4l2Camera::scheduleReopen(const char* why) {
    closeLocked();
    needsReopen_ = true;
    if (backoff_.count() == 0) backoff_ = options_.backoffInitial;
    nextReopenUs_ =
        monotonicUs() + std::chrono::duration_cast<std::chrono::microseconds>(backoff_).count();
    const std::string msg = info_.device + ": " + why + "; reopening";
    if (msg != lastLogged_) spdlog::warn("capture: {}", msg);  // a repeated failure is logged once
    lastLogged_ = msg;
}

Result<void> V4l2Camera::recover(std::int64_t deadlineUs) {
    if (monotonicUs() < nextReopenUs_) {
        if (nextReopenUs_ > deadlineUs) {
            sleepUntilUs(deadlineUs);
            return captureError(Errc::Disconnected,
                                info_.device + " is being reopened (next attempt in " +
                                    std::to_string((nextReopenUs_ - monotonicUs()) / 1000) +
                                    " ms)");
        }
        sleepUntilUs(nextReopenUs_);
    }
    closeLocked();
    auto r = openLocked();
    if (r && wantStreaming_) r = startLocked();
    if (!r) {
        closeLocked();
        backoff_ = std::min(backoff_ * 2, options_.backoffMax);
        nextReopenUs_ =
            monotonicUs() + std::chrono::duration_cast<std::chrono::microseconds>(backoff_).count();
        const std::string msg = "reopen failed: " + r.error().message;
        if (msg != lastLogged_) spdlog::warn("capture: {}", msg);
        lastLogged_ = msg;
        return captureError(Errc::Disconnected, info_.device + " unavailable (" +
                                                    r.error().message + "); retrying in " +
                                                    std::to_string(backoff_.count()) + " ms");
    }
    needsReopen_ = false;
    ++stats_.reopens;
    spdlog::info("capture: {} reopened", info_.device);
    lastLogged_.clear();
    return {};
}

Result<Frame> V4l2Camera::grab(std::chrono::milliseconds timeout, GrabMode mode) {
    const std::int64_t deadline = monotonicUs() + timeout.count() * 1000;
    if (!wantStreaming_) return captureError(Errc::InvalidArgument, "grab() before start()");
    for (bool first = true;; first = false) {
        // A driver that keeps signalling POLLIN without a buffer (or only corrupt ones) must not
        // spin past the deadline.
        if (!first && monotonicUs() >= deadline) {
            ++stats_.timeouts;
            if (++consecutiveTimeouts_ >= std::max(1, options_.timeoutsBeforeReopen)) {
                consecutiveTimeouts_ = 0;
                scheduleReopen("no valid frame");
            }
            return captureError(Errc::Timeout, "no valid frame from " + info_.device + " within " +
                                                   std::to_string(timeout.count()) + " ms");
        }
        if (needsReopen_) {
            if (auto r = recover(deadline); !r) return r.error();
        }
        if (!stream_) {
            if (auto r = startLocked(); !r) return r.error();
        }
        const std::int64_t now = monotonicUs();
        pollfd pfd{fd_.get(), POLLIN | POLLPRI, 0};
        const int waitMs =
            static_cast<int>(std::max<std::int64_t>(0, (deadline - now + 999) / 1000));
        const int rc = dev_->poll(&pfd, 1, waitMs);
        if (rc < 0) {
            if (errno == EINTR) continue;
            const int err = errno;
            scheduleReopen("poll failed");
            return captureError(Errc::IoError, "poll on " + info_.device + ": " + errnoText(err));
        }
        if (rc == 0) {
            ++stats_.timeouts;
            if (++consecutiveTimeouts_ >= std::max(1, options_.timeoutsBeforeReopen)) {
                consecutiveTimeouts_ = 0;
                scheduleReopen("no frame (stalled)");
            }
            return captureError(Errc::Timeout, "no frame from " + info_.device + " within " +
                                                   std::to_string(timeout.count()) + " ms");
        }
        if (pfd.revents & POLLPRI) {
            v4l2_event ev{};
            bool sourceChanged = false;
            while (dev_->ioctl(fd_.get(), VIDIOC_DQEVENT, &ev) == 0)
                if (ev.type == V4L2_EVENT_SOURCE_CHANGE) sourceChanged = true;
            if (sourceChanged) {
                scheduleReopen("source changed");
                nextReopenUs_ = monotonicUs();  // renegotiate at once
                continue;
            }
        }
        if ((pfd.revents & (POLLERR | POLLHUP | POLLNVAL)) && !(pfd.revents & POLLIN)) {
            scheduleReopen("device error");
            return captureError(Errc::Disconnected,
                                info_.device + " reported an error (unplugged?)");
        }
        if (!(pfd.revents & POLLIN)) continue;

        // Dequeue what is ready (Newest: everything, Next: one buffer).
        struct Ready {
            v4l2_buffer buf;
        };
        std::vector<Ready> ready;
        for (;;) {
            v4l2_buffer buf{};
            buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
            buf.memory = V4L2_MEMORY_MMAP;
            if (dev_->ioctl(fd_.get(), VIDIOC_DQBUF, &buf) < 0) {
                const int err = errno;
                if (err == EAGAIN) break;
                for (const auto& r : ready) stream_->queue(r.buf.index);
                if (err == ENODEV || err == EIO || err == EPIPE) {
                    scheduleReopen("device vanished");
                    return captureError(Errc::Disconnected,
                                        info_.device + " disconnected: " + errnoText(err));
                }
                scheduleReopen("VIDIOC_DQBUF failed");
                return captureError(Errc::IoError,
                                    "VIDIOC_DQBUF on " + info_.device + ": " + errnoText(err));
            }
            ready.push_back({buf});
            if (mode == GrabMode::Next) break;
        }
        if (ready.empty()) continue;

        // Newest valid wins; everything else goes straight back to the driver.
        std::optional<Frame> chosen;
        for (auto it = ready.rbegin(); it != ready.rend(); ++it) {
            const v4l2_buffer& b = it->buf;
            if (chosen) {
                ++stats_.droppedFrames;
                stream_->queue(b.index);
                continue;
            }
            const auto& map = stream_->buffers.at(b.index);
            const std::size_t used = std::min<std::size_t>(b.bytesused, map->length());
            std::int64_t ts =
                static_cast<std::int64_t>(b.timestamp.tv_sec) * 1'000'000 + b.timestamp.tv_usec;
            const bool eofStamp =
                (b.flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK) == V4L2_BUF_FLAG_TSTAMP_SRC_EOF;
            if (eofStamp && exposureUs_ > 0) ts -= exposureUs_;
            bool bad = (b.flags & V4L2_BUF_FLAG_ERROR) != 0;
            Frame frame;
            if (!bad && fourcc_ == V4L2_PIX_FMT_MJPEG) {
                int w = 0, h = 0;
                auto bgr = detail::decodeMjpeg(map->data(), used, width_, height_, &w, &h);
                if (bgr) {
                    frame = Frame(w, h, PixelFormat::BGR24, std::move(*bgr));
                    stream_->queue(b.index);
                } else {
                    bad = true;
                }
            } else if (!bad) {
                if (used < static_cast<std::size_t>(stride_) * height_) {
                    bad = true;
                } else if (options_.convertToBgr) {
                    std::vector<std::uint8_t> bgr(static_cast<std::size_t>(width_) * height_ * 3);
                    detail::yuyvToPacked(map->data(), width_, height_, stride_, true, bgr.data());
                    frame = Frame(width_, height_, PixelFormat::BGR24, std::move(bgr));
                    stream_->queue(b.index);
                } else {
                    std::weak_ptr<int> token = stream_->token;
                    auto dev = dev_;
                    const int fd = fd_.get();
                    const std::uint32_t index = b.index;
                    frame = Frame(width_, height_, PixelFormat::YUYV, stride_, map->data(), used,
                                  map, [token, dev, fd, index] {
                                      if (token.expired()) return;  // stream gone: nothing to do
                                      v4l2_buffer q{};
                                      q.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
                                      q.memory = V4L2_MEMORY_MMAP;
                                      q.index = index;
                                      dev->ioctl(fd, VIDIOC_QBUF, &q);
                                  });
                }
            }
            if (bad) {
                ++stats_.corruptFrames;
                stream_->queue(b.index);
                continue;
            }
            frame.timestampUs = ts;
            frame.exposureUs = exposureUs_;
            frame.sequence = b.sequence;
            chosen = std::move(frame);
        }
        if (!chosen) continue;  // only corrupt frames: wait for the next one
        consecutiveTimeouts_ = 0;
        backoff_ = std::chrono::milliseconds(0);
        ++stats_.frames;
        return std::move(*chosen);
    }
}

}  // namespace headbooth::capture
