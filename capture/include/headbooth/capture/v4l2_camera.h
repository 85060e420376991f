#pragma once
// V4L2 capture backend (UVC webcams, HDMI grabbers): mmap streaming, MJPEG or YUYV, controls,
// and ustreamer-style recovery — on a timeout, ENODEV or V4L2_EVENT_SOURCE_CHANGE it closes,
// waits (exponential backoff) and reopens by itself, inside grab().

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "headbooth/capture/camera.h"
#include "headbooth/capture/v4l2_device.h"

namespace headbooth::capture {

struct V4l2Options {
    /// "/dev/video0", a name in /dev/v4l/by-id or /dev/v4l/by-path (stable across reboots and
    /// USB re-plugs), or a unique substring of a by-id name.
    std::string device = "/dev/video0";
    int width = 1600;
    int height = 1200;
    /// "mjpeg", "yuyv" or "auto" (MJPEG when offered, else YUYV).
    std::string format = "auto";
    int fps = 30;     ///< asked with VIDIOC_S_PARM; 0 leaves the driver default
    int buffers = 4;  ///< mmap buffers requested (the driver may grant more)
    /// true: frames come as BGR24 (MJPEG decoded, YUYV converted) and the buffer is re-queued at
    /// once; false: YUYV frames borrow the mmap buffer until the Frame is released.
    bool convertToBgr = true;
    /// grab() timeouts in a row before the device is closed and reopened (a stall).
    int timeoutsBeforeReopen = 1;
    std::chrono::milliseconds backoffInitial{100};
    std::chrono::milliseconds backoffMax{5000};
    /// Where by-id names are looked up (tests point this elsewhere).
    std::string byIdDir = "/dev/v4l/by-id";
    std::string byPathDir = "/dev/v4l/by-path";
};

/// Resolves V4l2Options::device to a path. Error NoDevice names what was searched.
Result<std::string> resolveV4l2Device(const V4l2Options& options);

/// A format the device offers (for `headbooth cameras list`).
struct V4l2FormatInfo {
    std::string fourcc;  ///< "MJPG", "YUYV", ...
    std::string description;
    std::vector<std::pair<int, int>> sizes;  ///< discrete sizes (stepwise: min and max)
};

struct V4l2DeviceInfo {
    std::string path;
    std::vector<std::string> links;  ///< /dev/v4l/by-id names pointing at it
    std::string card, driver, bus;
    std::vector<V4l2FormatInfo> formats;
};

/// Video capture devices among /dev/video* (metadata-only nodes are left out).
std::vector<V4l2DeviceInfo> listV4l2Devices(const std::shared_ptr<V4l2Device>& dev,
                                            const std::string& devDir = "/dev");
/// Query one opened device path.
Result<V4l2DeviceInfo> queryV4l2Device(const std::shared_ptr<V4l2Device>& dev,
                                       const std::string& path);

class V4l2Camera final : public Camera {
  public:
    explicit V4l2Camera(V4l2Options options,
                        std::shared_ptr<V4l2Device> device = systemV4l2Device());
    ~V4l2Camera() override;

    Result<void> open() override;
    Result<void> start() override;
    Result<Frame> grab(std::chrono::milliseconds timeout,
                       GrabMode mode = GrabMode::Newest) override;
    Result<void> setControls(const Controls& controls) override;
    Controls controls() const override;
    void stop() override;
    void close() override;
    CameraInfo info() const override;

    /// Counters for tests and the status page.
    struct Stats {
        std::uint64_t frames = 0, corruptFrames = 0, droppedFrames = 0, reopens = 0, timeouts = 0;
    };
    Stats stats() const { return stats_; }

  private:
    struct Stream;
    Result<void> openLocked();
    Result<void> startLocked();
    void closeLocked();
    Result<void> recover(std::int64_t deadlineUs);
    void scheduleReopen(const char* why);
    Result<void> applyControls(const Controls& c);

    V4l2Options options_;
    std::shared_ptr<V4l2Device> dev_;
    V4l2Fd fd_;
    std::unique_ptr<Stream> stream_;
    CameraInfo info_;
    std::uint32_t fourcc_ = 0;
    int width_ = 0, height_ = 0, stride_ = 0;
    std::int64_t exposureUs_ = 0;
    bool wantStreaming_ = false;
    bool needsReopen_ = false;
    std::int64_t nextReopenUs_ = 0;
    std::chrono::milliseconds backoff_{0};
    int consecutiveTimeouts_ = 0;
    Controls controls_;
    Stats stats_;
    std::string lastLogged_;
};

}  // namespace headbooth::capture
