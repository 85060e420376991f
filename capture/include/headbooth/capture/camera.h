#pragma once
// The camera seam (docs/architecture.md §6). Backends: v4l2 (v4l2_camera.h), libcamera
// (libcamera_camera.h), fixture (fixture_camera.h); pick one by name with makeCamera()
// (camera_factory.h). Every wait has a timeout; failures come back as typed errors (errors.h).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "headbooth/capture/errors.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/result.h"

namespace headbooth::capture {

/// Memory layout of Frame pixels. BGR24/RGB24/GREY are packed rows; YUYV is 4:2:2 packed
/// (Y0 U Y1 V per two pixels).
enum class PixelFormat { BGR24, RGB24, GREY, YUYV };

const char* pixelFormatName(PixelFormat f);

/// An owning handle on one captured frame. Move-only. When the frame is destroyed its buffer goes
/// back to the backend (V4L2 QBUF, libcamera queueRequest), like rpicam-apps' CompletedRequest.
class Frame {
  public:
    Frame() = default;
    /// A frame whose pixels the frame owns.
    Frame(int width, int height, PixelFormat format, std::vector<std::uint8_t> pixels);
    /// A frame borrowing `data` (kept valid by `keepAlive`); `release` runs once on destruction.
    Frame(int width, int height, PixelFormat format, int stride, const std::uint8_t* data,
          std::size_t size, std::shared_ptr<const void> keepAlive, std::function<void()> release);
    Frame(Frame&& other) noexcept;
    Frame& operator=(Frame&& other) noexcept;
    Frame(const Frame&) = delete;
    Frame& operator=(const Frame&) = delete;
    ~Frame();

    bool empty() const { return data_ == nullptr; }
    int width() const { return width_; }
    int height() const { return height_; }
    int stride() const { return stride_; }  ///< bytes per row
    PixelFormat format() const { return format_; }
    const std::uint8_t* data() const { return data_; }
    std::size_t size() const { return size_; }

    /// Start of exposure, CLOCK_MONOTONIC µs (clock.h).
    std::int64_t timestampUs = 0;
    /// Exposure duration in µs; 0 when the backend does not know it.
    std::int64_t exposureUs = 0;
    /// Backend frame counter (V4L2 sequence, libcamera sequence, fixture slot).
    std::uint64_t sequence = 0;
    /// Where the pixels came from when that means something (fixture: the image file).
    std::string source;

    /// Returns the buffer to the backend now (also done by the destructor).
    void reset();

  private:
    int width_ = 0, height_ = 0, stride_ = 0;
    PixelFormat format_ = PixelFormat::BGR24;
    const std::uint8_t* data_ = nullptr;
    std::size_t size_ = 0;
    std::vector<std::uint8_t> owned_;
    std::shared_ptr<const void> keepAlive_;
    std::function<void()> release_;
};

/// Copies a frame into a pipeline RGB image (YUYV converted with BT.601 limited range).
Result<pipeline::core::Image8> frameToRgb(const Frame& frame);

/// Mean luma (BT.601, 0..255) of a frame, sampling every `step`-th pixel in x and y.
double meanLuma(const pipeline::core::Image8& rgb, int step = 4);

/// Camera controls. Unset fields are left alone. Turning an auto mode off without giving a
/// value keeps the value the auto loop had reached (that is how exposure/WB get locked).
struct Controls {
    std::optional<bool> autoExposure;
    std::optional<std::int64_t> exposureUs;  ///< V4L2: exposure_absolute (100 µs units) ×100
    std::optional<double> analogueGain;      ///< libcamera: multiplier; V4L2: device units
    std::optional<bool> autoWhiteBalance;
    std::optional<int> colourTemperatureK;  ///< V4L2 white_balance_temperature
    std::optional<double> redGain;          ///< libcamera ColourGains[0]; V4L2 red_balance
    std::optional<double> blueGain;         ///< libcamera ColourGains[1]; V4L2 blue_balance

    /// Takes every control that `other` sets; the rest keep their values (backends remember
    /// what was asked so frame metadata reports it).
    void mergeFrom(const Controls& other);
};

/// How grab() picks among frames that are already waiting.
enum class GrabMode {
    Newest,  ///< drop older frames, return the newest valid one (preview, ambient, settle)
    Next,    ///< return the oldest waiting frame (the rig's flash window: no frame skipped)
};

/// What a camera says about itself (for metadata and `headbooth cameras list`).
struct CameraInfo {
    std::string backend;  ///< "v4l2", "libcamera", "fixture"
    std::string device;   ///< resolved path / libcamera id / fixture directory
    std::string model;    ///< driver card / sensor model
    std::string format;   ///< negotiated wire format, e.g. "MJPG 1600x1200"
    int width = 0, height = 0;
    std::vector<std::string> warnings;  ///< e.g. nearest size chosen
};

class Camera {
  public:
    virtual ~Camera() = default;
    /// Opens the device and negotiates the format (idempotent).
    virtual Result<void> open() = 0;
    /// Starts streaming (opens first when needed).
    virtual Result<void> start() = 0;
    /// Waits at most `timeout` for a frame. Errors: Timeout, Disconnected, NoDevice, BadFrame.
    /// Backends that recover by themselves (close → backoff → reopen) do so inside grab().
    virtual Result<Frame> grab(std::chrono::milliseconds timeout,
                               GrabMode mode = GrabMode::Newest) = 0;
    virtual Result<void> setControls(const Controls& controls) = 0;
    /// Last known control values (what was set or read back).
    virtual Controls controls() const = 0;
    virtual void stop() = 0;
    virtual void close() = 0;
    virtual CameraInfo info() const = 0;
};

}  // namespace headbooth::capture
