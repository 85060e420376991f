#include <gtest/gtest.h>

#include "headbooth/config/units.h"

namespace headbooth::config {
namespace {
using namespace std::chrono_literals;

TEST(Duration, ParsesEveryUnit) {
    EXPECT_EQ(parseDuration("250us"), Duration(250));
    EXPECT_EQ(parseDuration("300ms"), Duration(300ms));
    EXPECT_EQ(parseDuration("2s"), Duration(2s));
    EXPECT_EQ(parseDuration("5min"), Duration(5min));
    EXPECT_EQ(parseDuration("3h"), Duration(3h));
    EXPECT_EQ(parseDuration("30d"), Duration(std::chrono::hours(30 * 24)));
}

TEST(Duration, ParsesFractionsCompoundsAndSpaces) {
    EXPECT_EQ(parseDuration("1.5s"), Duration(1500ms));
    EXPECT_EQ(parseDuration("1h30min"), Duration(90min));
    EXPECT_EQ(parseDuration("1h 30min"), Duration(90min));
    EXPECT_EQ(parseDuration(" 2 s "), Duration(2s));
    EXPECT_EQ(parseDuration("0s"), Duration(0));
}

TEST(Duration, RejectsMalformedText) {
    for (const char* bad : {"", "abc", "300", "3 00ms", "ms", "-1s", "1.s", ".5s", "5sec", "2S",
                            "1e3ms", "9999999999999999999999d", "1s2"})
        EXPECT_FALSE(parseDuration(bad).has_value()) << bad;
}

TEST(Duration, FormatsWithTheLargestExactUnit) {
    EXPECT_EQ(formatDuration(0ms), "0s");
    EXPECT_EQ(formatDuration(300ms), "300ms");
    EXPECT_EQ(formatDuration(2s), "2s");
    EXPECT_EQ(formatDuration(90s), "90s");
    EXPECT_EQ(formatDuration(5min), "5min");
    EXPECT_EQ(formatDuration(std::chrono::hours(720)), "30d");
    EXPECT_EQ(formatDuration(Duration(1500)), "1500us");
    for (const char* text : {"300ms", "1h30min", "1.5s", "7d", "250us"})
        EXPECT_EQ(parseDuration(formatDuration(*parseDuration(text))), parseDuration(text)) << text;
}

// Counts above 2^53 do not fit a double's mantissa; the fuzzer found "4444444.1h60min", which
// formats as an odd microsecond count that a double-based parser read back one off.
TEST(Duration, LargeCountsRoundTripExactly) {
    const auto d = parseDuration("4444444.1h60min");
    ASSERT_TRUE(d.has_value());
    EXPECT_EQ(parseDuration(formatDuration(*d)), d);
    EXPECT_EQ(parseDuration("9007199254740993us"), Duration(9'007'199'254'740'993LL));
}

TEST(ByteSize, ParsesBinaryAndDecimalUnits) {
    EXPECT_EQ(parseByteSize("50GiB")->bytes, 50ULL << 30);
    EXPECT_EQ(parseByteSize("1.5KiB")->bytes, 1536U);
    EXPECT_EQ(parseByteSize("500MB")->bytes, 500'000'000U);
    EXPECT_EQ(parseByteSize("2kB")->bytes, 2000U);
    EXPECT_EQ(parseByteSize("4096B")->bytes, 4096U);
    EXPECT_EQ(parseByteSize("1gib")->bytes, 1ULL << 30);
    for (const char* bad : {"", "50", "GiB", "50 XB", "1GiB2MiB", "-1B"})
        EXPECT_FALSE(parseByteSize(bad).has_value()) << bad;
}

TEST(ByteSize, FormatsWithTheLargestExactUnit) {
    EXPECT_EQ(formatByteSize({0}), "0B");
    EXPECT_EQ(formatByteSize({50ULL << 30}), "50GiB");
    EXPECT_EQ(formatByteSize({500'000'000}), "500MB");
    EXPECT_EQ(formatByteSize({1023}), "1023B");
    EXPECT_EQ(parseByteSize("9007199254740993B")->bytes, 9'007'199'254'740'993ULL);
}

TEST(Rgb8, ParsesAndFormatsHex) {
    EXPECT_EQ(parseRgb8("#80ff0A"), (Rgb8{0x80, 0xff, 0x0a}));
    EXPECT_EQ(formatRgb8({0x80, 0xff, 0x0a}), "#80ff0a");
    for (const char* bad : {"", "808080", "#80808", "#8080800", "#80g080", "#+1+1+1"})
        EXPECT_FALSE(parseRgb8(bad).has_value()) << bad;
}

}  // namespace
}  // namespace headbooth::config
