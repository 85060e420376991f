// Field table of [rig] (headbooth/config/rig.h).
#include "schema.h"

namespace headbooth::config::detail {
using namespace std::chrono_literals;

void describe(Schema<RigConfig>& s) {
    s.field("settle_time", &RigConfig::settleTime,
            "How long auto exposure and white balance run, counted from the cameras' start or "
            "the end of the last capture, before they are locked for the ambient and flash frames.")
        .range(0s, 10s);
    s.field("flash_pulse", &RigConfig::flashPulse, "Width of the flash trigger pulse.")
        .range(100us, 1s);
    s.field("brightness_jump", &RigConfig::brightnessJump,
            "Minimum relative gain in mean brightness that proves the flash fired (0.2 = 20%).")
        .range(0.0, 10.0);
    s.field("retries", &RigConfig::retries, "Capture attempts after the first one fails.")
        .range(0, 10);
    s.field("retry_delay", &RigConfig::retryDelay, "Pause between attempts.").range(0s, 60s);
    s.field("capture_timeout", &RigConfig::captureTimeout,
            "Longest time for a whole capture, settle and flash retries included.")
        .range(100ms, 120s);
}

}  // namespace headbooth::config::detail
