#include "headbooth/config/log.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <mutex>

#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/sinks/stdout_sinks.h>

namespace headbooth::log {
namespace {

constexpr std::array<std::string_view, 6> kNames{"capture", "pipeline", "display",
                                                 "booth",   "config",   "batch"};

/// journald reads a "<N>" syslog priority prefix on each stderr line (SyslogLevelPrefix=).
class JournalPriority : public spdlog::custom_flag_formatter {
  public:
    void format(const spdlog::details::log_msg& msg, const std::tm&,
                spdlog::memory_buf_t& dest) override {
        static constexpr std::array<std::string_view, 7> kPrefix{"<7>", "<7>", "<6>", "<4>",
                                                                 "<3>", "<2>", ""};
        const auto level = static_cast<std::size_t>(msg.level);
        if (level >= kPrefix.size()) return;
        const std::string_view p = kPrefix[level];
        dest.append(p.data(), p.data() + p.size());
    }
    std::unique_ptr<custom_flag_formatter> clone() const override {
        return std::make_unique<JournalPriority>();
    }
};

spdlog::sink_ptr makeSink(Style style) {
    spdlog::sink_ptr sink;
    auto formatter = std::make_unique<spdlog::pattern_formatter>();
    switch (style) {
        case Style::Terminal: {
            auto color =
                std::make_shared<spdlog::sinks::stderr_color_sink_mt>(spdlog::color_mode::always);
            sink = color;
            formatter->set_pattern("%H:%M:%S.%e %^%-5l%$ [%n] %v");
            break;
        }
        case Style::Plain:
            sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
            formatter->set_pattern("%Y-%m-%d %H:%M:%S.%e %-5l [%n] %v");
            break;
        case Style::Journal:
            sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
            formatter->add_flag<JournalPriority>('*').set_pattern("%*[%n] %v");
            break;
    }
    sink->set_formatter(std::move(formatter));
    return sink;
}

struct Registry {
    std::mutex mutex;  // guards sink/level changes; logging itself is lock-free here
    std::array<std::shared_ptr<spdlog::logger>, 6> loggers;

    Registry() {
        const spdlog::sink_ptr sink = makeSink(detectStyle());
        for (std::size_t i = 0; i < loggers.size(); ++i) {
            loggers[i] = std::make_shared<spdlog::logger>(std::string(kNames[i]), sink);
            loggers[i]->set_level(spdlog::level::info);
        }
        applyEnv(std::getenv("HEADBOOTH_LOG"));
    }

    void applyEnv(const char* env) {
        if (env == nullptr || *env == '\0') return;
        const LevelSpec spec = parseLevelSpec(env);
        if (spec.all)
            for (auto& l : loggers) l->set_level(*spec.all);
        for (const auto& [category, level] : spec.categories)
            loggers[static_cast<std::size_t>(category)]->set_level(level);
    }
};

Registry& registry() {
    static Registry r;
    return r;
}

std::optional<spdlog::level::level_enum> levelFromName(std::string_view s) {
    using L = spdlog::level::level_enum;
    static constexpr std::array<std::pair<std::string_view, L>, 8> kLevels{
        {{"trace", L::trace},
         {"debug", L::debug},
         {"info", L::info},
         {"warn", L::warn},
         {"warning", L::warn},
         {"error", L::err},
         {"critical", L::critical},
         {"off", L::off}}};
    for (const auto& [n, l] : kLevels)
        if (n == s) return l;
    return std::nullopt;
}

std::string_view trim(std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    return s;
}

}  // namespace

std::string_view name(Category c) {
    return kNames[static_cast<std::size_t>(c)];
}

std::optional<Category> categoryFromName(std::string_view n) {
    for (std::size_t i = 0; i < kNames.size(); ++i)
        if (kNames[i] == n) return kCategories[i];
    return std::nullopt;
}

const std::shared_ptr<spdlog::logger>& get(Category c) {
    return registry().loggers[static_cast<std::size_t>(c)];
}

LevelSpec parseLevelSpec(std::string_view spec) {
    LevelSpec out;
    constexpr std::string_view kLevelList = "trace, debug, info, warn, error, critical, off";
    constexpr std::string_view kCategoryList = "capture, pipeline, display, booth, config, batch";
    while (!spec.empty()) {
        const std::size_t comma = spec.find(',');
        const std::string_view item = trim(spec.substr(0, comma));
        spec = comma == std::string_view::npos ? std::string_view() : spec.substr(comma + 1);
        if (item.empty()) continue;
        const std::size_t eq = item.find('=');
        if (eq == std::string_view::npos) {
            if (auto l = levelFromName(item))
                out.all = *l;
            else
                out.problems.push_back("HEADBOOTH_LOG: \"" + std::string(item) +
                                       "\" is not a level (" + std::string(kLevelList) + ")");
            continue;
        }
        const std::string_view cat = trim(item.substr(0, eq));
        const std::string_view lvl = trim(item.substr(eq + 1));
        const auto c = categoryFromName(cat);
        const auto l = levelFromName(lvl);
        if (!c)
            out.problems.push_back("HEADBOOTH_LOG: \"" + std::string(cat) +
                                   "\" is not a category (" + std::string(kCategoryList) + ")");
        else if (!l)
            out.problems.push_back("HEADBOOTH_LOG: \"" + std::string(lvl) + "\" is not a level (" +
                                   std::string(kLevelList) + ")");
        else
            out.categories.emplace_back(*c, *l);
    }
    return out;
}

spdlog::level::level_enum toSpdlog(config::LogLevel level, spdlog::level::level_enum fallback) {
    using config::LogLevel;
    switch (level) {
        case LogLevel::Default:
            return fallback;
        case LogLevel::Trace:
            return spdlog::level::trace;
        case LogLevel::Debug:
            return spdlog::level::debug;
        case LogLevel::Info:
            return spdlog::level::info;
        case LogLevel::Warn:
            return spdlog::level::warn;
        case LogLevel::Error:
            return spdlog::level::err;
        case LogLevel::Critical:
            return spdlog::level::critical;
        case LogLevel::Off:
            return spdlog::level::off;
    }
    return fallback;
}

std::vector<std::string> configure(const config::LoggingConfig& cfg) {
    return configure(cfg, std::getenv("HEADBOOTH_LOG"));
}

std::vector<std::string> configure(const config::LoggingConfig& cfg, const char* envSpec) {
    Registry& r = registry();
    std::lock_guard lock(r.mutex);
    const auto base = toSpdlog(cfg.level, spdlog::level::info);
    const std::array<config::LogLevel, 6> perCategory{
        cfg.categories.capture, cfg.categories.pipeline, cfg.categories.display,
        cfg.categories.booth,   cfg.categories.config,   cfg.categories.batch};
    for (std::size_t i = 0; i < r.loggers.size(); ++i)
        r.loggers[i]->set_level(toSpdlog(perCategory[i], base));
    r.applyEnv(envSpec);
    return envSpec == nullptr ? std::vector<std::string>{} : parseLevelSpec(envSpec).problems;
}

Style detectStyle() {
    if (const char* js = std::getenv("JOURNAL_STREAM"); js != nullptr) {
        unsigned long long dev = 0, ino = 0;
        struct stat st {};
        if (std::sscanf(js, "%llu:%llu", &dev, &ino) == 2 && fstat(STDERR_FILENO, &st) == 0 &&
            static_cast<unsigned long long>(st.st_dev) == dev &&
            static_cast<unsigned long long>(st.st_ino) == ino)
            return Style::Journal;
    }
    const char* term = std::getenv("TERM");
    const bool dumb = term != nullptr && std::string_view(term) == "dumb";
    if (isatty(STDERR_FILENO) == 1 && std::getenv("NO_COLOR") == nullptr && !dumb)
        return Style::Terminal;
    return Style::Plain;
}

void setSink(spdlog::sink_ptr sink) {
    Registry& r = registry();
    std::lock_guard lock(r.mutex);
    for (auto& l : r.loggers) l->sinks() = {sink};
}

void setStyle(Style style) {
    setSink(makeSink(style));
}

}  // namespace headbooth::log
