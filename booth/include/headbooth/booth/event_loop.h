#pragma once
// The daemon's one event loop (docs/architecture.md §13: one typed message queue into the main
// loop; callbacks post, the loop decides). poll(2) over registered fds, timerfd timers, signalfd
// signals and an eventfd-backed queue other threads post closures to. Every wait is bounded by
// the nearest timer, so the loop never blocks forever.

#include <chrono>
#include <csignal>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <vector>

#include "headbooth/unique_fd.h"

namespace headbooth::booth {

/// The project's one descriptor owner (headbooth/unique_fd.h), as booth code names it.
using headbooth::UniqueFd;

class EventLoop {
  public:
    using Clock = std::chrono::steady_clock;
    using FdCallback = std::function<void(short revents)>;
    using TimerId = std::uint64_t;

    EventLoop();
    ~EventLoop();
    EventLoop(const EventLoop&) = delete;
    EventLoop& operator=(const EventLoop&) = delete;

    /// Calls `cb` on the loop thread whenever `fd` is ready for `events` (POLLIN, ...).
    void watchFd(int fd, short events, FdCallback cb);
    void unwatchFd(int fd);

    /// One-shot timer after `delay`; repeating when `repeat`. Returns an id for cancelTimer.
    TimerId addTimer(Clock::duration delay, std::function<void()> cb, bool repeat = false);
    void cancelTimer(TimerId id);

    /// Blocks `signo` for the process and delivers it on the loop thread (signalfd). Call from
    /// the main thread before starting other threads so they inherit the mask.
    void onSignal(int signo, std::function<void()> cb);

    /// Thread-safe: runs `fn` on the loop thread soon.
    void post(std::function<void()> fn);

    /// Runs until quit(); returns the exit code given to quit().
    int run();
    /// Runs one iteration, waiting at most `maxWait` (tests).
    void runOnce(Clock::duration maxWait);
    void quit(int exitCode = 0);
    bool running() const { return running_; }

  private:
    struct Timer {
        Clock::time_point due;
        Clock::duration period;
        bool repeat;
        std::function<void()> cb;
    };
    void drainPosted();
    void runDueTimers();

    UniqueFd wakeFd_;
    UniqueFd signalFd_;
    sigset_t signalMask_{};
    std::map<int, std::function<void()>> signalHandlers_;
    std::map<int, std::pair<short, FdCallback>> fds_;
    std::map<TimerId, Timer> timers_;
    TimerId nextTimer_ = 1;
    std::mutex postedMutex_;
    std::deque<std::function<void()>> posted_;
    bool running_ = false;
    int exitCode_ = 0;
};

}  // namespace headbooth::booth
