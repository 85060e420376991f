#pragma once
// One time base for the capture layer: CLOCK_MONOTONIC in microseconds. V4L2 buffer timestamps
// (V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC), libcamera SensorTimestamp, gpiod line events
// (1.6 reports CLOCK_MONOTONIC unless the line asks for realtime) and the sim all use it, so a
// frame's exposure and a flash pulse can be compared directly.

#include <cstdint>
#include <ctime>

namespace headbooth::capture {

inline std::int64_t monotonicUs() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

/// Sleeps until the monotonic time `us` (returns at once when it has passed).
void sleepUntilUs(std::int64_t us);

}  // namespace headbooth::capture
