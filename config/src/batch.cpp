// Field table of [batch] (headbooth/config/batch.h).
#include "schema.h"

namespace headbooth::config::detail {
using namespace std::chrono_literals;

void describe(Schema<BatchConfig>& s) {
    s.field("jobs", &BatchConfig::jobs, "Sessions processed in parallel (0 = one per CPU core).")
        .range(0, 256);
    s.field("session_timeout", &BatchConfig::sessionTimeout,
            "A session taking longer is abandoned and marked failed.")
        .range(1s, 24h);
    s.field("yield_to_booth", &BatchConfig::yieldToBooth,
            "Pause batch work while the booth captures or processes a visitor.");
}

}  // namespace headbooth::config::detail
