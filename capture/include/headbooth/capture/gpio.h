#pragma once
// GPIO of the booth (docs/architecture.md §6): the capture button, the flash trigger and a status
// LED. Backends: "libgpiod" (libgpiod 1.6, the character device /dev/gpiochipN) and "sim" (tests
// and rehearsals: press/release the button, read the flash pulses back; sim_gpio.h).
//
// Event-loop use: poll Button::eventFd() for POLLIN and wake at Button::nextDeadlineUs()
// (debounce and long-press timers), then call Button::poll(monotonicUs()).

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "headbooth/capture/flash_timeline.h"
#include "headbooth/result.h"

namespace headbooth::capture {

/// One GPIO line: by chip + offset, or by line name (gpio-line-names in the device tree), which
/// survives board changes. `chip` takes what gpiod_chip_open_lookup() takes: "gpiochip0",
/// "/dev/gpiochip0", a chip label ("pinctrl-bcm2711") or a number.
struct LineSpec {
    std::string chip = "gpiochip0";
    int offset = -1;   ///< used when name is empty
    std::string name;  ///< line name; searched on `chip`, or on every chip when chip is empty
    bool activeLow = false;
    std::string describe() const;
};

enum class ButtonEventKind {
    Down,       ///< debounced press
    Up,         ///< debounced release (heldUs says how long)
    Click,      ///< a press released before the long-press time: the visitor's trigger
    LongPress,  ///< held for the long-press time (reported while still held): operator gesture
};
const char* buttonEventName(ButtonEventKind k);

struct ButtonEvent {
    ButtonEventKind kind;
    std::int64_t timestampUs = 0;  ///< CLOCK_MONOTONIC
    std::int64_t heldUs = 0;       ///< Up / Click / LongPress
};

struct DebounceOptions {
    std::chrono::microseconds debounce{
        std::chrono::milliseconds(30)};  ///< level must hold this long
    std::chrono::microseconds longPress{std::chrono::seconds(3)};
};

/// Software debounce over raw edges: a level counts once it has held for `debounce` with no
/// further edge. Pure logic (no I/O), fed by both backends.
class Debouncer {
  public:
    explicit Debouncer(DebounceOptions options = {}, bool pressed = false);
    /// A raw edge: the line's logical level became `pressed` at tUs.
    void edge(bool pressed, std::int64_t tUs);
    /// Events that became due up to nowUs.
    std::vector<ButtonEvent> advance(std::int64_t nowUs);
    std::optional<std::int64_t> nextDeadlineUs() const;
    bool pressed() const { return stable_; }

  private:
    void settle(std::int64_t nowUs);
    DebounceOptions options_;
    bool raw_, stable_;
    std::int64_t rawSinceUs_ = 0, pressStartUs_ = 0;
    bool longReported_ = false;
    std::vector<ButtonEvent> pending_;
};

class Button {
  public:
    virtual ~Button() = default;
    /// Readable (POLLIN) when raw edges wait; for the daemon's event loop.
    virtual int eventFd() const = 0;
    /// Reads waiting edges and returns the debounced events due by nowUs.
    virtual Result<std::vector<ButtonEvent>> poll(std::int64_t nowUs) = 0;
    virtual std::optional<std::int64_t> nextDeadlineUs() const = 0;
    /// Convenience for simple callers (CLI): waits up to `timeout` for at least one event.
    Result<std::vector<ButtonEvent>> wait(std::chrono::milliseconds timeout);
};

/// Flash trigger: one pulse of the configured width; the pulse is recorded on the timeline the
/// rig (and the fixture cameras) read.
class FlashOutput {
  public:
    FlashOutput(std::chrono::microseconds width, std::shared_ptr<FlashTimeline> timeline);
    virtual ~FlashOutput() = default;
    /// Drives the line active for `width` from the moment it went active (blocking) and returns
    /// the pulse as recorded on the timeline just before (CLOCK_MONOTONIC, end = start + width;
    /// the light itself ends the line write's latency later).
    Result<FlashPulse> fire();
    std::chrono::microseconds width() const { return width_; }
    const std::shared_ptr<FlashTimeline>& timeline() const { return timeline_; }

  protected:
    virtual Result<void> write(bool active) = 0;

  private:
    std::chrono::microseconds width_;
    std::shared_ptr<FlashTimeline> timeline_;
};

enum class LedMode { Off, On, Blink };

/// Status LED: off, on, or blinking with an on/off period. Blinking is driven by tick() at
/// nextDeadlineUs() from the event loop (no thread).
class StatusLed {
  public:
    virtual ~StatusLed() = default;
    Result<void> set(LedMode mode, std::chrono::milliseconds on = std::chrono::milliseconds(500),
                     std::chrono::milliseconds off = std::chrono::milliseconds(500));
    Result<void> tick(std::int64_t nowUs);
    std::optional<std::int64_t> nextDeadlineUs() const;
    LedMode mode() const { return mode_; }

  protected:
    virtual Result<void> write(bool on) = 0;

  private:
    LedMode mode_ = LedMode::Off;
    std::int64_t onUs_ = 500000, offUs_ = 500000, phaseStartUs_ = 0;
    bool lit_ = false;
};

/// Bias of the button input (libgpiod 1.6 request flags; needs Linux ≥ 5.5).
enum class LineBias { AsIs, Disabled, PullUp, PullDown };

struct GpioOptions {
    std::string backend = "libgpiod";  ///< "libgpiod" or "sim"
    std::string consumer = "headbooth";
    std::optional<LineSpec> button;          ///< absent: no button
    LineBias buttonBias = LineBias::PullUp;  ///< pull-up: button wired to ground (active-low)
    DebounceOptions debounce;
    std::optional<LineSpec> flash;  ///< absent: no flash output
    std::chrono::microseconds flashWidth{std::chrono::milliseconds(100)};
    std::optional<LineSpec> led;  ///< absent: no status LED
};

/// The sim backend's shared state (sim_gpio.h).
class SimGpio;

struct Gpio {
    std::unique_ptr<Button> button;
    std::unique_ptr<FlashOutput> flash;
    std::unique_ptr<StatusLed> led;
    std::shared_ptr<SimGpio> sim;  ///< set by the sim backend (sim_gpio.h)
};

/// Opens the configured lines. Errors: NoDevice (chip or line absent, with what was searched),
/// Busy (line held by another consumer), InvalidArgument (unknown backend, bad line spec).
/// Pulses are recorded on `timeline` (a new one when null).
Result<Gpio> openGpio(const GpioOptions& options,
                      std::shared_ptr<FlashTimeline> timeline = nullptr);

}  // namespace headbooth::capture
