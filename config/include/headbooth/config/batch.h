#pragma once
// [batch]: `headbooth batch` reprocessing (docs/architecture.md §8).

#include "headbooth/config/units.h"

namespace headbooth::config {

struct BatchConfig {
    int jobs = 0;  ///< parallel sessions; 0: one per CPU core
    Duration sessionTimeout = std::chrono::minutes(5);
    bool yieldToBooth = true;  ///< pause while the booth is capturing or processing
};

}  // namespace headbooth::config
