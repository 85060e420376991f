// Scalar conversions of the field tables, and the edit-distance suggestion.
#include "schema.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>

namespace headbooth::config::detail {
namespace {

std::string shortText(const std::string& s) {
    constexpr std::size_t kMax = 40;
    if (s.size() <= kMax) return quote(s);
    std::size_t cut = kMax;
    while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;  // UTF-8
    return quote(s.substr(0, cut)) + "...";
}

bool expectKind(const Value& v, Value::Kind kind, const char* what, std::string& error) {
    if (v.kind == kind) return true;
    error = std::string("expected ") + what + ", got " + describeValue(v);
    return false;
}

}  // namespace

std::string describeValue(const Value& v) {
    switch (v.kind) {
        case Value::Kind::String:
            return "a string " + shortText(v.text);
        case Value::Kind::Integer:
            return "an integer " + std::to_string(v.integer);
        case Value::Kind::Float:
            return "a number " + toToml(v.real);
        case Value::Kind::Boolean:
            return v.boolean ? "true" : "false";
        case Value::Kind::DateTime:
            return "a date/time";
        case Value::Kind::Array:
            return "an array";
        case Value::Kind::Table:
            return "a table";
    }
    return "a value";
}

std::string quote(std::string_view s) {
    std::string out = "\"";
    for (const char ch : s) {
        const auto c = static_cast<unsigned char>(ch);
        switch (ch) {
            case '"':
                out += "\\\"";
                break;
            case '\\':
                out += "\\\\";
                break;
            case '\n':
                out += "\\n";
                break;
            case '\t':
                out += "\\t";
                break;
            case '\r':
                out += "\\r";
                break;
            default:
                if (c < 0x20 || c == 0x7f) {
                    char buf[8];
                    std::snprintf(buf, sizeof buf, "\\u%04x", c);
                    out += buf;
                } else {
                    out += ch;
                }
        }
    }
    return out + "\"";
}

bool parseScalar(const Value& v, bool& out, std::string& error) {
    if (!expectKind(v, Value::Kind::Boolean, "true or false", error)) return false;
    out = v.boolean;
    return true;
}

bool parseScalar(const Value& v, std::int64_t& out, std::string& error) {
    if (!expectKind(v, Value::Kind::Integer, "an integer", error)) return false;
    out = v.integer;
    return true;
}

bool parseScalar(const Value& v, int& out, std::string& error) {
    std::int64_t wide = 0;
    if (!parseScalar(v, wide, error)) return false;
    if (wide < std::numeric_limits<int>::min() || wide > std::numeric_limits<int>::max()) {
        error = std::to_string(wide) + " is out of range";
        return false;
    }
    out = static_cast<int>(wide);
    return true;
}

bool parseScalar(const Value& v, double& out, std::string& error) {
    if (v.kind == Value::Kind::Integer) {
        out = static_cast<double>(v.integer);
        return true;
    }
    if (!expectKind(v, Value::Kind::Float, "a number", error)) return false;
    if (!std::isfinite(v.real)) {
        error = "expected a finite number, got " + toToml(v.real);
        return false;
    }
    out = v.real;
    return true;
}

bool parseScalar(const Value& v, std::string& out, std::string& error) {
    if (!expectKind(v, Value::Kind::String, "a string", error)) return false;
    out = v.text;
    return true;
}

bool parseScalar(const Value& v, Duration& out, std::string& error) {
    if (v.kind != Value::Kind::String) {
        error =
            "expected a duration with a unit such as \"300ms\" or \"2s\", got " + describeValue(v);
        return false;
    }
    auto d = parseDuration(v.text);
    if (!d) {
        error = shortText(v.text) + " is not a duration (use e.g. \"300ms\", \"2s\", \"5min\")";
        return false;
    }
    out = *d;
    return true;
}

bool parseScalar(const Value& v, ByteSize& out, std::string& error) {
    if (v.kind != Value::Kind::String) {
        error =
            "expected a size with a unit such as \"50GiB\" or \"500MB\", got " + describeValue(v);
        return false;
    }
    auto s = parseByteSize(v.text);
    if (!s) {
        error = shortText(v.text) + " is not a size (use e.g. \"50GiB\", \"500MB\")";
        return false;
    }
    out = *s;
    return true;
}

bool parseScalar(const Value& v, Rgb8& out, std::string& error) {
    if (!expectKind(v, Value::Kind::String, "a colour \"#rrggbb\"", error)) return false;
    auto c = parseRgb8(v.text);
    if (!c) {
        error = shortText(v.text) + " is not a colour (use \"#rrggbb\", e.g. \"#808080\")";
        return false;
    }
    out = *c;
    return true;
}

bool parseScalar(const Value& v, GpioLineRef& out, std::string& error) {
    if (v.kind == Value::Kind::Integer) {
        if (v.integer < 0 || v.integer > 1023) {
            error = std::to_string(v.integer) + " is out of range (line offsets 0 to 1023)";
            return false;
        }
        out = GpioLineRef{.offset = static_cast<unsigned>(v.integer), .name = {}};
        return true;
    }
    if (v.kind == Value::Kind::String && !v.text.empty()) {
        out = GpioLineRef{.offset = std::nullopt, .name = v.text};
        return true;
    }
    error = "expected a line offset (17) or a line name (\"GPIO17\"), got " + describeValue(v);
    return false;
}

std::string toToml(bool v) {
    return v ? "true" : "false";
}
std::string toToml(int v) {
    return std::to_string(v);
}
std::string toToml(std::int64_t v) {
    return std::to_string(v);
}

std::string toToml(double v) {
    if (std::isnan(v)) return "nan";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    // Shortest text that reads back to the same double, always with a '.' or exponent so that
    // TOML reads it as a float.
    char buf[64];
    const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
    std::string s(buf, ec == std::errc() ? end : buf);
    if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
    return s;
}

std::string toToml(const std::string& v) {
    return quote(v);
}
std::string toToml(Duration v) {
    return quote(formatDuration(v));
}
std::string toToml(ByteSize v) {
    return quote(formatByteSize(v));
}
std::string toToml(Rgb8 v) {
    return quote(formatRgb8(v));
}
std::string toToml(const GpioLineRef& v) {
    return v.offset ? std::to_string(*v.offset) : quote(v.name);
}

std::string typeName(Tag<bool>) {
    return "boolean";
}
std::string typeName(Tag<int>) {
    return "integer";
}
std::string typeName(Tag<std::int64_t>) {
    return "integer";
}
std::string typeName(Tag<double>) {
    return "number";
}
std::string typeName(Tag<std::string>) {
    return "string";
}
std::string typeName(Tag<Duration>) {
    return "duration";
}
std::string typeName(Tag<ByteSize>) {
    return "size";
}
std::string typeName(Tag<Rgb8>) {
    return "colour \"#rrggbb\"";
}
std::string typeName(Tag<GpioLineRef>) {
    return "line offset or name";
}

std::optional<std::string> closest(std::string_view word,
                                   const std::vector<std::string>& candidates) {
    // Optimal string alignment distance: insertions, deletions, substitutions and adjacent
    // transpositions each cost 1, so "flash_pluse" is 1 away from "flash_pulse".
    auto distance = [](std::string_view a, std::string_view b) {
        const std::size_t n = a.size(), m = b.size();
        std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
        for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
        for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
        for (std::size_t i = 1; i <= n; ++i)
            for (std::size_t j = 1; j <= m; ++j) {
                const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
                d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
                if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
                    d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
            }
        return d[n][m];
    };
    if (word.size() > 64) return std::nullopt;  // not a typo of any key; keeps this cheap
    std::optional<std::string> best;
    std::size_t bestDistance = std::numeric_limits<std::size_t>::max();
    for (const std::string& c : candidates) {
        const std::size_t dist = distance(word, c);
        if (dist < bestDistance) {
            bestDistance = dist;
            best = c;
        }
    }
    // Close enough to be a typo: at most a third of the word's letters wrong (at least 1, at
    // most 3).
    const std::size_t limit = std::clamp<std::size_t>(word.size() / 3, 1, 3);
    if (!best || bestDistance > limit || bestDistance == 0) return std::nullopt;
    return best;
}

}  // namespace headbooth::config::detail
