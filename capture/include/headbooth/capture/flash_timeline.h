#pragma once
// Where flash pulses are recorded. The flash output writes to it; the fixture camera reads it to
// decide which replayed frame was "lit" (docs/architecture.md §6: the sim flash and fixture cameras
// model the real flash together). Thread-safe.

#include <cstdint>
#include <mutex>
#include <vector>

namespace headbooth::capture {

/// One light pulse, CLOCK_MONOTONIC microseconds; the light is on during [startUs, endUs).
struct FlashPulse {
    std::int64_t startUs = 0;
    std::int64_t endUs = 0;
};

/// Whether an exposure [startUs, startUs + exposureUs) was lit by the whole pulse, or the pulse
/// lasted through the whole exposure: one interval contains the other. Covers a short xenon
/// pulse inside the exposure and a long LED pulse around it; a partial overlap (half-lit frame
/// of a rolling shutter) does not count.
inline bool litByPulse(std::int64_t startUs, std::int64_t exposureUs, const FlashPulse& p) {
    const std::int64_t endUs = startUs + exposureUs;
    const bool pulseInside = p.startUs >= startUs && p.endUs <= endUs;
    const bool exposureInside = startUs >= p.startUs && endUs <= p.endUs;
    return pulseInside || exposureInside;
}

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
