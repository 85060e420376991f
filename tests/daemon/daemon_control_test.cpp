// headboothd end to end: the control socket under malformed and abandoned requests, and the
// idle screen's live preview of the front camera.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <array>
#include <cstdio>

#include "booth_harness.h"
#include "test_processor.h"

namespace headbooth::booth::test {
namespace {

namespace core = pipeline::core;

int connectTo(const fs::path& path) {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
        ::close(fd);
        return -1;
    }
    return fd;
}

TEST(Daemon, ControlSocketFuzzLeavesItResponsive) {
    Booth b("fuzz");
    b.fixtures(320, 240);
    BoothSettings cfg;
    cfg.width = 320;
    cfg.height = 240;
    b.writeConfig(cfg);
    b.start();
    ASSERT_TRUE(b.waitReady()) << b.log();
    std::mt19937 rng(42);
    // Random bytes, with and without newlines.
    for (int i = 0; i < 300; ++i) {
        const int fd = connectTo(b.socket());
        ASSERT_GE(fd, 0);
        std::string junk(1 + rng() % 600, '\0');
        for (auto& c : junk) c = static_cast<char>(rng() % 256);
        if (rng() % 2) junk += '\n';
        ::send(fd, junk.data(), junk.size(), MSG_NOSIGNAL);
        if (rng() % 3 == 0) ::shutdown(fd, SHUT_WR);  // half-closed
        ::close(fd);
    }
    // A huge line (4 MiB) is answered with TooLong and the connection keeps working.
    {
        const int fd = connectTo(b.socket());
        ASSERT_GE(fd, 0);
        std::thread reader([fd] {
            char buf[4096];
            while (::recv(fd, buf, sizeof buf, 0) > 0) {
            }
        });
        const std::string chunk(64 * 1024, 'x');
        for (int i = 0; i < 64; ++i) ::send(fd, chunk.data(), chunk.size(), MSG_NOSIGNAL);
        ::send(fd, "\nstatus\n", 8, MSG_NOSIGNAL);
        ::shutdown(fd, SHUT_WR);
        reader.join();
        ::close(fd);
    }
    // Malformed JSON, wrong types, unknown commands.
    for (const char* r : {"{", "{\"cmd\": 5}", "[1,2]", "{\"cmd\": \"nope\"}", "nope", "\r",
                          "{\"cmd\": \"status\", \"x\": [[[[[[[[[[[[]]]]]]]]]]]]}"}) {
        auto j = b.request(r);
        EXPECT_TRUE(j.is_object()) << r;
    }
    EXPECT_EQ(b.request("nope")["error"]["code"], "UnknownCommand");
    EXPECT_EQ(b.request("{\"cmd\": 5}")["error"]["code"], "BadRequest");
    // Many idle connections held open (beyond the server's client limit), then released.
    std::vector<int> idle;
    for (int i = 0; i < 40; ++i)
        if (int fd = connectTo(b.socket()); fd >= 0) idle.push_back(fd);
    for (int fd : idle) ::close(fd);
    // A half-written request left hanging, then the peer vanishes.
    if (int fd = connectTo(b.socket()); fd >= 0) {
        ::send(fd, "sta", 3, MSG_NOSIGNAL);
        ::shutdown(fd, SHUT_WR);
        ::close(fd);
    }
    nlohmann::json s;
    EXPECT_TRUE(b.waitFor([](const auto& j) { return j["state"] == "idle"; }, 10s, &s)) << s.dump();
    EXPECT_TRUE(b.alive());
    const ProcUsage u = procUsage(b.pid());
    EXPECT_LT(u.fds, 64) << "connections leaked";
    EXPECT_EQ(b.stop(SIGTERM), 0) << b.log();
}

/// Mean R, G, B of the w×h box centred at (cx, cy).
std::array<double, 3> meanColour(const core::Image8& img, int cx, int cy, int w, int h) {
    std::array<double, 3> m{0, 0, 0};
    int n = 0;
    for (int y = cy - h / 2; y < cy + h / 2; ++y)
        for (int x = cx - w / 2; x < cx + w / 2; ++x, ++n)
            for (int c = 0; c < 3; ++c) m[static_cast<std::size_t>(c)] += img.at(x, y, c);
    for (auto& v : m) v /= std::max(1, n);
    return m;
}

// The idle screen mirrors the front camera (throttled preview grabs on the capture worker), and the
// preview stops while the booth captures and processes.
TEST(Daemon, IdleScreenShowsTheFrontCameraPreview) {
    Booth b("preview");
    // A strongly tinted front camera, so its image is told apart from any screen colour.
    const std::array<double, 3> tint{1.8, 0.35, 1.0};
    b.fixtures(320, 240, tint);
    BoothSettings cfg;
    cfg.width = 320;
    cfg.height = 240;
    cfg.countdown = "0s";
    b.writeConfig(cfg);
    b.start({"HEADBOOTH_TEST_PROCESS_MS=1500"}, {}, /*dumpFrames=*/true);
    ASSERT_TRUE(b.waitReady()) << b.log();
    nlohmann::json s;
    ASSERT_TRUE(
        b.waitFor([](const auto& j) { return j["preview"].value("frames", 0) >= 10; }, 20s, &s))
        << s.dump() << b.log();

    fs::path shot;
    for (int i = 0; i < 100 && shot.empty(); ++i) {
        for (const auto& e : fs::directory_iterator(b.frames()))
            if (e.path().stem().string().find("-idle-preview") != std::string::npos &&
                e.path().filename().string()[0] != '.')
                shot = e.path();
        if (shot.empty()) std::this_thread::sleep_for(100ms);
    }
    ASSERT_FALSE(shot.empty()) << "no idle frame with the preview was dumped";
    auto screen = core::readImage(shot.string());
    ASSERT_TRUE(screen) << screen.error().message;
    auto camera = core::readImage((b.fixtureDir() / "sequence/front/frames/000.png").string());
    ASSERT_TRUE(camera) << camera.error().message;
    // The centre of the screen is the centre of the (mirrored, scaled) camera image.
    const auto want = meanColour(*camera, camera->width / 2, camera->height / 2, 40, 30);
    const auto got = meanColour(*screen, screen->width / 2, screen->height / 2, 20, 16);
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(got[static_cast<std::size_t>(c)], want[static_cast<std::size_t>(c)], 25.0)
            << "channel " << c << " of " << shot << " vs the front fixture";
    EXPECT_GT(got[0] - got[1], 60.0) << "the tint of the front camera is not on the screen";

    // Captures and processing stop the preview; idle resumes it.
    auto t = b.request("trigger");
    ASSERT_TRUE(t.value("accepted", false)) << t.dump();
    ASSERT_TRUE(b.waitFor([](const auto& j) { return j["state"] == "processing"; }, 20s, &s))
        << s.dump();
    std::this_thread::sleep_for(200ms);  // a grab in flight when the press came is delivered
    const auto during = b.status();
    std::this_thread::sleep_for(700ms);
    const auto later = b.status();
    ASSERT_EQ(later["state"], "processing") << later.dump();
    EXPECT_FALSE(later["preview"].value("running", true));
    EXPECT_EQ(later["preview"].value("frames", 0), during["preview"].value("frames", 0));
    ASSERT_TRUE(b.waitFor([](const auto& j) { return j["state"] == "idle"; }, 30s, &s)) << s.dump();
    const int resumed = s["preview"].value("frames", 0);
    EXPECT_TRUE(b.waitFor(
        [resumed](const auto& j) { return j["preview"].value("frames", 0) >= resumed + 5; }, 10s,
        &s))
        << s.dump();
    // Throttled: ≈ 12 frames a second at most.
    const auto a0 = b.status();
    std::this_thread::sleep_for(1000ms);
    const auto a1 = b.status();
    EXPECT_LE(a1["preview"].value("frames", 0) - a0["preview"].value("frames", 0), 16);
    EXPECT_EQ(b.stop(SIGTERM), 0) << b.log();
}

}  // namespace
}  // namespace headbooth::booth::test
