// The operator commands: `headbooth cameras list` and `headbooth capture --fixture`.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "sequence_fixture.h"
#include "headbooth_test/paths.h"

namespace headbooth::capture {
namespace {

struct CliRun {
    int status;
    std::string out;
};

CliRun run(const std::string& args) {
    const char* cli = std::getenv("HEADBOOTH_CLI");
    const std::string bin = cli ? cli : (headbooth::test::binaryDir() / "bin/headbooth").string();
    CliRun r{-1, {}};
    FILE* p = ::popen((bin + " " + args + " 2>&1").c_str(), "r");
    if (!p) return r;
    std::array<char, 4096> buf{};
    while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
    const int st = ::pclose(p);
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return r;
}

TEST(CamerasList, RunsAndSaysWhatIsPresent) {
    const CliRun r = run("cameras list");
    ASSERT_EQ(r.status, 0) << r.out;
    EXPECT_NE(r.out.find("V4L2 video capture devices:"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("libcamera cameras:"), std::string::npos) << r.out;
    if (!std::filesystem::exists("/dev/video0")) {
        EXPECT_NE(r.out.find("No cameras are present"), std::string::npos) << r.out;
    }
    const CliRun j = run("cameras list --json");
    ASSERT_EQ(j.status, 0) << j.out;
    auto parsed = nlohmann::json::parse(j.out);
    EXPECT_TRUE(parsed.contains("v4l2"));
}

TEST(CaptureCommand, FixtureCaptureWritesASession) {
    const auto root = test::tempDir("cli");
    test::writeSequence(root, "front");
    test::writeSequence(root, "profile");
    const auto out = root / "out";
    const CliRun r = run("capture --fixture " + root.string() + " --out " + out.string() +
                         " --settle 100 --flash-width 60");
    ASSERT_EQ(r.status, 0) << r.out;
    for (const char* f : {"front.png", "profile.png", "front_ambient.png", "profile_ambient.png"})
        EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
    std::ifstream in(out / "capture.json");
    auto j = nlohmann::json::parse(in);
    EXPECT_EQ(j["format"], "headbooth-capture/1");
    EXPECT_NE(j["views"]["front"]["source"].get<std::string>().find("004.png"), std::string::npos);

    // Without camera options the configured booth is used: here the default config's V4L2
    // cameras and GPIO chip do not exist, which must be said plainly.
    const CliRun cfg =
        run("capture --config " + (root / "none.toml").string() + " --out " + out.string());
    EXPECT_EQ(cfg.status, 2) << cfg.out;  // a missing config file is a usage error
    EXPECT_NE(cfg.out.find("none.toml"), std::string::npos) << cfg.out;
    const CliRun bad = run("capture --out " + out.string() + " --camera front");
    EXPECT_EQ(bad.status, 2) << bad.out;
    const CliRun miss = run(
        "capture --fixture " + root.string() + " --out " + out.string() +
        " --settle 50 --flash-width 60 --camera profile=fixture:" + (root / "nowhere").string());
    EXPECT_EQ(miss.status, 1) << miss.out;
    EXPECT_NE(miss.out.find("NoDevice"), std::string::npos) << miss.out;
    std::filesystem::remove_all(root);
}

TEST(CaptureCommand, UsesTheConfiguredRig) {
    const auto root = test::tempDir("cli-rig");
    test::writeSequence(root, "front");
    test::writeSequence(root, "profile");
    const auto out = root / "out";
    auto write = [&](const std::string& name, const std::string& toml) {
        std::ofstream(root / name) << toml;
        return (root / name).string();
    };
    // An empty config: the [rig] defaults (500 ms settle, 20 ms pulse, +20 %, two retries).
    const CliRun def = run("--config " + write("empty.toml", "") + " capture --fixture " +
                           root.string() + " --out " + out.string());
    ASSERT_EQ(def.status, 0) << def.out;
    EXPECT_NE(def.out.find("rig: settle 500 ms, flash pulse 20.0 ms, jump >= 2.0 and >= 20 %, 2 "
                           "retries, capture timeout 5000 ms"),
              std::string::npos)
        << def.out;
    auto flashWidth = [&] {
        std::ifstream in(out / "capture.json");
        const auto j = nlohmann::json::parse(in);
        return j["flash"]["end_us"].get<std::int64_t>() - j["flash"]["start_us"].get<std::int64_t>();
    };
    EXPECT_EQ(flashWidth(), 20000);

    const CliRun rig = run("--config " +
                           write("rig.toml",
                                 "[rig]\nsettle_time = \"100ms\"\nflash_pulse = \"60ms\"\n"
                                 "retries = 0\ncapture_timeout = \"4s\"\n") +
                           " capture --fixture " + root.string() + " --out " + out.string());
    ASSERT_EQ(rig.status, 0) << rig.out;
    EXPECT_NE(rig.out.find("rig: settle 100 ms, flash pulse 60.0 ms, jump >= 2.0 and >= 20 %, 0 "
                           "retries, capture timeout 4000 ms"),
              std::string::npos)
        << rig.out;
    EXPECT_EQ(flashWidth(), 60000);

    // rig.brightness_jump: +1000 % is more than the fixture's flash gives; no retry configured.
    const CliRun jump = run("--config " +
                            write("jump.toml", "[rig]\nbrightness_jump = 10.0\nretries = 0\n"
                                               "settle_time = \"100ms\"\n") +
                            " capture --fixture " + root.string() + " --out " + out.string());
    EXPECT_EQ(jump.status, 1) << jump.out;
    EXPECT_NE(jump.out.find("NoFlash"), std::string::npos) << jump.out;
    EXPECT_NE(jump.out.find("% < 1000 % over ambient"), std::string::npos) << jump.out;
    EXPECT_NE(jump.out.find("(after 1 flash attempt)"), std::string::npos) << jump.out;

    // The command line still wins over the config.
    const CliRun cli = run("--config " + (root / "jump.toml").string() +
                           " capture --brightness-jump 0.5 --flash-width 30 --settle 50 --fixture " +
                           root.string() + " --out " + out.string());
    ASSERT_EQ(cli.status, 0) << cli.out;
    EXPECT_NE(cli.out.find("rig: settle 50 ms, flash pulse 30.0 ms, jump >= 2.0 and >= 50 %"),
              std::string::npos)
        << cli.out;
    EXPECT_EQ(flashWidth(), 30000);
    std::filesystem::remove_all(root);
}

}  // namespace
}  // namespace headbooth::capture
