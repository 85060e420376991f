// The config loader: values, every error class, merge order of conf.d, dump round trip.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "headbooth/config/config.h"

namespace headbooth::config {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;
using ::testing::HasSubstr;

/// The issues of a load that must fail (fails the test if it succeeds).
std::vector<ConfigIssue> issuesOf(std::string_view toml, std::string_view name = "t.toml") {
    try {
        loadString(toml, name);
    } catch (const ConfigError& e) {
        return e.issues();
    }
    ADD_FAILURE() << "expected a ConfigError for:\n" << toml;
    return {};
}

/// The single issue of a load that must fail with exactly one problem, formatted.
std::string oneError(std::string_view toml) {
    const auto issues = issuesOf(toml);
    EXPECT_EQ(issues.size(), 1U) << toml;
    return issues.empty() ? "" : issues.front().format();
}

class TempDir {
  public:
    TempDir() {
        char tmpl[] = "/tmp/headbooth-config-test-XXXXXX";
        path_ = mkdtemp(tmpl);
    }
    ~TempDir() { fs::remove_all(path_); }
    const fs::path& path() const { return path_; }
    fs::path write(const std::string& rel, std::string_view text) const {
        const fs::path p = path_ / rel;
        fs::create_directories(p.parent_path());
        std::ofstream(p, std::ios::binary) << text;
        return p;
    }

  private:
    fs::path path_;
};

TEST(ConfigLoad, EmptyTextGivesTheDefaults) {
    const Loaded l = loadString("");
    EXPECT_EQ(dump(l.config), dump(Config{}));
    EXPECT_EQ(l.config.rig.flashPulse, 20ms);
    EXPECT_EQ(l.config.cameras.profileAlt.backend, CameraBackend::None);
    EXPECT_EQ(l.config.pipeline.texture.size, 2048);
    EXPECT_DOUBLE_EQ(l.config.pipeline.texture.lambda, 0.05);
}

TEST(ConfigLoad, ReadsEveryKindOfValue) {
    const Loaded l = loadString(R"(
[cameras.front]
backend = "fixture"
width = 800
pixel_format = "yuyv"
grab_timeout = "1.5s"
[cameras.front.controls]
exposure = "8ms"
gain = 2
white_balance = "auto"
[cameras.front.fixture]
directory = "/tmp/fx"
stall_after = 5
[gpio]
backend = "sim"
button.line = "GPIO5"
led.line = "none"
[pipeline]
profile_side = "right"
max_input_pixels = 4000000
[pipeline.texture]
blank_color = "#102030"
lambda = 0.1
[pipeline.export]
formats = ["glb", "obj"]
[storage.retention]
max_size = "10GiB"
max_age = "7d"
[logging]
level = "debug"
categories.capture = "trace"
)");
    const Config& c = l.config;
    EXPECT_EQ(c.cameras.front.backend, CameraBackend::Fixture);
    EXPECT_EQ(c.cameras.front.width, 800);
    EXPECT_EQ(c.cameras.front.height, 1200);  // untouched keys keep their defaults
    EXPECT_EQ(c.cameras.front.pixelFormat, PixelFormat::Yuyv);
    EXPECT_EQ(c.cameras.front.grabTimeout, 1500ms);
    EXPECT_EQ(c.cameras.front.controls.exposure, Duration(8ms));
    EXPECT_EQ(c.cameras.front.controls.gain, 2.0);
    EXPECT_FALSE(c.cameras.front.controls.whiteBalance.has_value());
    EXPECT_EQ(c.cameras.front.fixture.directory, "/tmp/fx");
    EXPECT_EQ(c.cameras.front.fixture.stallAfter, 5);
    EXPECT_EQ(c.gpio.backend, GpioBackend::Sim);
    EXPECT_EQ(c.gpio.button.line, (GpioLineRef{std::nullopt, "GPIO5"}));
    EXPECT_EQ(c.gpio.flash.line, (GpioLineRef{27, {}}));
    EXPECT_FALSE(c.gpio.led.line.has_value());
    EXPECT_EQ(c.pipeline.profileSide, ProfileSide::Right);
    EXPECT_EQ(c.pipeline.maxInputPixels, 4'000'000);
    EXPECT_EQ(c.pipeline.texture.blankColor, (Rgb8{0x10, 0x20, 0x30}));
    EXPECT_DOUBLE_EQ(c.pipeline.texture.lambda, 0.1);
    EXPECT_EQ(c.pipeline.exportFiles.formats,
              (std::vector<ExportFormat>{ExportFormat::Glb, ExportFormat::Obj}));
    EXPECT_EQ(c.storage.retention.maxSize.bytes, 10ULL << 30);
    EXPECT_EQ(c.storage.retention.maxAge, std::chrono::hours(7 * 24));
    EXPECT_EQ(c.logging.level, LogLevel::Debug);
    EXPECT_EQ(c.logging.categories.capture, LogLevel::Trace);
    EXPECT_EQ(c.logging.categories.pipeline, LogLevel::Default);
}

TEST(ConfigErrors, MessageNamesFileLineAndKey) {
    EXPECT_EQ(oneError("[rig]\n\nflash_pulse = \"abc\"\n"),
              "t.toml:3: rig.flash_pulse: \"abc\" is not a duration (use e.g. \"300ms\", \"2s\", "
              "\"5min\")");
}

TEST(ConfigErrors, UnknownKeySuggestsTheClosestKey) {
    EXPECT_EQ(oneError("[rig]\nflash_pluse = \"20ms\"\n"),
              "t.toml:2: rig.flash_pluse: unknown key (did you mean \"flash_pulse\"?)");
    EXPECT_EQ(oneError("[camera.front]\n"),
              "t.toml:1: camera: unknown section (did you mean \"cameras\"?)");
    EXPECT_EQ(oneError("[rig]\nzzzzzz = 1\n"), "t.toml:2: rig.zzzzzz: unknown key");
}

TEST(ConfigErrors, RemovedKeyIsNamedAsRemovedWithTheReason) {
    EXPECT_EQ(oneError("[pipeline.fit]\nrbf_stages = 3\n"),
              "t.toml:2: pipeline.fit.rbf_stages: removed key (the RBF deformation always runs "
              "two stages); delete it");
    EXPECT_THAT(oneError("[pipeline.fit]\nmax_displacement = 40.0\n"),
                HasSubstr("t.toml:2: pipeline.fit.max_displacement: removed key ("));
    // Whatever the value or its type: the key itself is what is refused.
    EXPECT_THAT(oneError("[pipeline.fit]\nrbf_stages = \"x\"\n"), HasSubstr("removed key"));
}

TEST(ConfigErrors, OddKeysAreQuotedSoEachErrorStaysOneLine) {
    EXPECT_EQ(oneError("[rig]\n\"a\\nb\" = 1\n"), "t.toml:2: rig.\"a\\nb\": unknown key");
}

TEST(ConfigErrors, KeyInTheWrongSectionPointsToWhereItBelongs) {
    EXPECT_EQ(oneError("[gpio]\nflash_pulse = \"20ms\"\n"),
              "t.toml:2: gpio.flash_pulse: unknown key here (did you mean rig.flash_pulse?)");
}

TEST(ConfigErrors, WrongTypes) {
    EXPECT_THAT(oneError("[cameras.front]\nfps = \"30\"\n"),
                HasSubstr("cameras.front.fps: expected an integer, got a string \"30\""));
    EXPECT_THAT(oneError("[rig]\nsettle_time = 300\n"),
                HasSubstr("rig.settle_time: expected a duration with a unit such as \"300ms\""));
    EXPECT_THAT(oneError("[batch]\nyield_to_booth = \"yes\"\n"),
                HasSubstr("expected true or false"));
    EXPECT_THAT(oneError("[storage.retention]\nmax_size = 100\n"),
                HasSubstr("expected a size with a unit"));
    EXPECT_THAT(oneError("[storage.retention]\nmax_size = \"100 parsecs\"\n"),
                HasSubstr("\"100 parsecs\" is not a size"));
    EXPECT_THAT(oneError("[pipeline.texture]\nblank_color = \"grey\"\n"),
                HasSubstr("is not a colour"));
    EXPECT_THAT(oneError("[rig]\nretries = 1979-05-27\n"), HasSubstr("got a date/time"));
    EXPECT_THAT(oneError("[pipeline.export]\nformats = \"glb\"\n"),
                HasSubstr("expected an array of one of glb, dae, obj"));
    EXPECT_THAT(oneError("[cameras.front.controls]\ngain = \"high\"\n"),
                HasSubstr("expected a number, got a string \"high\" (or \"auto\")"));
    EXPECT_THAT(
        oneError("[cameras.front.controls]\nexposure = \"long\"\n"),
        HasSubstr(
            "\"long\" is not a duration (use e.g. \"300ms\", \"2s\", \"5min\") (or \"auto\")"));
    EXPECT_THAT(oneError("[gpio.led]\nline = \"\"\n"), HasSubstr("(or \"none\")"));
}

TEST(ConfigErrors, SectionsAndKeysMustNotBeSwapped) {
    EXPECT_THAT(oneError("rig = 5\n"),
                HasSubstr("rig: expected a section [rig], got an integer 5"));
    EXPECT_THAT(oneError("[rig.retries]\n"),
                HasSubstr("rig.retries: expected integer, got a table"));
    EXPECT_THAT(oneError("[[rig]]\n"), HasSubstr("expected a section [rig], got an array"));
}

TEST(ConfigErrors, RangesAndChoices) {
    EXPECT_EQ(oneError("[rig]\nretries = 50\n"),
              "t.toml:2: rig.retries: 50 is out of range (0 to 10)");
    EXPECT_THAT(oneError("[cameras.front]\nwidth = 8\n"),
                HasSubstr("8 is out of range (16 to 16384 px)"));
    EXPECT_THAT(oneError("[rig]\nflash_pulse = \"5s\"\n"),
                HasSubstr("5s is out of range (100us to 1s)"));
    EXPECT_THAT(oneError("[pipeline.texture]\nsize = 1000\n"),
                HasSubstr("1000 is not one of 256, 512, 1024, 2048, 4096, 8192"));
    EXPECT_THAT(oneError("[cameras.front]\nbackend = \"v4l3\"\n"),
                HasSubstr("\"v4l3\" is not one of v4l2, libcamera, fixture, none (did you mean "
                          "\"v4l2\"?)"));
    EXPECT_THAT(oneError("[logging]\nlevel = \"default\"\n"), HasSubstr("is not one of trace,"));
    EXPECT_THAT(oneError("[rig]\nbrightness_jump = nan\n"), HasSubstr("expected a finite number"));
    EXPECT_THAT(oneError("[rig]\nretries = 9999999999\n"), HasSubstr("9999999999 is out of range"));
    EXPECT_THAT(oneError("[gpio.button]\nline = -1\n"), HasSubstr("out of range (line offsets"));
    EXPECT_THAT(oneError("[pipeline.export]\nformats = [\"glb\", \"glb\"]\n"),
                HasSubstr("item 2: \"glb\" is listed twice"));
    EXPECT_THAT(oneError("[display]\nmode = \"1920x\"\n"), HasSubstr("is not a mode"));
    EXPECT_THAT(oneError("[storage]\nstate_dir = \"relative\"\n"),
                HasSubstr("must be an absolute path"));
}

TEST(ConfigErrors, CrossKeyChecksPointAtTheKeysInvolved) {
    EXPECT_EQ(oneError("[pipeline.fit]\nmin_scale = 2.0\n"),
              "t.toml:2: pipeline.fit.min_scale: must be less than max_scale");
    // fixture.directory was never set: the message points at the key that made it necessary.
    EXPECT_EQ(oneError("[cameras.profile_alt]\n\nbackend = \"fixture\"\n"),
              "t.toml:3: cameras.profile_alt.fixture.directory: must be set when backend = "
              "\"fixture\"");
    EXPECT_THAT(oneError("[pipeline.export]\nformats = []\n"), HasSubstr("at least one format"));
    EXPECT_EQ(oneError("[display]\nantialias = \"msaa\"\nmsaa = 0\n"),
              "t.toml:3: display.msaa: must be 2, 4 or 8 when antialias = \"msaa\"");
    EXPECT_EQ(loadString("[display]\nantialias = \"fxaa\"\nmsaa = 0\n").config.display.antialias,
              Antialias::Fxaa);
}

TEST(ConfigErrors, SyntaxErrorsCarryTheLine) {
    const auto issues = issuesOf("[rig]\nretries = 2\nflash_pulse = \"20ms\n");
    ASSERT_EQ(issues.size(), 1U);
    EXPECT_EQ(issues[0].line, 3);
    EXPECT_THAT(issues[0].format(), HasSubstr("t.toml:3: TOML syntax error"));
    EXPECT_THAT(oneError("[rig]\nretries = 1\nretries = 2\n"),
                HasSubstr("t.toml:3: TOML syntax error"));
}

TEST(ConfigErrors, NonUtf8IsRejectedWithItsLine) {
    EXPECT_EQ(oneError("[display.texts]\nidle = \"caf\xe9\"\n"),
              "t.toml:2: not valid UTF-8 (byte 0xe9); config files must be UTF-8");
    EXPECT_THAT(oneError("# \xc0\xaf overlong\n"), HasSubstr("t.toml:1: not valid UTF-8"));
    // Valid UTF-8 passes through unchanged.
    EXPECT_EQ(loadString("[display.texts]\nidle = \"Caf\xc3\xa9 \xe2\x9c\x93\"\n")
                  .config.display.texts.idle,
              "Caf\xc3\xa9 \xe2\x9c\x93");
}

TEST(ConfigErrors, AllErrorsAreListedInLineOrder) {
    const auto issues = issuesOf(R"([rig]
retries = 50
flash_pluse = "20ms"
settle_time = "abc"
[cameras.front]
zoom = 2
fps = 0
)");
    ASSERT_EQ(issues.size(), 5U);
    std::vector<int> lines;
    for (const auto& i : issues) lines.push_back(i.line);
    EXPECT_EQ(lines, (std::vector<int>{2, 3, 4, 6, 7}));
    EXPECT_EQ(issues[1].key, "rig.flash_pluse");
    EXPECT_EQ(issues[3].key, "cameras.front.zoom");
}

TEST(ConfigFiles, MissingExplicitFileIsAnError) {
    try {
        load("/nonexistent/headbooth.toml");
        FAIL() << "no error";
    } catch (const ConfigError& e) {
        ASSERT_EQ(e.issues().size(), 1U);
        EXPECT_EQ(e.issues()[0].format(),
                  "/nonexistent/headbooth.toml: cannot read: No such file or directory");
    }
}

TEST(ConfigFiles, UnreadableFileIsAnError) {
    if (geteuid() == 0) GTEST_SKIP() << "root reads files regardless of their mode";
    TempDir dir;
    const fs::path p = dir.write("x.toml", "[rig]\n");
    fs::permissions(p, fs::perms::none);
    EXPECT_THROW(load(p), ConfigError);
}

TEST(ConfigFiles, ReadErrorIsAnError) {
    // Reading /proc/self/mem at offset 0 fails with EIO, for root too.
    try {
        load("/proc/self/mem");
        FAIL() << "no error";
    } catch (const ConfigError& e) {
        ASSERT_EQ(e.issues().size(), 1U);
        EXPECT_EQ(e.issues()[0].format(), "/proc/self/mem: cannot read: Input/output error");
    }
}

TEST(ConfigFiles, DirectoryInPlaceOfAFileIsAnError) {
    TempDir dir;
    fs::create_directories(dir.path() / "conf.d" / "10-dir.toml");
    try {
        load(dir.path());
        FAIL() << "no error";
    } catch (const ConfigError& e) {
        ASSERT_EQ(e.issues().size(), 1U);
        EXPECT_THAT(e.issues()[0].format(), HasSubstr("10-dir.toml: is a directory"));
    }
}

TEST(ConfigFiles, ConfDMergesInNameOrderLaterFilesWin) {
    TempDir dir;
    dir.write("headbooth.toml", "[rig]\nretries = 1\nsettle_time = \"1s\"\n[batch]\njobs = 2\n");
    dir.write("conf.d/20-late.toml", "[rig]\nretries = 3\n");
    dir.write("conf.d/10-early.toml", "[rig]\nretries = 2\nsettle_time = \"2s\"\n");
    dir.write("conf.d/.hidden.toml", "[rig]\nretries = 9\n");
    dir.write("conf.d/README", "not toml at all [");
    dir.write("conf.d/30-same.toml", "[batch]\njobs = 2\n");
    const Loaded l = load(dir.path());
    ASSERT_EQ(l.files.size(), 4U);
    EXPECT_EQ(l.files[0].filename(), "headbooth.toml");
    EXPECT_EQ(l.files[1].filename(), "10-early.toml");
    EXPECT_EQ(l.files[2].filename(), "20-late.toml");
    EXPECT_EQ(l.files[3].filename(), "30-same.toml");
    EXPECT_EQ(l.config.rig.retries, 3);
    EXPECT_EQ(l.config.rig.settleTime, 2s);
    EXPECT_EQ(l.config.batch.jobs, 2);
    // Each disagreement is reported with both places; an equal value is not a disagreement.
    ASSERT_EQ(l.overrides.size(), 3U);
    EXPECT_THAT(l.overrides[0], HasSubstr("10-early.toml:2: rig.retries = 2 overrides"));
    EXPECT_THAT(l.overrides[0], HasSubstr("headbooth.toml:2 (1)"));
    EXPECT_THAT(l.overrides[2], HasSubstr("20-late.toml:2: rig.retries = 3 overrides"));
    EXPECT_THAT(l.overrides[2], HasSubstr("10-early.toml:2 (2)"));
}

TEST(ConfigFiles, ExplicitFileIgnoresItsSiblingConfD) {
    TempDir dir;
    const fs::path main = dir.write("headbooth.toml", "[rig]\nretries = 1\n");
    dir.write("conf.d/10.toml", "[rig]\nretries = 2\n");
    const Loaded l = load(main);
    EXPECT_EQ(l.files, (std::vector<fs::path>{main}));
    EXPECT_EQ(l.config.rig.retries, 1);
}

TEST(ConfigFiles, DirectoryWithoutFilesGivesDefaults) {
    TempDir dir;
    const Loaded l = load(dir.path());
    EXPECT_TRUE(l.files.empty());
    EXPECT_EQ(dump(l.config), dump(Config{}));
}

TEST(ConfigFiles, ErrorsOfSeveralFilesNameEachFileNoPartialLoad) {
    TempDir dir;
    dir.write("headbooth.toml", "[rig]\nretries = 50\n");
    dir.write("conf.d/10.toml", "[rig]\n\nsettle = \"1s\"\n");
    try {
        load(dir.path());
        FAIL() << "no error";
    } catch (const ConfigError& e) {
        ASSERT_EQ(e.issues().size(), 2U);
        EXPECT_THAT(e.issues()[0].format(), HasSubstr("headbooth.toml:2: rig.retries"));
        EXPECT_THAT(e.issues()[1].format(), HasSubstr("conf.d/10.toml:3: rig.settle: unknown key"));
        EXPECT_THAT(std::string(e.what()), HasSubstr("\n"));
    }
}

TEST(ConfigFiles, ALaterFileCanFixWhatAnEarlierFileMadeInconsistent) {
    TempDir dir;
    dir.write("headbooth.toml", "[cameras.profile_alt]\nbackend = \"fixture\"\n");
    dir.write("conf.d/10.toml", "[cameras.profile_alt.fixture]\ndirectory = \"/srv/fx\"\n");
    EXPECT_EQ(load(dir.path()).config.cameras.profileAlt.fixture.directory, "/srv/fx");
}

TEST(ConfigDump, RoundTripsANonDefaultConfig) {
    const Loaded l = loadString(R"(
[rig]
flash_pulse = "1500us"
brightness_jump = 0.125
[display.texts]
idle = "Quote \" backslash \\ tab \t newline \n done"
[pipeline.export]
formats = ["dae", "glb"]
[gpio.led]
line = "none"
[gpio.button]
line = "BTN"
[cameras.front.controls]
exposure = "10ms"
)");
    const std::string text = dump(l.config);
    const Loaded again = loadString(text, "dump.toml");
    EXPECT_EQ(dump(again.config), text);
    EXPECT_EQ(again.config.display.texts.idle, "Quote \" backslash \\ tab \t newline \n done");
    EXPECT_EQ(again.config.rig.flashPulse, Duration(1500));
}

}  // namespace
}  // namespace headbooth::config

namespace headbooth::config {
namespace {
using ::testing::Not;

TEST(ConfigLoad, NestingDeeperThan32LevelsIsRefusedBeforeTheParser) {
    std::string dotted = "[";
    for (int i = 0; i < 40000; ++i) dotted += "a.";
    EXPECT_THAT(oneError(dotted + "a]\n"), HasSubstr("t.toml:1: nested deeper than 32 levels"));
    std::string inlineTables = "\n\nx = ";
    for (int i = 0; i < 5000; ++i) inlineTables += "{a=";
    EXPECT_THAT(oneError(inlineTables), HasSubstr("t.toml:3: nested deeper than 32 levels"));
    EXPECT_THAT(oneError("x = " + std::string(40, '[') + std::string(40, ']')),
                HasSubstr("nested deeper than 32 levels"));
}

TEST(ConfigLoad, DotsAndBracketsInStringsAndCommentsAreNotNesting) {
    // Strings and comments are skipped by the nesting scan: these load (or fail on their own
    // merits, not on depth).
    const std::string many(200, '.');
    const Loaded l = loadString("# " + many + std::string(100, '[') +
                                "\n[storage]\nstate_dir = \"/var/" + many + "/x\"\n");
    EXPECT_EQ(l.config.storage.stateDir, "/var/" + many + "/x");
    const auto issues =
        issuesOf("[rig]\nflash_pulse = '''" + std::string(100, '{') + "\n" + many + "'''\n");
    ASSERT_EQ(issues.size(), 1U);
    EXPECT_THAT(issues.front().message, Not(HasSubstr("nested")));
    EXPECT_EQ(issues.front().line, 2);
}

}  // namespace
}  // namespace headbooth::config
