#pragma once
// The "sim" GPIO backend's shared state: no hardware, the button pressed and released by code
// and the flash and LED levels recorded. For tests and rehearsals (`headboothd` with
// gpio.backend = "sim" takes the control socket's `press`); openGpio makes one for that backend
// and hands it out as Gpio::sim.

#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

#include "headbooth/capture/flash_timeline.h"
#include "headbooth/capture/gpio.h"

namespace headbooth::capture {

/// The sim backend's shared state. Tests drive the button and observe the outputs.
class SimGpio {
  public:
    SimGpio();
    ~SimGpio();
    SimGpio(const SimGpio&) = delete;
    SimGpio& operator=(const SimGpio&) = delete;

    /// Raw edge on the button line (logical level: true = pressed), at tUs (default: now).
    void setButton(bool pressed, std::optional<std::int64_t> tUs = std::nullopt);
    void press(std::optional<std::int64_t> tUs = std::nullopt) { setButton(true, tUs); }
    void release(std::optional<std::int64_t> tUs = std::nullopt) { setButton(false, tUs); }

    struct Level {
        std::int64_t tUs;
        bool physical;  ///< electrical level (active-low already applied)
    };
    std::vector<FlashPulse> flashPulses() const;
    std::vector<Level> flashLevels() const;
    std::vector<Level> ledLevels() const;

    // Used by the sim backend objects.
    int eventFd() const { return eventFd_; }
    std::vector<std::pair<bool, std::int64_t>> takeEdges();
    void recordFlash(bool physical, bool active);
    void recordLed(bool physical);

  private:
    mutable std::mutex mutex_;
    int eventFd_ = -1;
    std::deque<std::pair<bool, std::int64_t>> edges_;
    std::vector<FlashPulse> pulses_;
    std::vector<Level> flash_, led_;
};

/// The sim backend of openGpio: the configured lines backed by a new SimGpio (Gpio::sim).
Gpio openSimGpio(const GpioOptions& options, std::shared_ptr<FlashTimeline> timeline);

}  // namespace headbooth::capture
