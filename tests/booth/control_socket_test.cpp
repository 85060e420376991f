#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "headbooth/booth/control_socket.h"
#include "headbooth/booth/event_loop.h"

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
                return nlohmann::json{{"ok", false}, {"error", {{"code", "UnknownCommand"}}}};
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
    EXPECT_EQ(r.error().code, "NoDaemon");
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

TEST_F(ControlSocketTest, SixteenDrippingClientsDoNotLockOutStatus) {
    // Each holds a slot and sends one byte now and then, never a whole line.
    std::vector<int> drippers;
    for (std::size_t i = 0; i < ControlServer::kMaxClients; ++i) drippers.push_back(connectRaw());
    std::atomic<bool> done{false};
    std::thread drip([&] {
        while (!done) {
            for (int fd : drippers) [[maybe_unused]] auto n = ::send(fd, "s", 1, MSG_NOSIGNAL);
            std::this_thread::sleep_for(300ms);
        }
    });
    std::this_thread::sleep_for(500ms);
    for (int i = 0; i < 3; ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        auto r = controlRequest(path_, "status", 1s);
        const auto took = std::chrono::steady_clock::now() - t0;
        ASSERT_TRUE(r.ok()) << "status refused while 16 clients drip: " << r.error().code << ": "
                            << r.error().message;
        EXPECT_EQ((*r)["state"], "idle");
        EXPECT_LT(took, 1s);
    }
    done = true;
    drip.join();
    for (int fd : drippers) ::close(fd);
}

TEST_F(ControlSocketTest, ARequestHasADeadlineThatTricklingBytesDoNotExtend) {
    const int fd = connectRaw();
    const auto t0 = std::chrono::steady_clock::now();
    bool closed = false;
    while (!closed && std::chrono::steady_clock::now() - t0 < ControlServer::kRequestTimeout + 3s) {
        [[maybe_unused]] auto n = ::send(fd, "s", 1, MSG_NOSIGNAL);
        pollfd p{fd, POLLIN, 0};
        if (::poll(&p, 1, 400) > 0) {
            char buf[256];
            while (::recv(fd, buf, sizeof buf, MSG_DONTWAIT) > 0) {
            }
            closed = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT) == 0;
        }
    }
    const auto took = std::chrono::steady_clock::now() - t0;
    ::close(fd);
    EXPECT_TRUE(closed) << "a client sending a byte every 400 ms kept its connection";
    EXPECT_GE(took, ControlServer::kRequestTimeout - 100ms);
    EXPECT_LT(took, ControlServer::kRequestTimeout + 2s);
    // A prompt client on a fresh connection is still served.
    EXPECT_TRUE(controlRequest(path_, "status").ok());
}

TEST_F(ControlSocketTest, OnlyAStaleSocketIsReplaced) {
    EventLoop other;
    auto handler = [](const std::string&, const nlohmann::json&) {
        return nlohmann::json{{"ok", true}};
    };
    // A regular file where the socket should go: refused, file kept.
    const std::string file = path_ + ".file";
    { std::ofstream(file) << "precious"; }
    auto onFile = ControlServer::listen(other, file, "", handler);
    ASSERT_FALSE(onFile.ok());
    EXPECT_EQ(onFile.error().code, "SocketFailed");
    EXPECT_NE(onFile.error().message.find("exists and is not a socket; not removed"),
              std::string::npos)
        << onFile.error().message;
    std::ifstream in(file);
    std::string kept;
    std::getline(in, kept);
    EXPECT_EQ(kept, "precious");
    ::unlink(file.c_str());
    // The socket of a live server: refused, and the first server still answers.
    auto onLive = ControlServer::listen(other, path_, "", handler);
    ASSERT_FALSE(onLive.ok());
    EXPECT_EQ(onLive.error().code, "Busy");
    EXPECT_TRUE(controlRequest(path_, "status").ok());
    // A socket file nobody listens on (its daemon was killed): replaced.
    const std::string stale = path_ + ".stale";
    {
        UniqueFd s(::socket(AF_UNIX, SOCK_STREAM, 0));
        sockaddr_un addr{};
        addr.sun_family = AF_UNIX;
        std::strcpy(addr.sun_path, stale.c_str());
        ASSERT_EQ(::bind(s.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
    }
    auto onStale = ControlServer::listen(other, stale, "", handler);
    ASSERT_TRUE(onStale.ok()) << onStale.error().message;
}

TEST(ControlClient, ARefusalIsReportedAsSuchNotAsNoDaemon) {
    // A daemon that answers Forbidden and closes without reading, as the real one does for a
    // peer that may not control it.
    const std::string path = "/tmp/headbooth-ctl-refuse-" + std::to_string(::getpid()) + ".sock";
    ::unlink(path.c_str());
    UniqueFd server(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strcpy(addr.sun_path, path.c_str());
    ASSERT_EQ(::bind(server.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
    ASSERT_EQ(::listen(server.get(), 4), 0);
    std::thread refuse([&] {
        UniqueFd c(::accept(server.get(), nullptr, nullptr));
        const std::string line =
            R"({"ok":false,"error":{"code":"Forbidden","message":"not allowed to control the booth"}})"
            "\n";
        [[maybe_unused]] auto n = ::send(c.get(), line.data(), line.size(), MSG_NOSIGNAL);
    });
    // A request large enough that the send cannot complete before the close.
    auto r = controlRequest(path, std::string(1 << 20, 'x'), 2s);
    refuse.join();
    ::unlink(path.c_str());
    const std::string code = r.ok() ? (*r)["error"].value("code", "") : r.error().code;
    EXPECT_EQ(code, "Forbidden") << (r.ok() ? r->dump() : r.error().message);
}

}  // namespace
