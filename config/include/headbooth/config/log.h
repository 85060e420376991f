#pragma once
// Per-category logging on stderr (spdlog).
//
//   #include "headbooth/config/log.h"
//   headbooth::log::get(headbooth::log::Category::Capture)->warn("{}: grab timed out", dev);
//
// Output style is picked once from the environment: under systemd (JOURNAL_STREAM names our
// stderr) plain lines with a journald priority prefix ("<4>[capture] ..."), on a terminal
// coloured lines with a time stamp, otherwise plain lines with date and time. Levels come from
// [logging] via configure(), and HEADBOOTH_LOG overrides them: "debug" (every category),
// "capture=debug,pipeline=warn", or both ("info,capture=trace").

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <spdlog/logger.h>

#include "headbooth/config/logging.h"

namespace headbooth::log {

enum class Category { Capture, Pipeline, Display, Booth, Config, Batch };
inline constexpr std::array<Category, 6> kCategories{Category::Capture, Category::Pipeline,
                                                     Category::Display, Category::Booth,
                                                     Category::Config,  Category::Batch};
/// "capture", "pipeline", "display", "booth", "config", "batch".
std::string_view name(Category c);
std::optional<Category> categoryFromName(std::string_view name);

/// The logger of one category. Thread-safe; the pointer stays valid for the whole program.
/// Until configure() runs, every category logs at info (or as HEADBOOTH_LOG says).
const std::shared_ptr<spdlog::logger>& get(Category c);

/// Applies [logging] and then the HEADBOOTH_LOG environment variable (which wins). Returns
/// one sentence per HEADBOOTH_LOG item that was ignored because it made no sense.
std::vector<std::string> configure(const config::LoggingConfig& cfg);
/// Same with an explicit HEADBOOTH_LOG value (nullptr: unset).
std::vector<std::string> configure(const config::LoggingConfig& cfg, const char* envSpec);

/// A parsed HEADBOOTH_LOG value.
struct LevelSpec {
    std::optional<spdlog::level::level_enum> all;                            ///< "debug"
    std::vector<std::pair<Category, spdlog::level::level_enum>> categories;  ///< "capture=debug"
    std::vector<std::string> problems;  ///< items ignored, as sentences
};
LevelSpec parseLevelSpec(std::string_view spec);
/// spdlog level of a config level; LogLevel::Default maps to `fallback`.
spdlog::level::level_enum toSpdlog(config::LogLevel level, spdlog::level::level_enum fallback);

enum class Style { Terminal, Plain, Journal };
/// Journal if $JOURNAL_STREAM matches stderr's device:inode, Terminal if stderr is a tty (and
/// NO_COLOR is unset, TERM is not "dumb"), else Plain.
Style detectStyle();
/// Switches every category to a fresh stderr sink of this style.
void setStyle(Style style);
/// Sends every category to `sink` (tests, log files); formatting is the sink's own.
void setSink(spdlog::sink_ptr sink);

}  // namespace headbooth::log
