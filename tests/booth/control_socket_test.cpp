#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "headbooth/booth/control_socket.h"
#include "headbooth/booth/event_loop.h"

using headbooth::Errc;

using namespace headbooth::booth;
using namespace std::chrono_literals;

namespace {

class ControlSocketTest : public ::testing::Test {
  protected:
    void SetUp() override {
        path_ = "/tmp/headbooth-ctl-" + std::to_string(::getpid()) + ".sock";
        auto server = ControlServer::listen(
            loop_, path_, "", [this](const std::string& cmd, const nlohmann::json&) {
                ++requests_;
                if (cmd == "status") return nlohmann::json{{"ok", true}, {"state", "idle"}};
                if (cmd == "trigger") {
                    ++triggers_;
                    return nlohmann::json{{"ok", true}};
                }
                return nlohmann::json{{"ok", false}, {"error", {{"code", Errc::UnknownCommand}}}};
            });
        ASSERT_TRUE(server.ok()) << server.error().message;
        server_ = std::move(server.value());
        stop_ = false;
        thread_ = std::thread([this] {
            while (!stop_) loop_.runOnce(20ms);
        });
    }
    void TearDown() override {
        stop_ = true;
        thread_.join();
        server_.reset();
    }
    int connectRaw() {
        int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
        sockaddr_un addr{};
        addr.sun_family = AF_UNIX;
        std::strcpy(addr.sun_path, path_.c_str());
        EXPECT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
        return fd;
    }

    EventLoop loop_;
    std::string path_;
    std::unique_ptr<ControlServer> server_;
    std::thread thread_;
    std::atomic<bool> stop_{false};
    std::atomic<int> requests_{0};
    std::atomic<int> triggers_{0};
};

TEST_F(ControlSocketTest, AnswersPlainAndJsonRequests) {
    auto r = controlRequest(path_, "status");
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ((*r)["state"], "idle");
    auto t = controlRequest(path_, R"({"cmd": "trigger"})");
    ASSERT_TRUE(t.ok());
    EXPECT_EQ(triggers_.load(), 1);
    auto bad = controlRequest(path_, R"({"nocmd": 1})");
    ASSERT_TRUE(bad.ok());
    EXPECT_EQ((*bad)["error"]["code"], "BadRequest");
}

TEST_F(ControlSocketTest, MissingDaemonIsNamed) {
    auto r = controlRequest("/tmp/headbooth-no-such.sock", "status", 200ms);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::NoDaemon);
}

TEST_F(ControlSocketTest, SurvivesGarbageHugeLinesAndHalfClosedClients) {
    std::mt19937 rng(42);
    for (int i = 0; i < 50; ++i) {
        const int fd = connectRaw();
        std::string junk(rng() % 3000, '\0');
        for (auto& ch : junk) ch = static_cast<char>(rng());
        [[maybe_unused]] auto n = ::send(fd, junk.data(), junk.size(), MSG_NOSIGNAL);
        if (i % 3 == 0) ::shutdown(fd, SHUT_WR);
        ::close(fd);
    }
    // Let the server take in and drop the garbage clients (it serves at most kMaxClients at
    // once) before the next check.
    for (int i = 0; i < 200; ++i) {
        auto r = controlRequest(path_, "status", 500ms);
        if (r.ok() && r->value("state", "") == "idle") break;
        std::this_thread::sleep_for(20ms);
    }
    std::this_thread::sleep_for(100ms);
    // A 1 MiB line is refused with TooLong and the connection still works afterwards.
    const int fd = connectRaw();
    std::string huge(1 << 20, 'x');
    std::thread writer([&] {
        [[maybe_unused]] auto n = ::send(fd, huge.data(), huge.size(), MSG_NOSIGNAL);
        [[maybe_unused]] auto m = ::send(fd, "\nstatus\n", 8, MSG_NOSIGNAL);
    });
    std::string got;
    char buf[512];
    while (got.find("idle") == std::string::npos) {
        const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
        if (n <= 0) break;
        got.append(buf, static_cast<std::size_t>(n));
    }
    writer.join();
    ::close(fd);
    EXPECT_NE(got.find("TooLong"), std::string::npos);
    EXPECT_NE(got.find("idle"), std::string::npos);
    auto r = controlRequest(path_, "status");
    ASSERT_TRUE(r.ok()) << "daemon stopped answering after garbage: " << r.error().message;
}

}  // namespace
