#include <poll.h>
#include <unistd.h>

#include <csignal>
#include <thread>

#include <gtest/gtest.h>

#include "headbooth/booth/event_loop.h"

using namespace headbooth::booth;
using namespace std::chrono_literals;

TEST(EventLoop, TimersFireInOrderAndCancel) {
    EventLoop loop;
    std::vector<int> fired;
    loop.addTimer(30ms, [&] { fired.push_back(2); });
    loop.addTimer(10ms, [&] { fired.push_back(1); });
    auto cancelled = loop.addTimer(20ms, [&] { fired.push_back(99); });
    loop.cancelTimer(cancelled);
    loop.addTimer(50ms, [&] { loop.quit(7); });
    EXPECT_EQ(loop.run(), 7);
    EXPECT_EQ(fired, (std::vector<int>{1, 2}));
}

TEST(EventLoop, PostFromOtherThreadRunsOnLoop) {
    EventLoop loop;
    std::thread::id ran;
    std::thread t([&] {
        loop.post([&] {
            ran = std::this_thread::get_id();
            loop.quit();
        });
    });
    loop.run();
    t.join();
    EXPECT_EQ(ran, std::this_thread::get_id());
}

TEST(EventLoop, FdCallbackAndSignal) {
    EventLoop loop;
    int p[2];
    ASSERT_EQ(::pipe(p), 0);
    int reads = 0;
    loop.watchFd(p[0], POLLIN, [&](short) {
        char c;
        if (::read(p[0], &c, 1) == 1) ++reads;
    });
    bool hup = false;
    loop.onSignal(SIGUSR2, [&] {
        hup = true;
        loop.quit();
    });
    ASSERT_EQ(::write(p[1], "x", 1), 1);
    loop.runOnce(100ms);
    EXPECT_EQ(reads, 1);
    ::kill(::getpid(), SIGUSR2);
    loop.run();
    EXPECT_TRUE(hup);
    ::close(p[0]);
    ::close(p[1]);
}
