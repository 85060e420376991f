#pragma once
// [logging]: levels for the log categories of headbooth/config/log.h. The environment variable
// HEADBOOTH_LOG overrides these (see docs/config.md).

#include "headbooth/config/enum_names.h"

namespace headbooth::config {

enum class LogLevel { Default, Trace, Debug, Info, Warn, Error, Critical, Off };
/// Level names; "default" (inherit logging.level) is only valid per category.
inline constexpr EnumTable<LogLevel, 8> kLogLevels{{{LogLevel::Default, "default"},
                                                    {LogLevel::Trace, "trace"},
                                                    {LogLevel::Debug, "debug"},
                                                    {LogLevel::Info, "info"},
                                                    {LogLevel::Warn, "warn"},
                                                    {LogLevel::Error, "error"},
                                                    {LogLevel::Critical, "critical"},
                                                    {LogLevel::Off, "off"}}};
constexpr std::string_view toString(LogLevel v) {
    return nameOf(kLogLevels, v);
}

/// [logging.categories]: one level per category, "default" uses logging.level.
struct LogCategoryLevels {
    LogLevel capture = LogLevel::Default;
    LogLevel pipeline = LogLevel::Default;
    LogLevel display = LogLevel::Default;
    LogLevel booth = LogLevel::Default;
    LogLevel config = LogLevel::Default;
    LogLevel batch = LogLevel::Default;
};

struct LoggingConfig {
    LogLevel level = LogLevel::Info;
    LogCategoryLevels categories;
};

}  // namespace headbooth::config
