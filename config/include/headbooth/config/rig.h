#pragma once
// [rig]: timing of one capture (exposure lock, flash, frame selection) and its retries.

#include "headbooth/config/units.h"

namespace headbooth::config {

struct RigConfig {
    Duration settleTime = std::chrono::milliseconds(500);  ///< after exposure lock, before flash
    Duration flashPulse = std::chrono::milliseconds(20);   ///< flash trigger pulse width
    double brightnessJump = 0.2;  ///< min relative mean-brightness gain of the flash frame
    int retries = 2;
    Duration retryDelay = std::chrono::milliseconds(500);
    Duration captureTimeout = std::chrono::seconds(5);
};

}  // namespace headbooth::config
