#include "headbooth/booth/daemon.h"

#include <fcntl.h>
#include <poll.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>

#include "daemon_impl.h"
#include "headbooth/config/version.h"
#include "headbooth/fnv1a.h"

namespace headbooth::booth {

namespace fs = std::filesystem;

fs::path sessionsRoot(const config::Config& c) {
    return fs::path(c.storage.stateDir) / "sessions";
}
fs::path busyLockPath(const config::Config& c) {
    return fs::path(c.booth.controlSocket).parent_path() / "busy.lock";
}
std::string fullConfigHash(const config::Config& c) {
    return hex16(fnv1a(config::dump(c)));
}

namespace detail {

using namespace std::chrono_literals;

int Daemon::start() {
    // Signals first: every thread started later inherits the blocked mask, so SIGTERM & co.
    // only ever arrive through the loop's signalfd.
    loop_.onSignal(SIGTERM, [this] { terminate("SIGTERM"); });
    loop_.onSignal(SIGINT, [this] { terminate("SIGINT"); });
    loop_.onSignal(SIGHUP, [this] { reload(); });
    ::signal(SIGPIPE, SIG_IGN);

    logger().info("headboothd {} (git {}) starting; config: {}", versionString(), gitRevision(),
                  configFiles_.empty() ? std::string("defaults only")
                                       : configFiles_.front().string() +
                                             (configFiles_.size() > 1 ? " + conf.d" : ""));
    std::error_code ec;
    fs::create_directories(store_.root(), ec);
    if (ec) {
        logger().critical("cannot create the sessions directory {}: {}", store_.root().string(),
                          ec.message());
        return 1;
    }
    // Crash recovery: complete captures left in .incoming move into place, stale output
    // staging directories go. Nothing captured is ever deleted here.
    // Encoding scratch directories of a previous run never hold anything the store needs.
    for (const auto& e : fs::directory_iterator(store_.root() / ".incoming", ec))
        if (e.path().filename().string().rfind(".encode-", 0) == 0) fs::remove_all(e.path(), ec);
    ec.clear();
    const auto sessions = store_.scan();
    std::size_t unprocessed = 0;
    for (const auto& s : sessions)
        if (s.state == SessionState::Captured) ++unprocessed;
    logger().info("{} sessions in {}, {} captured but not processed (headbooth batch does them)",
                  sessions.size(), store_.root().string(), unprocessed);

    const fs::path runtimeDir = fs::path(cfg_.booth.controlSocket).parent_path();
    fs::create_directories(runtimeDir, ec);
    busyFd_.reset(::open(busyLockPath(cfg_).c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644));
    if (!busyFd_.valid())
        logger().warn("cannot open the busy lock {}: {} (batch runs will not yield)",
                      busyLockPath(cfg_).string(), std::strerror(errno));

    auto server = ControlServer::listen(
        loop_, cfg_.booth.controlSocket, cfg_.booth.controlGroup,
        [this](const std::string& cmd, const nlohmann::json& req) { return control(cmd, req); });
    if (!server) {
        logger().critical("control socket: {}", server.error().message);
        return 1;
    }
    control_ = std::move(*server);

    if (cfg_.display.surface != config::Surface::None) {
        auto d = display::DisplayThread::start(displayOptions(cfg_));
        if (!d) {
            logger().critical("display ({}): {}: {}", config::toString(cfg_.display.surface),
                              errcName(d.error().code), d.error().message);
            return 1;
        }
        display_ = std::move(*d);
        logger().info("display: {}", display_->describe());
    } else {
        logger().warn("display.surface = \"none\": running without a screen");
    }
    if (!options_.dumpFramesDir.empty()) fs::create_directories(options_.dumpFramesDir, ec);

    auto cap = capture::buildCapture(cfg_);
    if (!cap) {
        logger().critical("capture: {}: {}", errcName(cap.error().code), cap.error().message);
        return cap.error().code == Errc::BadInput ? 2 : 1;
    }
    capture_ = std::move(*cap);
    if (capture_.button) {
        loop_.watchFd(capture_.button->eventFd(), POLLIN, [this](short) { pollButton(); });
        scheduleButton();
    }

    captureWorker_.start();
    processWorker_.start();
    dumpWorker_.start();
    // Load the pipeline's models now (seconds), not when the first visitor is waiting; a failure
    // is logged here and retried (and reported) by the first processing.
    processorState_ = options_.processor ? "loading" : "none";
    processWorker_.post([this, cfg = cfg_] {
        const auto t0 = std::chrono::steady_clock::now();
        if (auto why = ensureProcessor(cfg))
            logger().error("pipeline unavailable: {} (retried at the next capture)", *why);
        else if (processor_)
            logger().info(
                "processor ready in {:.2f} s",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    });
    notifier_.startWatchdog(loop_);
    loop_.addTimer(
        10s,
        [this] {
            checkDisk();
            updatePreview();  // self-healing should a preview job have given way and not resumed
        },
        true);
    loop_.addTimer(
        10min, [this] { runRetention(); }, true);
    runRetention();
    startCameras();
    return 0;
}

}  // namespace detail

using detail::Daemon;
using detail::logger;

int runDaemon(const DaemonOptions& options) {
    config::Loaded loaded;
    try {
        loaded = config::load(options.configPath);
    } catch (const config::ConfigError& e) {
        for (const auto& issue : e.issues()) logger().critical("config: {}", issue.format());
        logger().critical("headboothd: {} configuration problem{}; not starting", e.issues().size(),
                          e.issues().size() == 1 ? "" : "s");
        return 2;
    }
    for (const auto& p : log::configure(loaded.config.logging))
        logger().warn("HEADBOOTH_LOG: {}", p);
    Daemon daemon(options, std::move(loaded));
    if (const int rc = daemon.start(); rc != 0) return rc;
    const int rc = daemon.run();
    logger().info("stopped");
    return rc;
}

}  // namespace headbooth::booth
