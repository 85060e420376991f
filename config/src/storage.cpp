// Field table of [storage] (headbooth/config/storage.h).
#include "schema.h"

namespace headbooth::config::detail {
using namespace std::chrono_literals;

void describe(Schema<StorageConfig>& s) {
    s.field("state_dir", &StorageConfig::stateDir, "Sessions live in <state_dir>/sessions/.")
        .check([](const std::string& v) {
            return v.empty() || v.front() != '/' ? "must be an absolute path" : "";
        });
    s.section("retention", &StorageConfig::retention,
              "Deleting old sessions; never deletes unprocessed captures. 0 disables a limit.");
}

void describe(Schema<RetentionConfig>& s) {
    s.field("max_age", &RetentionConfig::maxAge, "Delete sessions older than this.")
        .range(0s, std::chrono::hours(24 * 3650));
    s.field("max_size", &RetentionConfig::maxSize, "Delete the oldest sessions above this total.");
    s.field("min_free", &RetentionConfig::minFree,
            "Delete the oldest sessions while the file system has less free space.");
}

}  // namespace headbooth::config::detail
