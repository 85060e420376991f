#include "headbooth/capture/gpio.h"

#include <gpiod.h>
#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "headbooth/capture/clock.h"
#include "headbooth/capture/errors.h"
#include "headbooth/capture/sim_gpio.h"

namespace headbooth::capture {

std::string LineSpec::describe() const {
    std::string s = name.empty() ? "line " + std::to_string(offset) : "line '" + name + "'";
    s += chip.empty() ? " (any chip)" : " on " + chip;
    if (activeLow) s += ", active-low";
    return s;
}

const char* buttonEventName(ButtonEventKind k) {
    switch (k) {
        case ButtonEventKind::Down:
            return "down";
        case ButtonEventKind::Up:
            return "up";
        case ButtonEventKind::Click:
            return "click";
        case ButtonEventKind::LongPress:
            return "long-press";
    }
    return "?";
}

// ---- Debouncer ---------------------------------------------------------------------------

Debouncer::Debouncer(DebounceOptions options, bool pressed)
    : options_(options), raw_(pressed), stable_(pressed) {}

void Debouncer::settle(std::int64_t nowUs) {
    const std::int64_t debounce = options_.debounce.count();
    // Long press first: held (debounced "pressed", and any release began after the long-press
    // time) for longPress. Checked before a release settles so that a release reported late
    // still counts as the end of a long press.
    if (stable_ && !longReported_) {
        const std::int64_t at = pressStartUs_ + options_.longPress.count();
        if (nowUs >= at && (raw_ || rawSinceUs_ >= at)) {
            longReported_ = true;
            pending_.push_back({ButtonEventKind::LongPress, at, at - pressStartUs_});
        }
    }
    if (raw_ != stable_ && nowUs - rawSinceUs_ >= debounce) {
        stable_ = raw_;
        if (stable_) {
            pressStartUs_ = rawSinceUs_;
            longReported_ = false;
            pending_.push_back({ButtonEventKind::Down, rawSinceUs_, 0});
        } else {
            const std::int64_t held = rawSinceUs_ - pressStartUs_;
            pending_.push_back({ButtonEventKind::Up, rawSinceUs_, held});
            if (!longReported_) pending_.push_back({ButtonEventKind::Click, rawSinceUs_, held});
        }
    }
}

void Debouncer::edge(bool pressed, std::int64_t tUs) {
    settle(tUs);                  // what became stable before this edge counts first
    if (pressed == raw_) return;  // repeated level (missed edge): nothing new
    raw_ = pressed;
    rawSinceUs_ = tUs;
}

std::vector<ButtonEvent> Debouncer::advance(std::int64_t nowUs) {
    settle(nowUs);
    std::vector<ButtonEvent> out;
    out.swap(pending_);
    return out;
}

std::optional<std::int64_t> Debouncer::nextDeadlineUs() const {
    if (raw_ != stable_) return rawSinceUs_ + options_.debounce.count();
    if (stable_ && !longReported_) return pressStartUs_ + options_.longPress.count();
    return std::nullopt;
}

Result<std::vector<ButtonEvent>> Button::wait(std::chrono::milliseconds timeout) {
    const std::int64_t deadline = monotonicUs() + timeout.count() * 1000;
    for (;;) {
        const std::int64_t now = monotonicUs();
        auto events = poll(now);
        if (!events || !events->empty()) return events;
        if (now >= deadline) return std::vector<ButtonEvent>{};
        std::int64_t wake = deadline;
        if (auto d = nextDeadlineUs()) wake = std::min(wake, *d);
        pollfd pfd{eventFd(), POLLIN, 0};
        const int ms = static_cast<int>(std::max<std::int64_t>(0, (wake - now + 999) / 1000));
        ::poll(&pfd, pfd.fd >= 0 ? 1 : 0, ms);
    }
}

// ---- Flash and LED -----------------------------------------------------------------------

FlashOutput::FlashOutput(std::chrono::microseconds width, std::shared_ptr<FlashTimeline> timeline)
    : width_(width),
      timeline_(timeline ? std::move(timeline) : std::make_shared<FlashTimeline>()) {}

Result<FlashPulse> FlashOutput::fire() {
    FlashPulse pulse;
    pulse.startUs = monotonicUs();
    pulse.endUs = pulse.startUs + width_.count();
    // Recorded before the line goes active: whoever looks at a frame exposed during the pulse
    // must already see it.
    timeline_->record(pulse);
    if (auto r = write(true); !r) return r.error();
    // The line stays active for the width from when it went active (now ≥ start, so this is
    // never before the recorded end): a slow line write (a loaded machine, qemu) must not
    // shorten the light (under qemu-aarch64 the first write took 92 µs). The pulse keeps its
    // recorded window; the light ends the write's latency later.
    sleepUntilUs(monotonicUs() + width_.count());
    auto off = write(false);
    if (!off) return off.error();
    return pulse;
}

Result<void> StatusLed::set(LedMode mode, std::chrono::milliseconds on,
                            std::chrono::milliseconds off) {
    mode_ = mode;
    onUs_ = std::max<std::int64_t>(1000, on.count() * 1000);
    offUs_ = std::max<std::int64_t>(1000, off.count() * 1000);
    phaseStartUs_ = monotonicUs();
    const bool want = mode != LedMode::Off;
    lit_ = want;
    return write(want);
}

Result<void> StatusLed::tick(std::int64_t nowUs) {
    if (mode_ != LedMode::Blink) return {};
    const std::int64_t period = onUs_ + offUs_;
    const bool want = (nowUs - phaseStartUs_) % period < onUs_;
    if (want == lit_) return {};
    lit_ = want;
    return write(want);
}

std::optional<std::int64_t> StatusLed::nextDeadlineUs() const {
    if (mode_ != LedMode::Blink) return std::nullopt;
    const std::int64_t period = onUs_ + offUs_;
    const std::int64_t now = monotonicUs();
    const std::int64_t phase = (now - phaseStartUs_) % period;
    return now + (phase < onUs_ ? onUs_ - phase : period - phase);
}

namespace {

// ---- libgpiod 1.6 ------------------------------------------------------------------------

/// One requested line with its chip (RAII: release, then close the chip).
class GpiodLine {
  public:
    GpiodLine(gpiod_chip* chip, gpiod_line* line) : chip_(chip), line_(line) {}
    GpiodLine(const GpiodLine&) = delete;
    GpiodLine& operator=(const GpiodLine&) = delete;
    ~GpiodLine() {
        if (line_ && requested_) gpiod_line_release(line_);
        if (chip_) gpiod_chip_close(chip_);
    }
    gpiod_line* get() const { return line_; }
    void markRequested() { requested_ = true; }

  private:
    gpiod_chip* chip_;
    gpiod_line* line_;
    bool requested_ = false;
};

std::string chipHint() {
    std::error_code ec;
    bool any = false;
    for (const auto& e : std::filesystem::directory_iterator("/dev", ec))
        if (e.path().filename().string().rfind("gpiochip", 0) == 0) any = true;
    return any ? ""
               : " (this machine has no /dev/gpiochip*: no GPIO controller, or its driver is "
                 "not loaded; use the 'sim' GPIO backend for tests)";
}

Result<std::unique_ptr<GpiodLine>> findLine(const LineSpec& spec) {
    if (spec.name.empty() && spec.offset < 0)
        return makeError(Errc::BadInput, "GPIO line needs an offset or a name");
    gpiod_chip* chip = nullptr;
    gpiod_line* line = nullptr;
    if (spec.chip.empty()) {
        if (spec.name.empty()) return makeError(Errc::BadInput, "GPIO line by offset needs a chip");
        line = gpiod_line_find(spec.name.c_str());
        if (!line)
            return makeError(Errc::NoDevice, "GPIO line named '" + spec.name +
                                                 "' not found on any chip" + chipHint());
        chip = gpiod_line_get_chip(line);
        return std::make_unique<GpiodLine>(chip, line);
    }
    chip = gpiod_chip_open_lookup(spec.chip.c_str());
    if (!chip) {
        const int err = errno;
        return makeError(err == EACCES ? Errc::IoError : Errc::NoDevice,
                         "cannot open GPIO chip '" + spec.chip + "': " + std::strerror(err) +
                             (err == EACCES ? " (is the user in group 'gpio'?)" : chipHint()));
    }
    line = spec.name.empty() ? gpiod_chip_get_line(chip, static_cast<unsigned>(spec.offset))
                             : gpiod_chip_find_line(chip, spec.name.c_str());
    if (!line) {
        const unsigned n = gpiod_chip_num_lines(chip);
        gpiod_chip_close(chip);
        return makeError(Errc::NoDevice, "GPIO " + spec.describe() + " not found (chip has " +
                                             std::to_string(n) + " lines)");
    }
    return std::make_unique<GpiodLine>(chip, line);
}

Error requestError(const LineSpec& spec, const char* what) {
    const int err = errno;
    return makeError(err == EBUSY ? Errc::Busy : Errc::IoError,
                     std::string("cannot request GPIO ") + spec.describe() + " as " + what + ": " +
                         std::strerror(err) +
                         (err == EBUSY ? " (held by another program: gpioinfo shows which)" : ""));
}

class GpiodButton final : public Button {
  public:
    GpiodButton(std::unique_ptr<GpiodLine> line, DebounceOptions d, bool pressed)
        : line_(std::move(line)), deb_(d, pressed) {}
    int eventFd() const override { return gpiod_line_event_get_fd(line_->get()); }
    Result<std::vector<ButtonEvent>> poll(std::int64_t nowUs) override {
        for (;;) {
            pollfd pfd{eventFd(), POLLIN, 0};
            if (::poll(&pfd, 1, 0) <= 0 || !(pfd.revents & POLLIN)) break;
            gpiod_line_event ev[16];
            const int n = gpiod_line_event_read_multiple(line_->get(), ev, 16);
            if (n < 0)
                return makeError(Errc::IoError, std::string("reading GPIO button events: ") +
                                                    std::strerror(errno));
            for (int i = 0; i < n; ++i) {
                // With the ACTIVE_LOW request flag the kernel reports the logical level, so a
                // rising edge is a press either way. Timestamps are CLOCK_MONOTONIC (Linux ≥ 5.7).
                const std::int64_t t = static_cast<std::int64_t>(ev[i].ts.tv_sec) * 1'000'000 +
                                       ev[i].ts.tv_nsec / 1000;
                deb_.edge(ev[i].event_type == GPIOD_LINE_EVENT_RISING_EDGE, t);
            }
        }
        return deb_.advance(nowUs);
    }
    std::optional<std::int64_t> nextDeadlineUs() const override { return deb_.nextDeadlineUs(); }

  private:
    std::unique_ptr<GpiodLine> line_;
    Debouncer deb_;
};

class GpiodFlash final : public FlashOutput {
  public:
    GpiodFlash(std::unique_ptr<GpiodLine> line, std::chrono::microseconds w,
               std::shared_ptr<FlashTimeline> t)
        : FlashOutput(w, std::move(t)), line_(std::move(line)) {}

  protected:
    Result<void> write(bool active) override {
        if (gpiod_line_set_value(line_->get(), active ? 1 : 0) < 0)
            return makeError(Errc::IoError,
                             std::string("setting the flash line: ") + std::strerror(errno));
        return {};
    }

  private:
    std::unique_ptr<GpiodLine> line_;
};

class GpiodLed final : public StatusLed {
  public:
    explicit GpiodLed(std::unique_ptr<GpiodLine> line) : line_(std::move(line)) {}

  protected:
    Result<void> write(bool on) override {
        if (gpiod_line_set_value(line_->get(), on ? 1 : 0) < 0)
            return makeError(Errc::IoError,
                             std::string("setting the status LED line: ") + std::strerror(errno));
        return {};
    }

  private:
    std::unique_ptr<GpiodLine> line_;
};

Result<std::unique_ptr<GpiodLine>> requestOutput(const LineSpec& spec, const std::string& consumer,
                                                 const char* what) {
    auto line = findLine(spec);
    if (!line) return line.error();
    const int flags = spec.activeLow ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
    if (gpiod_line_request_output_flags((*line)->get(), consumer.c_str(), flags, 0) < 0)
        return requestError(spec, what);
    (*line)->markRequested();
    return std::move(*line);
}

}  // namespace

Result<Gpio> openGpio(const GpioOptions& options, std::shared_ptr<FlashTimeline> timeline) {
    if (!timeline) timeline = std::make_shared<FlashTimeline>();
    Gpio gpio;
    if (options.backend == "sim") return openSimGpio(options, std::move(timeline));
    if (options.backend != "libgpiod")
        return makeError(Errc::BadInput,
                         "GPIO backend '" + options.backend + "' unknown (libgpiod or sim)");
    if (options.button) {
        const LineSpec& spec = *options.button;
        auto line = findLine(spec);
        if (!line) return line.error();
        int flags = spec.activeLow ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
        switch (options.buttonBias) {
            case LineBias::AsIs:
                break;
            case LineBias::Disabled:
                flags |= GPIOD_LINE_REQUEST_FLAG_BIAS_DISABLE;
                break;
            case LineBias::PullUp:
                flags |= GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_UP;
                break;
            case LineBias::PullDown:
                flags |= GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_DOWN;
                break;
        }
        if (gpiod_line_request_both_edges_events_flags((*line)->get(), options.consumer.c_str(),
                                                       flags) < 0)
            return requestError(spec, "button input");
        (*line)->markRequested();
        const int v = gpiod_line_get_value((*line)->get());
        gpio.button = std::make_unique<GpiodButton>(std::move(*line), options.debounce, v == 1);
    }
    if (options.flash) {
        auto line = requestOutput(*options.flash, options.consumer, "flash output");
        if (!line) return line.error();
        gpio.flash = std::make_unique<GpiodFlash>(std::move(*line), options.flashWidth, timeline);
    }
    if (options.led) {
        auto line = requestOutput(*options.led, options.consumer, "status LED output");
        if (!line) return line.error();
        gpio.led = std::make_unique<GpiodLed>(std::move(*line));
    }
    return gpio;
}

}  // namespace headbooth::capture
