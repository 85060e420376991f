#include "daemon_impl.h"

#include <sys/statvfs.h>

#include <algorithm>

#include "headbooth/capture/clock.h"

namespace headbooth::booth::detail {

std::optional<DiskSpace> diskSpace(const fs::path& p) {
    struct statvfs st {};
    if (::statvfs(p.c_str(), &st) != 0) return std::nullopt;
    return DiskSpace{static_cast<std::uint64_t>(st.f_bavail) * st.f_frsize,
                     static_cast<std::uint64_t>(st.f_blocks) * st.f_frsize};
}

void Daemon::pollButton() {
    auto events = capture_.button->poll(capture::monotonicUs());
    if (!events) {
        logger().warn("button: {}", events.error().message);
    } else {
        for (const auto& e : *events) {
            if (e.kind == capture::ButtonEventKind::Click) {
                logger().info("button pressed");
                dispatch(event::Press{});
            } else if (e.kind == capture::ButtonEventKind::LongPress) {
                logger().info("button held for {} ms (no action)", e.heldUs / 1000);
            }
        }
    }
    scheduleButton();
}

void Daemon::scheduleButton() {
    loop_.cancelTimer(buttonTimer_);
    const auto due = capture_.button->nextDeadlineUs();
    if (!due) return;
    const auto wait =
        std::chrono::microseconds(std::max<std::int64_t>(0, *due - capture::monotonicUs()));
    buttonTimer_ = loop_.addTimer(wait, [this] { pollButton(); });
}

void Daemon::reload() {
    logger().info("reloading the configuration");
    notifier_.reloading();
    try {
        auto loaded = config::load(options_.configPath);
        lastReloadError_.clear();
        const config::Config& n = loaded.config;
        for (const auto& p : log::configure(n.logging)) logger().warn("HEADBOOTH_LOG: {}", p);
        flow_.setSettings(flowSettings(n));
        // Cameras, GPIO, display and the control socket are opened once; their changes need a
        // restart (systemctl restart headbooth). Everything else applies now.
        // Compare only what needs a restart (countdown and result time apply live).
        auto hardware = [](const config::Config& c) {
            config::Config h;
            h.cameras = c.cameras;
            h.gpio = c.gpio;
            h.rig = c.rig;
            h.display = c.display;
            h.display.countdown = {};
            h.display.resultTime = {};
            h.pipeline = c.pipeline;
            h.booth.controlSocket = c.booth.controlSocket;
            h.storage.stateDir = c.storage.stateDir;
            return config::dump(h);
        };
        const bool hardwareChanged = hardware(n) != hardware(cfg_);
        const auto keep = cfg_;
        cfg_ = n;
        cfg_.cameras = keep.cameras;
        cfg_.gpio = keep.gpio;
        cfg_.rig = keep.rig;
        cfg_.pipeline = keep.pipeline;
        cfg_.display = keep.display;
        cfg_.display.countdown = n.display.countdown;
        cfg_.display.resultTime = n.display.resultTime;
        cfg_.booth.controlSocket = keep.booth.controlSocket;
        cfg_.storage.stateDir = keep.storage.stateDir;
        configFiles_ = loaded.files;
        if (hardwareChanged)
            logger().warn(
                "reload: camera, GPIO, rig, display, socket or state-directory changes "
                "take effect after a restart");
        logger().info("configuration reloaded");
        checkDisk();
    } catch (const config::ConfigError& e) {
        lastReloadError_.clear();
        for (const auto& issue : e.issues()) {
            logger().error("reload refused: {}", issue.format());
            if (lastReloadError_.empty()) lastReloadError_ = issue.format();
        }
        logger().error("reload refused ({} problem{}); the previous configuration stays in use",
                       e.issues().size(), e.issues().size() == 1 ? "" : "s");
        notifier_.status("reload refused: " + lastReloadError_);
    }
    notifier_.ready();
}

void Daemon::terminate(const char* why) {
    if (stopping_) {
        logger().warn("{} again: abandoning the session in hand", why);
        abort_ = true;
        return;
    }
    stopping_ = true;
    previewWanted_ = false;
    logger().info(
        "{}: stopping (a capture in hand is finished and stored; processing is "
        "abandoned and left for headbooth batch)",
        why);
    notifier_.stopping();
    notifier_.status("stopping");
    abort_ = true;
    loop_.quit(0);
}

void Daemon::runRetention() {
    if (retentionPending_) return;
    retentionPending_ = true;
    SessionStore::Retention r;
    if (cfg_.storage.retention.maxAge.count() > 0)
        r.maxAge = std::chrono::duration_cast<std::chrono::seconds>(cfg_.storage.retention.maxAge);
    if (cfg_.storage.retention.maxSize.bytes > 0) r.maxBytes = cfg_.storage.retention.maxSize.bytes;
    const std::uint64_t minFree = cfg_.storage.retention.minFree.bytes;
    processWorker_.post([this, r, minFree]() mutable {
        // min_free: shrink the size budget by what is missing (processed sessions only go).
        if (auto d = diskSpace(store_.root()); d && d->freeBytes < minFree) {
            std::uintmax_t total = 0;
            for (const auto& s : store_.scan()) total += s.bytes;
            const std::uint64_t missing = minFree - d->freeBytes;
            const std::uintmax_t budget = total > missing ? total - missing : 0;
            r.maxBytes = r.maxBytes ? std::min<std::uintmax_t>(*r.maxBytes, budget) : budget;
        }
        for (const auto& id : store_.applyRetention(r))
            logger().info("retention: removed processed session {}", id);
        loop_.post([this] {
            retentionPending_ = false;
            applyDisk();
        });
    });
}

void Daemon::checkDisk() {
    const auto d = diskSpace(store_.root());
    if (!d) return;
    const bool full = d->freeBytes < cfg_.storage.retention.minFree.bytes;
    // Below min_free: let retention free what it may first; applyDisk() decides afterwards.
    if (full && !diskFull_) return runRetention();
    applyDisk();
}

void Daemon::applyDisk() {
    const auto d = diskSpace(store_.root());
    if (!d) return;
    const std::uint64_t minFree = cfg_.storage.retention.minFree.bytes;
    const bool full = d->freeBytes < minFree;
    if (full == diskFull_) return;
    diskFull_ = full;
    if (full) {
        const std::string msg = "storage full: " + std::to_string(d->freeBytes >> 20) +
                                " MiB free, storage.retention.min_free is " +
                                std::to_string(minFree >> 20) + " MiB";
        logger().error("{}", msg);
        dispatch(event::DiskFull{msg});
    } else {
        logger().info("storage has room again ({} MiB free)", d->freeBytes >> 20);
        dispatch(event::DiskOk{});
    }
}

}  // namespace headbooth::booth::detail
