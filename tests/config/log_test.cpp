#include <sys/stat.h>
#include <unistd.h>

#include <memory>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>

#include "headbooth/config/log.h"

namespace headbooth::log {
namespace {
using ::testing::HasSubstr;
using L = spdlog::level::level_enum;

TEST(LogSpec, ParsesGlobalAndPerCategoryLevels) {
    const LevelSpec s = parseLevelSpec("info, capture=debug,pipeline=warn");
    EXPECT_EQ(s.all, L::info);
    ASSERT_EQ(s.categories.size(), 2U);
    EXPECT_EQ(s.categories[0], std::make_pair(Category::Capture, L::debug));
    EXPECT_EQ(s.categories[1], std::make_pair(Category::Pipeline, L::warn));
    EXPECT_TRUE(s.problems.empty());
}

TEST(LogSpec, ReportsWhatItIgnores) {
    const LevelSpec s = parseLevelSpec("loud,camera=debug,capture=shout,,batch=trace");
    EXPECT_FALSE(s.all.has_value());
    ASSERT_EQ(s.categories.size(), 1U);
    EXPECT_EQ(s.categories[0].first, Category::Batch);
    ASSERT_EQ(s.problems.size(), 3U);
    EXPECT_THAT(s.problems[0], HasSubstr("\"loud\" is not a level"));
    EXPECT_THAT(s.problems[1], HasSubstr("\"camera\" is not a category"));
    EXPECT_THAT(s.problems[2], HasSubstr("\"shout\" is not a level"));
}

TEST(LogConfigure, ConfigLevelsThenEnvironmentWins) {
    config::LoggingConfig cfg;
    cfg.level = config::LogLevel::Warn;
    cfg.categories.capture = config::LogLevel::Debug;
    EXPECT_TRUE(configure(cfg, nullptr).empty());
    EXPECT_EQ(get(Category::Capture)->level(), L::debug);
    EXPECT_EQ(get(Category::Pipeline)->level(), L::warn);
    EXPECT_EQ(get(Category::Batch)->level(), L::warn);

    const auto problems = configure(cfg, "error,pipeline=trace,nonsense");
    EXPECT_EQ(problems.size(), 1U);
    EXPECT_EQ(get(Category::Capture)->level(), L::err);  // "error" applies to every category
    EXPECT_EQ(get(Category::Pipeline)->level(), L::trace);
    EXPECT_EQ(get(Category::Booth)->level(), L::err);
    configure(config::LoggingConfig{}, nullptr);
    EXPECT_EQ(get(Category::Booth)->level(), L::info);
}

TEST(LogOutput, CategoryLoggersShareTheSinkAndNameTheirCategory) {
    std::ostringstream out;
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(out);
    sink->set_pattern("%l [%n] %v");
    setSink(sink);
    configure(config::LoggingConfig{}, "capture=debug");
    get(Category::Capture)->debug("grab {} ok", 3);
    get(Category::Pipeline)->debug("hidden");
    get(Category::Display)->warn("no connector");
    EXPECT_EQ(out.str(), "debug [capture] grab 3 ok\nwarning [display] no connector\n");
    configure(config::LoggingConfig{}, nullptr);
}

TEST(LogOutput, JournalStyleWritesPriorityPrefixedPlainLines) {
    setStyle(Style::Journal);
    ::testing::internal::CaptureStderr();
    get(Category::Booth)->warn("camera {} lost", "front");
    get(Category::Config)->error("bad");
    get(Category::Booth)->flush();
    get(Category::Config)->flush();
    const std::string err = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(err, "<4>[booth] camera front lost\n<3>[config] bad\n");
    setStyle(Style::Plain);
}

TEST(LogOutput, StyleDetectionWithoutTerminalOrJournalIsPlain) {
    // ctest runs us with stderr on a pipe and no JOURNAL_STREAM of ours.
    setenv("JOURNAL_STREAM", "1:1", 1);
    if (isatty(2) == 0) {
        EXPECT_EQ(detectStyle(), Style::Plain);
    }
    // A JOURNAL_STREAM naming our own stderr means systemd connected it to the journal.
    struct stat st {};
    ASSERT_EQ(fstat(2, &st), 0);
    const std::string mine = std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
    setenv("JOURNAL_STREAM", mine.c_str(), 1);
    EXPECT_EQ(detectStyle(), Style::Journal);
    unsetenv("JOURNAL_STREAM");
}

}  // namespace
}  // namespace headbooth::log
