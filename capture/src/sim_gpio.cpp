#include "headbooth/capture/sim_gpio.h"

#include <sys/eventfd.h>
#include <unistd.h>

#include "headbooth/capture/clock.h"

namespace headbooth::capture {

SimGpio::SimGpio() : eventFd_(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK)) {}
SimGpio::~SimGpio() {
    if (eventFd_ >= 0) ::close(eventFd_);
}

void SimGpio::setButton(bool pressed, std::optional<std::int64_t> tUs) {
    std::lock_guard lock(mutex_);
    edges_.emplace_back(pressed, tUs ? *tUs : monotonicUs());
    const std::uint64_t one = 1;
    [[maybe_unused]] auto n = ::write(eventFd_, &one, sizeof one);
}

std::vector<std::pair<bool, std::int64_t>> SimGpio::takeEdges() {
    std::lock_guard lock(mutex_);
    std::uint64_t v;
    [[maybe_unused]] auto n = ::read(eventFd_, &v, sizeof v);
    std::vector<std::pair<bool, std::int64_t>> out(edges_.begin(), edges_.end());
    edges_.clear();
    return out;
}

void SimGpio::recordFlash(bool physical, bool active) {
    std::lock_guard lock(mutex_);
    const std::int64_t now = monotonicUs();
    flash_.push_back({now, physical});
    if (active)
        pulses_.push_back({now, now});
    else if (!pulses_.empty())
        pulses_.back().endUs = now;
}

void SimGpio::recordLed(bool physical) {
    std::lock_guard lock(mutex_);
    led_.push_back({monotonicUs(), physical});
}

std::vector<FlashPulse> SimGpio::flashPulses() const {
    std::lock_guard lock(mutex_);
    return pulses_;
}
std::vector<SimGpio::Level> SimGpio::flashLevels() const {
    std::lock_guard lock(mutex_);
    return flash_;
}
std::vector<SimGpio::Level> SimGpio::ledLevels() const {
    std::lock_guard lock(mutex_);
    return led_;
}

namespace {

class SimButton final : public Button {
  public:
    SimButton(std::shared_ptr<SimGpio> sim, DebounceOptions d) : sim_(std::move(sim)), deb_(d) {}
    int eventFd() const override { return sim_->eventFd(); }
    Result<std::vector<ButtonEvent>> poll(std::int64_t nowUs) override {
        for (const auto& [pressed, t] : sim_->takeEdges()) deb_.edge(pressed, t);
        return deb_.advance(nowUs);
    }
    std::optional<std::int64_t> nextDeadlineUs() const override { return deb_.nextDeadlineUs(); }

  private:
    std::shared_ptr<SimGpio> sim_;
    Debouncer deb_;
};

class SimFlash final : public FlashOutput {
  public:
    SimFlash(std::shared_ptr<SimGpio> sim, bool activeLow, std::chrono::microseconds w,
             std::shared_ptr<FlashTimeline> t)
        : FlashOutput(w, std::move(t)), sim_(std::move(sim)), activeLow_(activeLow) {}

  protected:
    Result<void> write(bool active) override {
        sim_->recordFlash(active != activeLow_, active);
        return {};
    }

  private:
    std::shared_ptr<SimGpio> sim_;
    bool activeLow_;
};

class SimLed final : public StatusLed {
  public:
    SimLed(std::shared_ptr<SimGpio> sim, bool activeLow)
        : sim_(std::move(sim)), activeLow_(activeLow) {}

  protected:
    Result<void> write(bool on) override {
        sim_->recordLed(on != activeLow_);
        return {};
    }

  private:
    std::shared_ptr<SimGpio> sim_;
    bool activeLow_;
};

}  // namespace

Gpio openSimGpio(const GpioOptions& options, std::shared_ptr<FlashTimeline> timeline) {
    if (!timeline) timeline = std::make_shared<FlashTimeline>();
    Gpio gpio;
    gpio.sim = std::make_shared<SimGpio>();
    if (options.button) gpio.button = std::make_unique<SimButton>(gpio.sim, options.debounce);
    if (options.flash)
        gpio.flash = std::make_unique<SimFlash>(gpio.sim, options.flash->activeLow,
                                                options.flashWidth, timeline);
    if (options.led) gpio.led = std::make_unique<SimLed>(gpio.sim, options.led->activeLow);
    return gpio;
}

}  // namespace headbooth::capture
