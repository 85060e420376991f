#pragma once
// The daemon's worker threads (internal header): one thread per Worker runs its jobs in order.

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace headbooth::booth::detail {

/// One thread running jobs in order. stop() lets the running job finish and drops the rest;
/// jobs that wait call sleepFor(), which returns early once stopping.
class Worker {
  public:
    explicit Worker(std::string name) : name_(std::move(name)) {}
    ~Worker() { stop(); }
    void start() {
        thread_ = std::thread([this] { run(); });
    }
    void post(std::function<void()> job) {
        {
            std::lock_guard lock(mutex_);
            if (stopping_) return;
            jobs_.push_back(std::move(job));
        }
        cv_.notify_all();
    }
    void stop() {
        {
            std::lock_guard lock(mutex_);
            stopping_ = true;
            jobs_.clear();
        }
        cv_.notify_all();
        if (thread_.joinable()) thread_.join();
    }
    bool stopping() const {
        std::lock_guard lock(mutex_);
        return stopping_;
    }
    /// Waits `d` unless stopping; returns false when stopping.
    bool sleepFor(std::chrono::milliseconds d) {
        std::unique_lock lock(mutex_);
        return !cv_.wait_for(lock, d, [this] { return stopping_; });
    }
    /// Waits `d` unless stopping or another job is posted; returns false in those cases (a
    /// long-running job such as the preview gives way to the next job).
    bool sleepUnlessQueued(std::chrono::milliseconds d) {
        std::unique_lock lock(mutex_);
        return !cv_.wait_for(lock, d, [this] { return stopping_ || !jobs_.empty(); });
    }
    bool hasQueued() const {
        std::lock_guard lock(mutex_);
        return stopping_ || !jobs_.empty();
    }
    std::size_t pending() const {
        std::lock_guard lock(mutex_);
        return jobs_.size() + (busy_ ? 1 : 0);
    }

  private:
    void run();
    std::string name_;
    mutable std::mutex mutex_;
    std::condition_variable cv_;
    std::deque<std::function<void()>> jobs_;
    bool stopping_ = false, busy_ = false;
    std::thread thread_;
};

}  // namespace headbooth::booth::detail
