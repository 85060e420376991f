#pragma once
// [storage]: where sessions live and how long they stay (docs/architecture.md §8).

#include <string>

#include "headbooth/config/units.h"

namespace headbooth::config {

/// Retention never deletes unprocessed raw captures. Zero disables a limit.
struct RetentionConfig {
    Duration maxAge = std::chrono::hours(24 * 30);
    ByteSize maxSize{50ULL << 30};
    ByteSize minFree{2ULL << 30};
};

struct StorageConfig {
    std::string stateDir = "/var/lib/headbooth";  ///< sessions in <state_dir>/sessions/
    RetentionConfig retention;
};

}  // namespace headbooth::config
