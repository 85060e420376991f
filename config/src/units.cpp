#include "headbooth/config/units.h"

#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>

namespace headbooth::config {
namespace {

struct Unit {
    std::string_view name;
    long double factor;
};

bool equalsIgnoreCase(std::string_view a, std::string_view b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
        if (std::tolower(static_cast<unsigned char>(a[i])) !=
            std::tolower(static_cast<unsigned char>(b[i])))
            return false;
    return true;
}

/// Splits "1.5GiB" style text into terms of (number, unit) and sums number × factor. Returns
/// nullopt on syntax errors, unknown units, a missing unit, or values beyond int64. Numbers are
/// read as long double, whose 64-bit mantissa holds every integer up to int64's range exactly, so
/// a formatted count such as "16000002359999999us" reads back as the same count.
template <std::size_t N>
std::optional<long double> parseTerms(std::string_view text, const std::array<Unit, N>& units,
                                      bool caseInsensitive, bool single) {
    std::size_t i = 0;
    auto skipSpace = [&] {
        while (i < text.size() && text[i] == ' ') ++i;
    };
    long double total = 0;
    int terms = 0;
    skipSpace();
    while (i < text.size()) {
        if (single && terms == 1) return std::nullopt;
        const std::size_t numStart = i;
        while (i < text.size() && (std::isdigit(static_cast<unsigned char>(text[i])) != 0)) ++i;
        if (i < text.size() && text[i] == '.') {
            ++i;
            const std::size_t fracStart = i;
            while (i < text.size() && (std::isdigit(static_cast<unsigned char>(text[i])) != 0)) ++i;
            if (i == fracStart) return std::nullopt;
        }
        if (i == numStart || text[numStart] == '.') return std::nullopt;
        long double number = 0;
        const auto [ptr, ec] = std::from_chars(text.data() + numStart, text.data() + i, number);
        if (ec != std::errc() || ptr != text.data() + i || !std::isfinite(number))
            return std::nullopt;
        skipSpace();
        const std::size_t unitStart = i;
        while (i < text.size() && (std::isalpha(static_cast<unsigned char>(text[i])) != 0)) ++i;
        const std::string_view unitText = text.substr(unitStart, i - unitStart);
        if (unitText.empty()) return std::nullopt;
        const Unit* unit = nullptr;
        for (const Unit& u : units)
            if (caseInsensitive ? equalsIgnoreCase(u.name, unitText) : u.name == unitText)
                unit = &u;
        if (unit == nullptr) return std::nullopt;
        total += number * unit->factor;
        if (total > static_cast<long double>(std::numeric_limits<std::int64_t>::max()))
            return std::nullopt;
        ++terms;
        skipSpace();
    }
    if (terms == 0) return std::nullopt;
    return total;
}

constexpr std::array<Unit, 6> kDurationUnits{
    {{"us", 1.0L}, {"ms", 1e3L}, {"s", 1e6L}, {"min", 60e6L}, {"h", 3600e6L}, {"d", 86400e6L}}};

constexpr std::array<Unit, 10> kSizeUnits{{{"B", 1.0L},
                                           {"kB", 1e3L},
                                           {"MB", 1e6L},
                                           {"GB", 1e9L},
                                           {"TB", 1e12L},
                                           {"KiB", 1024.0L},
                                           {"MiB", 1024.0L * 1024},
                                           {"GiB", 1024.0L * 1024 * 1024},
                                           {"TiB", 1024.0L * 1024 * 1024 * 1024},
                                           {"KB", 1e3L}}};

}  // namespace

std::optional<Duration> parseDuration(std::string_view text) {
    const auto us = parseTerms(text, kDurationUnits, false, false);
    if (!us) return std::nullopt;
    const long double rounded = std::round(*us);
    if (rounded > static_cast<long double>(std::numeric_limits<std::int64_t>::max() / 2))
        return std::nullopt;
    return Duration(static_cast<std::int64_t>(rounded));
}

std::string formatDuration(Duration d) {
    const std::int64_t us = d.count();
    if (us == 0) return "0s";
    for (auto it = kDurationUnits.rbegin(); it != kDurationUnits.rend(); ++it) {
        const auto factor = static_cast<std::int64_t>(it->factor);
        if (us % factor == 0) return std::to_string(us / factor) + std::string(it->name);
    }
    return std::to_string(us) + "us";
}

std::optional<ByteSize> parseByteSize(std::string_view text) {
    const auto bytes = parseTerms(text, kSizeUnits, true, true);
    if (!bytes) return std::nullopt;
    return ByteSize{static_cast<std::uint64_t>(std::round(*bytes))};
}

std::string formatByteSize(ByteSize s) {
    if (s.bytes == 0) return "0B";
    static constexpr std::array<std::pair<std::string_view, std::uint64_t>, 8> kOrder{
        {{"TiB", 1ULL << 40},
         {"GiB", 1ULL << 30},
         {"MiB", 1ULL << 20},
         {"KiB", 1ULL << 10},
         {"TB", 1'000'000'000'000ULL},
         {"GB", 1'000'000'000ULL},
         {"MB", 1'000'000ULL},
         {"kB", 1'000ULL}}};
    for (const auto& [name, factor] : kOrder)
        if (s.bytes % factor == 0) return std::to_string(s.bytes / factor) + std::string(name);
    return std::to_string(s.bytes) + "B";
}

std::optional<Rgb8> parseRgb8(std::string_view text) {
    if (text.size() != 7 || text[0] != '#') return std::nullopt;
    std::uint8_t c[3];
    for (int k = 0; k < 3; ++k) {
        const char* first = text.data() + 1 + 2 * k;
        for (int j = 0; j < 2; ++j)
            if (std::isxdigit(static_cast<unsigned char>(first[j])) == 0) return std::nullopt;
        unsigned value = 0;
        std::from_chars(first, first + 2, value, 16);
        c[k] = static_cast<std::uint8_t>(value);
    }
    return Rgb8{c[0], c[1], c[2]};
}

std::string formatRgb8(Rgb8 c) {
    char buf[8];
    std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c.r, c.g, c.b);
    return buf;
}

}  // namespace headbooth::config
