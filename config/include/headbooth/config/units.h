#pragma once
// Value types with units used by the config structs: durations ("300ms", "2s", "5min", "30d"),
// byte sizes ("50GiB", "500MB") and RGB colours ("#808080"). Parsing and canonical formatting
// live here so that CLI options and other readers accept exactly what the config files accept.

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace headbooth::config {

/// Durations are kept in microseconds (the finest unit the config accepts).
using Duration = std::chrono::microseconds;

/// Parses a duration: one or more `<number><unit>` terms, e.g. "300ms", "1.5s", "1h30min".
/// Units: us, ms, s, min, h, d. A number without a unit is rejected (ambiguous). Returns
/// nullopt when the text is not a duration or does not fit.
std::optional<Duration> parseDuration(std::string_view text);
/// Canonical form, the largest unit that represents the value exactly: "300ms", "2s", "30d".
std::string formatDuration(Duration d);

/// A byte count. Kept as a struct so it cannot be mixed up with counts of other things.
struct ByteSize {
    std::uint64_t bytes = 0;
    friend auto operator<=>(const ByteSize&, const ByteSize&) = default;
};
/// Parses "50GiB", "1.5GiB", "500MB", "4096B". Binary units KiB MiB GiB TiB (1024-based) and
/// decimal units kB/KB MB GB TB (1000-based); "B" or no unit for bytes.
std::optional<ByteSize> parseByteSize(std::string_view text);
/// Canonical form, the largest binary (else decimal) unit that represents the value exactly.
std::string formatByteSize(ByteSize s);

/// 8-bit sRGB colour written "#rrggbb" in config files.
struct Rgb8 {
    std::uint8_t r = 0, g = 0, b = 0;
    friend bool operator==(const Rgb8&, const Rgb8&) = default;
};
std::optional<Rgb8> parseRgb8(std::string_view text);
std::string formatRgb8(Rgb8 c);

}  // namespace headbooth::config
