#include "worker.h"

#include <exception>

#include "headbooth/config/log.h"

namespace headbooth::booth::detail {

void Worker::run() {
    for (;;) {
        std::function<void()> job;
        {
            std::unique_lock lock(mutex_);
            cv_.wait(lock, [this] { return stopping_ || !jobs_.empty(); });
            if (stopping_ && jobs_.empty()) return;
            job = std::move(jobs_.front());
            jobs_.pop_front();
            busy_ = true;
        }
        try {
            job();
        } catch (const std::exception& e) {
            log::get(log::Category::Booth)
                ->error("{} worker: unexpected exception: {}", name_, e.what());
        }
        std::lock_guard lock(mutex_);
        busy_ = false;
    }
}

}  // namespace headbooth::booth::detail
