#pragma once
// The one timestamp format headbooth writes into capture.json, report.json and logs: ISO 8601
// UTC with a trailing Z ("2026-12-12T17:05:08Z"), so files from booths in different time zones
// sort and compare as text.

#include <ctime>
#include <string>

namespace headbooth {

/// The current wall-clock time, UTC, to the second, as "YYYY-MM-DDTHH:MM:SSZ".
inline std::string utcTimestamp() {
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

}  // namespace headbooth
