// The real `headbooth` binary: --help, --version, `config check`/`dump` and their exit codes,
// and `config check` on hostile input (nesting thousands deep, FIFOs, symlink loops).
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "headbooth/config/version.h"
#include "headbooth_test/paths.h"

namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

struct CliRun {
    int status = -1;
    std::string out;  // stdout and stderr together
};

/// Runs `headbooth ARGS` through the shell (ARGS already quoted), stderr merged into stdout.
CliRun headbooth(const std::string& args) {
    const char* cli = std::getenv("HEADBOOTH_CLI");
    EXPECT_NE(cli, nullptr) << "HEADBOOTH_CLI is not set (run through ctest)";
    CliRun r;
    if (cli == nullptr) return r;
    // Under `timeout`: a command that hangs fails the test (status 124) instead of stalling it.
    const std::string cmd = std::string("timeout 120 '") + cli + "' " + args + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    if (p == nullptr) return r;
    std::array<char, 4096> buf{};
    std::size_t n = 0;
    while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
    const int st = pclose(p);
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return r;
}

std::string source(const std::string& rel) {
    return (headbooth::test::sourceDir() / rel).string();
}

class TempFile {
  public:
    explicit TempFile(const std::string& text) {
        char tmpl[] = "/tmp/headbooth-cli-test-XXXXXX.toml";
        const int fd = mkstemps(tmpl, 5);
        path_ = tmpl;
        if (fd >= 0) close(fd);
        std::ofstream(path_, std::ios::binary) << text;
    }
    ~TempFile() { fs::remove(path_); }
    const std::string& path() const { return path_; }

  private:
    std::string path_;
};

TEST(Cli, HelpListsTheSubcommandsThatExist) {
    const CliRun r = headbooth("--help");
    EXPECT_EQ(r.status, 0);
    EXPECT_THAT(r.out, HasSubstr("config"));
    EXPECT_THAT(r.out, HasSubstr("Exit status: 0 ok, 1 processing failed, 2 usage or input error"));
}

TEST(Cli, VersionPrintsVersionAndGitRevision) {
    const CliRun r = headbooth("--version");
    EXPECT_EQ(r.status, 0);
    EXPECT_THAT(r.out,
                HasSubstr(std::string("headbooth ") + headbooth::versionString() + " (git "));
    EXPECT_THAT(r.out, Not(HasSubstr("(git unknown")));
}

TEST(Cli, UsageErrorsExitWithTwo) {
    EXPECT_EQ(headbooth("").status, 2);
    EXPECT_EQ(headbooth("no-such-command").status, 2);
    EXPECT_EQ(headbooth("config").status, 2);
    EXPECT_EQ(headbooth("config check a b").status, 2);
}

TEST(Cli, MalformedSizesAreUsageErrorsNamingTheValue) {
    // One parser (parseAxB) for every WIDTHxHEIGHT option: trailing text, signs and missing
    // parts are refused before any work starts.
    for (const std::string bad : {"1600x1200px", "-640x480", "640", "640x", "x480", "64 0x480"}) {
        const CliRun eval = headbooth("eval --suite 1 --size '" + bad + "'");
        EXPECT_EQ(eval.status, 2) << bad << ": " << eval.out;
        EXPECT_THAT(eval.out, HasSubstr("--size '" + bad + "' is not WIDTHxHEIGHT"));
        const CliRun render =
            headbooth("render --model /nonexistent.glb --out /tmp/hb-none --size '" + bad + "'");
        EXPECT_EQ(render.status, 2) << bad << ": " << render.out;
        EXPECT_THAT(render.out, HasSubstr("--size '" + bad + "' is not WIDTHxHEIGHT"));
        const CliRun synth =
            headbooth("fixtures synth --seed 1 --out /tmp/hb-none --size '" + bad + "'");
        EXPECT_EQ(synth.status, 2) << bad << ": " << synth.out;
        EXPECT_THAT(synth.out, HasSubstr("--size '" + bad + "'"));
    }
    const CliRun tooSmall =
        headbooth("render --model /nonexistent.glb --out /tmp/hb-none --size 8x8");
    EXPECT_EQ(tooSmall.status, 2);
    EXPECT_THAT(tooSmall.out, HasSubstr("(16..8192)"));
}

TEST(Cli, ConfigCheckAcceptsTheExample) {
    const CliRun r = headbooth("config check '" + source("config/examples/headbooth.toml") + "'");
    EXPECT_EQ(r.status, 0) << r.out;
    EXPECT_THAT(r.out, HasSubstr("ok: "));
}

TEST(Cli, ConfigCheckListsEveryErrorWithLinesAndSuggestion) {
    const TempFile f(
        "# a booth with three mistakes\n"
        "[rig]\n"
        "flash_pluse = \"20ms\"\n"
        "settle_time = \"abc\"\n"
        "\n"
        "[cameras.front]\n"
        "fps = 1000\n");
    const CliRun r = headbooth("config check '" + f.path() + "'");
    EXPECT_EQ(r.status, 2) << r.out;
    EXPECT_THAT(r.out, HasSubstr(f.path() + ":3: rig.flash_pluse: unknown key (did you mean "
                                            "\"flash_pulse\"?)"));
    EXPECT_THAT(r.out, HasSubstr(f.path() + ":4: rig.settle_time: \"abc\" is not a duration"));
    EXPECT_THAT(r.out,
                HasSubstr(f.path() + ":7: cameras.front.fps: 1000 is out of range (1 to 240"));
    EXPECT_THAT(r.out, HasSubstr("3 errors"));
}

TEST(Cli, ConfigCheckOfAMissingOrBrokenFileExitsTwo) {
    CliRun r = headbooth("config check /nonexistent/x.toml");
    EXPECT_EQ(r.status, 2);
    EXPECT_THAT(r.out, HasSubstr("/nonexistent/x.toml: cannot read: No such file or directory"));
    const TempFile broken("[rig\n");
    r = headbooth("config check '" + broken.path() + "'");
    EXPECT_EQ(r.status, 2);
    EXPECT_THAT(r.out, HasSubstr(broken.path() + ":1: TOML syntax error"));
}

TEST(Cli, ConfigDumpPrintsTheMergedConfigWhichChecksClean) {
    const TempFile f("[rig]\nretries = 4\n[pipeline.texture]\nsize = 1024\n");
    // --config works before the group and after the subcommand.
    for (const std::string& args :
         {"--config '" + f.path() + "' config dump", "config dump --config '" + f.path() + "'"}) {
        const CliRun r = headbooth(args);
        ASSERT_EQ(r.status, 0) << args << "\n" << r.out;
        EXPECT_THAT(r.out, HasSubstr("[rig]\nsettle_time = \"500ms\""));
        EXPECT_THAT(r.out, HasSubstr("retries = 4\n"));
        EXPECT_THAT(r.out, HasSubstr("[pipeline.texture]\nsize = 1024\n"));
        const TempFile dumped(r.out);
        EXPECT_EQ(headbooth("config check '" + dumped.path() + "'").status, 0);
    }
}

TEST(Cli, ConfigDumpOfABadConfigExitsTwo) {
    const TempFile f("[rig]\nretries = -1\n");
    const CliRun r = headbooth("--config '" + f.path() + "' config dump");
    EXPECT_EQ(r.status, 2);
    EXPECT_THAT(r.out, HasSubstr(":2: rig.retries: -1 is out of range"));
}

TEST(Cli, ConfigExampleIsTheCommittedExample) {
    const CliRun r = headbooth("config example");
    EXPECT_EQ(r.status, 0);
    std::ifstream in(source("config/examples/headbooth.toml"), std::ios::binary);
    const std::string committed((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
    EXPECT_EQ(r.out, committed);
}

TEST(Cli, ConfigCheckOfADeeplyNestedKeyIsAnErrorNotACrash) {
    // 40000 dotted levels once overflowed the parser's stack (SIGSEGV).
    std::string deep = "[";
    for (int i = 0; i < 40000; ++i) deep += "a.";
    const TempFile key(deep + "a]\n");
    CliRun r = headbooth("config check '" + key.path() + "'");
    EXPECT_EQ(r.status, 2) << r.out.substr(0, 300);
    EXPECT_THAT(r.out, HasSubstr(key.path() + ":1: nested deeper than 32 levels"));
    const TempFile arrays("x = " + std::string(100000, '[') + "\n");
    r = headbooth("config check '" + arrays.path() + "'");
    EXPECT_EQ(r.status, 2) << r.out.substr(0, 300);
    EXPECT_THAT(r.out, HasSubstr(arrays.path() + ":1: nested deeper than 32 levels"));
}

TEST(Cli, ConfigCheckReadsRegularFilesOnlyAndReportsUnreadableConfD) {
    char tmpl[] = "/tmp/headbooth-cli-confd-XXXXXX";
    const fs::path dir = mkdtemp(tmpl);
    fs::create_directories(dir / "conf.d");
    std::ofstream(dir / "conf.d" / "10-ok.toml") << "[rig]\nretries = 4\n";
    ASSERT_EQ(mkfifo((dir / "conf.d" / "20-fifo.toml").c_str(), 0600), 0);
    CliRun r = headbooth("config check '" + dir.string() + "'");  // once hung on the FIFO
    EXPECT_EQ(r.status, 2) << r.out;
    EXPECT_THAT(r.out, HasSubstr((dir / "conf.d" / "20-fifo.toml").string() +
                                 ": not a regular file (a FIFO, socket or device); not read"));
    fs::remove_all(dir / "conf.d");
    // conf.d a link to itself: once "all defaults", exit 0.
    fs::create_directory_symlink("conf.d", dir / "conf.d");
    r = headbooth("config check '" + dir.string() + "'");
    EXPECT_EQ(r.status, 2) << r.out;
    EXPECT_THAT(r.out, HasSubstr((dir / "conf.d").string() + ": cannot open: Too many levels of "
                                                             "symbolic links"));
    fs::remove(dir / "conf.d");
    // A drop-in that is a link loop is named, not skipped.
    fs::create_directories(dir / "conf.d");
    fs::create_symlink("x.toml", dir / "conf.d" / "x.toml");
    r = headbooth("config check '" + dir.string() + "'");
    EXPECT_EQ(r.status, 2) << r.out;
    EXPECT_THAT(r.out, HasSubstr((dir / "conf.d" / "x.toml").string() +
                                 ": cannot read: Too many levels of symbolic links"));
    fs::remove_all(dir);
}

}  // namespace
