#include "headbooth/booth/event_loop.h"

#include <poll.h>
#include <sys/eventfd.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <stdexcept>
#include <string>
#include <system_error>

namespace headbooth::booth {

EventLoop::EventLoop() : wakeFd_(::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK)) {
    if (!wakeFd_.valid()) throw std::system_error(errno, std::generic_category(), "eventfd");
    sigemptyset(&signalMask_);
}

EventLoop::~EventLoop() = default;

void EventLoop::watchFd(int fd, short events, FdCallback cb) {
    fds_[fd] = {events, std::move(cb)};
}
void EventLoop::unwatchFd(int fd) {
    fds_.erase(fd);
}

EventLoop::TimerId EventLoop::addTimer(Clock::duration delay, std::function<void()> cb,
                                       bool repeat) {
    const TimerId id = nextTimer_++;
    timers_[id] = Timer{Clock::now() + delay, delay, repeat, std::move(cb)};
    return id;
}

void EventLoop::cancelTimer(TimerId id) {
    timers_.erase(id);
}

void EventLoop::onSignal(int signo, std::function<void()> cb) {
    sigaddset(&signalMask_, signo);
    if (::pthread_sigmask(SIG_BLOCK, &signalMask_, nullptr) != 0)
        throw std::runtime_error("cannot block signal " + std::to_string(signo));
    const int fd = ::signalfd(signalFd_.valid() ? signalFd_.get() : -1, &signalMask_,
                              SFD_CLOEXEC | SFD_NONBLOCK);
    if (fd < 0) throw std::system_error(errno, std::generic_category(), "signalfd");
    if (!signalFd_.valid()) signalFd_.reset(fd);
    signalHandlers_[signo] = std::move(cb);
}

void EventLoop::post(std::function<void()> fn) {
    {
        std::lock_guard lock(postedMutex_);
        posted_.push_back(std::move(fn));
    }
    const std::uint64_t one = 1;
    [[maybe_unused]] auto n = ::write(wakeFd_.get(), &one, sizeof one);
}

void EventLoop::drainPosted() {
    std::uint64_t count;
    while (::read(wakeFd_.get(), &count, sizeof count) > 0) {
    }
    std::deque<std::function<void()>> batch;
    {
        std::lock_guard lock(postedMutex_);
        batch.swap(posted_);
    }
    for (auto& fn : batch) fn();
}

void EventLoop::runDueTimers() {
    const auto now = Clock::now();
    std::vector<TimerId> due;
    for (const auto& [id, t] : timers_)
        if (t.due <= now) due.push_back(id);
    for (TimerId id : due) {
        auto it = timers_.find(id);
        if (it == timers_.end()) continue;  // cancelled by an earlier callback
        auto cb = it->second.cb;
        if (it->second.repeat)
            it->second.due = now + it->second.period;
        else
            timers_.erase(it);
        cb();
    }
}

void EventLoop::runOnce(Clock::duration maxWait) {
    auto wait = maxWait;
    const auto now = Clock::now();
    for (const auto& [id, t] : timers_)
        wait = std::min(wait, std::max(Clock::duration::zero(), t.due - now));
    std::vector<pollfd> pfds;
    pfds.push_back({wakeFd_.get(), POLLIN, 0});
    if (signalFd_.valid()) pfds.push_back({signalFd_.get(), POLLIN, 0});
    const std::size_t firstUser = pfds.size();
    for (const auto& [fd, entry] : fds_) pfds.push_back({fd, entry.first, 0});
    const int ms = static_cast<int>(std::chrono::ceil<std::chrono::milliseconds>(wait).count());
    const int n = ::poll(pfds.data(), pfds.size(), ms);
    if (n < 0 && errno != EINTR) throw std::system_error(errno, std::generic_category(), "poll");
    if (n > 0) {
        if (pfds[0].revents) drainPosted();
        if (signalFd_.valid() && pfds[1].revents) {
            signalfd_siginfo info;
            while (::read(signalFd_.get(), &info, sizeof info) == sizeof info) {
                auto it = signalHandlers_.find(static_cast<int>(info.ssi_signo));
                if (it != signalHandlers_.end()) it->second();
            }
        }
        for (std::size_t i = firstUser; i < pfds.size(); ++i) {
            if (!pfds[i].revents) continue;
            auto it = fds_.find(pfds[i].fd);
            if (it == fds_.end()) continue;  // removed by an earlier callback
            auto cb = it->second.second;     // copy: the callback may unwatch itself
            cb(pfds[i].revents);
        }
    }
    runDueTimers();
}

int EventLoop::run() {
    running_ = true;
    while (running_) runOnce(std::chrono::seconds(1));
    return exitCode_;
}

void EventLoop::quit(int exitCode) {
    exitCode_ = exitCode;
    running_ = false;
}

}  // namespace headbooth::booth
