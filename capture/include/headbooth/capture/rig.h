#pragma once
// The flash-synchronised capture rig (docs/architecture.md §6): lock exposure and white balance
// after a settle time, keep an ambient frame per camera, fire the flash, pick from each camera the
// frame whose exposure lies inside the flash window (by CLOCK_MONOTONIC timestamps), verify the
// flash by the brightness jump over the ambient frame, retry once, return a CapturePair.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "headbooth/capture/camera.h"
#include "headbooth/capture/gpio.h"
#include "headbooth/pipeline/core/image.h"

namespace headbooth::capture {

struct RigOptions {
    /// Auto exposure / white balance run this long after start (or after the previous capture)
    /// before they are locked.
    std::chrono::milliseconds settle{500};
    std::chrono::milliseconds frameTimeout{1000};    ///< one grab
    std::chrono::milliseconds captureTimeout{5000};  ///< the whole capture(), retry included
    /// Mean luma (0..255) the flash frame must exceed the ambient frame by.
    double minBrightnessJump = 12.0;
    /// And the flash frame's mean luma must exceed the ambient's by this fraction (0.2 = +20 %);
    /// 0 turns the relative test off.
    double minRelativeJump = 0.0;
    int retries = 1;  ///< extra flash attempts when a camera missed the flash
    std::chrono::milliseconds retryDelay{200};  ///< flash recharge before a retry
    /// From the GPIO edge to light output (xenon trigger ~0, some LED drivers ~1 ms).
    std::chrono::microseconds flashLatency{0};
    /// Time the flash to the cameras' frame clocks (measured while settling) so that one whole
    /// exposure of every camera is lit; false fires at once.
    bool syncFlash = true;
    bool lockExposure = true;
    bool lockWhiteBalance = true;
    int lumaStep = 4;  ///< brightness is measured on every lumaStep-th pixel in x and y
};

struct RigCamera {
    std::string role;  ///< "front", "profile" or "profile_alt"
    std::unique_ptr<Camera> camera;
};

struct ViewMetadata {
    std::string role, backend, device, model, format;
    int width = 0, height = 0;
    Controls controls;  ///< as locked for the flash frame
    std::int64_t ambientTimestampUs = 0, timestampUs = 0, exposureUs = 0;
    std::uint64_t sequence = 0, ambientSequence = 0;
    std::string source, ambientSource;  ///< fixture: the replayed files
    double ambientLuma = 0, flashLuma = 0, brightnessJump = 0;
    std::vector<std::string> warnings;
};

struct CapturedView {
    pipeline::core::Image8 image;    ///< RGB, lit by the flash
    pipeline::core::Image8 ambient;  ///< RGB, same camera just before the flash
    ViewMetadata meta;
};

struct CapturePair {
    CapturedView front, profile;
    std::optional<CapturedView> profileAlt;
    FlashPulse flash;  ///< the pulse that lit the chosen frames
    int attempts = 1;  ///< flash pulses fired
    std::int64_t startedUs = 0, finishedUs = 0;
    std::string capturedAt;  ///< UTC ISO 8601, for capture.json
};

/// A camera's frame clock: exposures start at anchorUs + n·intervalUs and last exposureUs.
struct FrameClock {
    std::int64_t anchorUs = 0;
    std::int64_t intervalUs = 0;
    std::int64_t exposureUs = 0;
};

/// The earliest pulse start in [notBeforeUs, notAfterUs] at which a pulse of widthUs (light
/// delayed by latencyUs) lights a whole exposure of every camera (litByPulse). Candidates centre
/// one camera's exposure in the light window, which leaves the most slack for wake-up jitter
/// whether the pulse is longer (LED) or shorter (xenon) than the exposure. nullopt when none
/// fits (cameras too far out of phase for the pulse width).
std::optional<std::int64_t> planFlash(const std::vector<FrameClock>& clocks, std::int64_t widthUs,
                                      std::int64_t latencyUs, std::int64_t notBeforeUs,
                                      std::int64_t notAfterUs);

/// Whether a pulse starting at startUs lights a whole exposure of every camera.
bool lightsAll(const std::vector<FrameClock>& clocks, std::int64_t widthUs, std::int64_t latencyUs,
               std::int64_t startUs);

class CaptureRig {
  public:
    /// Needs a "front" and a "profile" camera (and at most one "profile_alt") and a flash.
    static Result<std::unique_ptr<CaptureRig>> create(std::vector<RigCamera> cameras,
                                                      std::unique_ptr<FlashOutput> flash,
                                                      RigOptions options = {});
    ~CaptureRig();

    /// Opens and starts every camera (capture() does it when needed).
    Result<void> start();
    /// One capture. Errors name the camera: Timeout, Disconnected, NoFlash, BadFrame, ...
    Result<CapturePair> capture();
    void stop();

    Camera* camera(const std::string& role);
    FlashOutput& flash() { return *flash_; }
    const RigOptions& options() const { return options_; }

  private:
    CaptureRig(std::vector<RigCamera> cameras, std::unique_ptr<FlashOutput> flash,
               const RigOptions& o);
    std::vector<RigCamera> cameras_;
    std::unique_ptr<FlashOutput> flash_;
    RigOptions options_;
    bool started_ = false;
    std::int64_t startedAtUs_ = 0;
};

/// Writes a session-style directory: front.png, profile.png, [profile_alt.png],
/// <role>_ambient.png and capture.json ("headbooth-capture/1"), capture.json last.
Result<void> writeCapture(const std::string& dir, const CapturePair& pair);

}  // namespace headbooth::capture
