#pragma once
// Where flash pulses are recorded. The flash output writes to it; the fixture camera reads it to
// decide which replayed frame was "lit" (DESIGN.md §6: the sim flash and fixture cameras model
// the real flash together). Thread-safe.

#include <cstdint>
#include <mutex>
#include <vector>

namespace headbooth::capture {

/// One light pulse, CLOCK_MONOTONIC microseconds; the light is on during [startUs, endUs).
struct FlashPulse {
    std::int64_t startUs = 0;
    std::int64_t endUs = 0;
};

class FlashTimeline {
public:
    void record(FlashPulse pulse) {
        std::lock_guard lock(mutex_);
        pulses_.push_back(pulse);
    }
    std::vector<FlashPulse> pulses() const {
        std::lock_guard lock(mutex_);
        return pulses_;
    }

private:
    mutable std::mutex mutex_;
    std::vector<FlashPulse> pulses_;
};

}  // namespace headbooth::capture
