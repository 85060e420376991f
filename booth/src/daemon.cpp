#include "headbooth/booth/daemon.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <fstream>
#include <future>
#include <iterator>
#include <map>
#include <mutex>
#include <thread>

#include "headbooth/booth/control_socket.h"
#include "headbooth/booth/event_loop.h"
#include "headbooth/booth/notify.h"
#include "headbooth/booth/session_store.h"
#include "headbooth/booth/state_machine.h"
#include "headbooth/capture/clock.h"
#include "headbooth/capture/from_config.h"
#include "headbooth/config/log.h"
#include "headbooth/config/version.h"
#include "headbooth/display/display_thread.h"
#include "headbooth/pipeline/export/gltf.h"

namespace headbooth::booth {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

template <class... Ts>
struct Overload : Ts... {
    using Ts::operator()...;
};
template <class... Ts>
Overload(Ts...) -> Overload<Ts...>;

spdlog::logger& logger() {
    return *log::get(log::Category::Booth);
}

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
    void run() {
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
                logger().error("{} worker: unexpected exception: {}", name_, e.what());
            }
            std::lock_guard lock(mutex_);
            busy_ = false;
        }
    }
    std::string name_;
    mutable std::mutex mutex_;
    std::condition_variable cv_;
    std::deque<std::function<void()>> jobs_;
    bool stopping_ = false, busy_ = false;
    std::thread thread_;
};

FlowSettings flowSettings(const config::Config& c) {
    FlowSettings s;
    s.countdownSeconds = static_cast<int>(
        std::chrono::duration_cast<std::chrono::seconds>(c.display.countdown).count());
    s.resultDuration =
        std::max(1s, std::chrono::duration_cast<std::chrono::seconds>(c.display.resultTime));
    s.pressDuringProcessing = c.booth.pressWhileProcessing == config::BusyPress::Queue
                                  ? PressPolicy::Queue
                                  : PressPolicy::Refuse;
    return s;
}

display::DisplayOptions displayOptions(const config::Config& c) {
    display::DisplayOptions o;
    o.surface = c.display.surface == config::Surface::Kms ? "kms" : "headless";
    const std::string& mode = c.display.mode;
    int w = 0, h = 0;
    if (mode != "auto" && std::sscanf(mode.c_str(), "%dx%d", &w, &h) == 2 && w > 0 && h > 0) {
        o.surfaceOptions.width = w;
        o.surfaceOptions.height = h;
        o.surfaceOptions.mode = mode;
    }
    if (c.display.connector != "auto") o.surfaceOptions.connector = c.display.connector;
    switch (c.display.shading) {
        case config::Shading::Unlit:
            o.renderer.shading = display::Shading::Unlit;
            break;
        case config::Shading::Phong:
            o.renderer.shading = display::Shading::Phong;
            break;
        case config::Shading::Normalmap:
            o.renderer.shading = display::Shading::Normalmap;
            break;
        case config::Shading::Tsd:
            o.renderer.shading = display::Shading::Tsd;
            break;
    }
    o.renderer.msaaSamples = c.display.msaa;
    switch (c.display.antialias) {
        case config::Antialias::Auto:
            o.renderer.antialias = display::Antialias::Auto;
            break;
        case config::Antialias::Msaa:
            o.renderer.antialias = display::Antialias::Msaa;
            break;
        case config::Antialias::Fxaa:
            o.renderer.antialias = display::Antialias::Fxaa;
            break;
        case config::Antialias::Off:
            o.renderer.antialias = display::Antialias::Off;
            break;
    }
    o.renderer.fontPath = c.display.font;
    o.renderer.turntable.degreesPerSecond = c.display.turntable.speed;
    o.renderer.turntable.tiltDegrees = c.display.turntable.tilt;
    o.renderer.turntable.distanceMm = c.display.turntable.distance;
    auto& t = o.renderer.texts;
    t.idleInstructions = c.display.texts.idle;
    t.countdownHint = c.display.texts.countdown;
    t.processingTitle = c.display.texts.processing;
    t.resultTitle = c.display.texts.result;
    t.genericError.what = c.display.texts.error;
    // A headless surface is not a screen anyone watches: keep its CPU cost low.
    if (o.surface == "headless") o.maxFps = 10;
    return o;
}

const char* screenName(Screen s) {
    switch (s) {
        case Screen::Idle:
            return "idle";
        case Screen::Countdown:
            return "countdown";
        case Screen::Capturing:
            return "capturing";
        case Screen::Processing:
            return "processing";
        case Screen::Result:
            return "result";
        case Screen::Error:
            return "error";
        case Screen::Unavailable:
            return "unavailable";
        case Screen::OutOfOrder:
            return "out-of-order";
    }
    return "?";
}

bool isCameraError(Errc code) {
    return code == Errc::Timeout || code == Errc::Disconnected || code == Errc::NoDevice ||
           code == Errc::Busy || code == Errc::BadFrame || code == Errc::IoError;
}

Result<std::vector<std::uint8_t>> readBytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    if (!in) return makeError(Errc::WriteFailed, p.string() + ": cannot read back");
    return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}

std::uint64_t fnv1a(const std::string& s) {
    std::uint64_t h = 1469598103934665603ULL;
    for (unsigned char c : s) {
        h ^= c;
        h *= 1099511628211ULL;
    }
    return h;
}

struct DiskSpace {
    std::uint64_t freeBytes = 0, totalBytes = 0;
};
std::optional<DiskSpace> diskSpace(const fs::path& p) {
    struct statvfs st {};
    if (::statvfs(p.c_str(), &st) != 0) return std::nullopt;
    return DiskSpace{static_cast<std::uint64_t>(st.f_bavail) * st.f_frsize,
                     static_cast<std::uint64_t>(st.f_blocks) * st.f_frsize};
}

std::string shortId(const std::string& sessionId) {
    const auto dash = sessionId.rfind('-');
    std::string s = dash == std::string::npos ? sessionId : sessionId.substr(dash + 1);
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::toupper(c); });
    return s;
}

}  // namespace

fs::path sessionsRoot(const config::Config& c) {
    return fs::path(c.storage.stateDir) / "sessions";
}
fs::path busyLockPath(const config::Config& c) {
    return fs::path(c.booth.controlSocket).parent_path() / "busy.lock";
}
std::string configHash(const config::Config& c) {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx",
                  static_cast<unsigned long long>(fnv1a(config::dump(c))));
    return buf;
}

// ---------------------------------------------------------------------------------------------

class Daemon {
  public:
    Daemon(const DaemonOptions& options, config::Loaded loaded)
        : options_(options),
          cfg_(std::move(loaded.config)),
          configFiles_(std::move(loaded.files)),
          store_(sessionsRoot(cfg_)),
          flow_(flowSettings(cfg_)) {}

    ~Daemon() { shutdownWorkers(); }

    int start();
    int run() { return loop_.run(); }

  private:
    // Flow.
    void dispatch(const Event& e);
    void execute(const Action& a);
    void showScreen(const action::ShowScreen& s);
    void dumpFrame(const std::string& name);  ///< the next frame drawn, as DIR/NNNN-name.png
    void dumpPreviewFrame();
    void setLed(Led led);
    void scheduleLed();
    void updateBusy();

    // Inputs.
    void pollButton();
    void scheduleButton();
    nlohmann::json control(const std::string& cmd, const nlohmann::json& request);
    nlohmann::json statusJson();
    void reload();
    void terminate(const char* why);
    void checkDisk();
    void applyDisk();
    void runRetention();

    // Workers.
    void startCameras();
    void captureJob(std::uint64_t minFree);
    bool camerasWork(std::string& why, std::vector<std::string>* failed = nullptr);
    void recoverCameras(const std::string& why);
    void updatePreview();
    void previewJob();
    void previewLoop();
    Result<SessionInfo> storeCapture(const capture::CapturePair& pair);
    void processJob(const std::string& sessionId, std::chrono::seconds timeout,
                    const config::Config& cfg);
    /// Makes processor_ if there is none yet; the error message when the factory throws.
    std::optional<std::string> ensureProcessor(const config::Config& cfg);
    void shutdownWorkers();

    DaemonOptions options_;
    config::Config cfg_;
    std::vector<fs::path> configFiles_;
    EventLoop loop_;
    ServiceNotifier notifier_;
    SessionStore store_;
    BoothFlow flow_;
    std::unique_ptr<display::DisplayThread> display_;
    capture::CaptureSetup capture_;
    std::unique_ptr<ControlServer> control_;
    std::unique_ptr<SessionProcessor> processor_;  ///< process worker only
    Worker captureWorker_{"capture"}, processWorker_{"process"}, dumpWorker_{"dump"};
    std::atomic<bool> abort_{false};
    /// Live preview (idle/countdown): wanted is set by the loop thread from the booth state,
    /// running while a preview job is queued or runs on the capture worker.
    std::atomic<bool> previewWanted_{false}, previewRunning_{false};

    EventLoop::TimerId countdownTimer_ = 0, flowTimer_ = 0, buttonTimer_ = 0, ledTimer_ = 0;
    UniqueFd busyFd_;
    bool busyHeld_ = false;
    bool stopping_ = false;
    bool diskFull_ = false;
    bool ready_ = false;
    bool retentionPending_ = false;

    // What `status` reports (loop thread only).
    std::string status_ = "starting";
    std::string cameraProblem_;
    std::string lastReloadError_;
    std::map<std::string, std::uint64_t> screenCounts_;
    std::deque<std::string> recentScreens_;
    std::uint64_t capturesOk_ = 0, capturesFailed_ = 0, processedOk_ = 0, processedFailed_ = 0;
    std::uint64_t framesDumped_ = 0;
    std::uint64_t cameraRecoveries_ = 0;
    std::map<std::string, std::uint64_t> cameraFaults_;  ///< by error code, capture + preview
    std::uint64_t previewFrames_ = 0;
    bool previewDumped_ = false;  ///< a frame with the preview was dumped for this screen
    std::string processorState_ = "none", processorError_;  ///< none, loading, ready, unavailable
    std::chrono::steady_clock::time_point startedAt_ = std::chrono::steady_clock::now();
    std::uint64_t encodeCounter_ = 0;  ///< capture worker only
};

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

// --- flow ------------------------------------------------------------------------------------

void Daemon::dispatch(const Event& e) {
    std::visit(
        Overload{[&](const event::CameraLost& c) { cameraProblem_ = c.message; },
                 [&](const event::CameraBack&) { cameraProblem_.clear(); }, [&](const auto&) {}},
        e);
    for (const Action& a : flow_.handle(e)) execute(a);
    updateBusy();
    updatePreview();
}

void Daemon::execute(const Action& a) {
    std::visit(Overload{
                   [&](const action::ShowScreen& s) { showScreen(s); },
                   [&](const action::SetLed& l) { setLed(l.led); },
                   [&](const action::StartCountdownTimer&) {
                       loop_.cancelTimer(countdownTimer_);
                       countdownTimer_ = loop_.addTimer(
                           1s, [this] { dispatch(event::Tick{}); }, true);
                   },
                   [&](const action::StopCountdownTimer&) { loop_.cancelTimer(countdownTimer_); },
                   [&](const action::StartCapture&) {
                       const std::uint64_t minFree = cfg_.storage.retention.minFree.bytes;
                       captureWorker_.post([this, minFree] { captureJob(minFree); });
                   },
                   [&](const action::StartProcessing& p) {
                       const auto timeout = std::chrono::duration_cast<std::chrono::seconds>(
                           cfg_.batch.sessionTimeout);
                       processWorker_.post([this, id = p.sessionId, timeout, cfg = cfg_] {
                           processJob(id, timeout, cfg);
                       });
                   },
                   [&](const action::StartTimer& t) {
                       loop_.cancelTimer(flowTimer_);
                       flowTimer_ = loop_.addTimer(t.after, [this] { dispatch(event::Timeout{}); });
                   },
                   [&](const action::CancelTimer&) { loop_.cancelTimer(flowTimer_); },
                   [&](const action::Status& s) {
                       status_ = s.text;
                       notifier_.status(s.text);
                       logger().info("state: {}", s.text);
                   },
               },
               a);
}

void Daemon::showScreen(const action::ShowScreen& s) {
    const std::string name = screenName(s.screen);
    if (recentScreens_.empty() || recentScreens_.back() != name) previewDumped_ = false;
    ++screenCounts_[name];
    recentScreens_.push_back(name);
    while (recentScreens_.size() > 32) recentScreens_.pop_front();
    if (!display_) return;
    display::Screen d;
    switch (s.screen) {
        case Screen::Idle:
            d.kind = display::ScreenKind::Idle;
            break;
        case Screen::Countdown:
            d.kind = display::ScreenKind::Countdown;
            d.countdown = s.countdown;
            break;
        case Screen::Capturing:
            d.kind = display::ScreenKind::Capturing;
            break;
        case Screen::Processing:
            d.kind = display::ScreenKind::Processing;
            d.stage = s.text;
            d.progress = s.progress;
            break;
        case Screen::Result:
            d.kind = display::ScreenKind::Result;
            d.sessionId = shortId(s.sessionId);
            break;
        case Screen::Error:
            d.kind = display::ScreenKind::Error;
            d.errorCode = s.code;
            d.errorDetail = s.detail;
            break;
        case Screen::Unavailable:
            d.kind = display::ScreenKind::Error;
            d.errorCode = s.code;
            d.errorDetail = s.detail;
            break;
        case Screen::OutOfOrder:
            d.kind = display::ScreenKind::Error;
            d.errorCode = s.code;
            d.errorDetail = s.detail;
            break;
    }
    display_->showScreen(d);
    if (options_.dumpFramesDir.empty()) return;
    // Progress updates repeat the processing screen; dump only screen changes.
    if (s.screen == Screen::Processing && recentScreens_.size() >= 2 &&
        recentScreens_[recentScreens_.size() - 2] == name)
        return;
    dumpFrame(name);
}

void Daemon::dumpPreviewFrame() {
    // Once per idle/countdown screen: the first frame drawn with a camera image in it.
    if (options_.dumpFramesDir.empty() || !display_ || previewDumped_ || recentScreens_.empty())
        return;
    const std::string& screen = recentScreens_.back();
    if (screen != "idle" && screen != "countdown") return;
    previewDumped_ = true;
    dumpFrame(screen + "-preview");
}

void Daemon::dumpFrame(const std::string& name) {
    char file[80];
    std::snprintf(file, sizeof file, "%04llu-%s.png",
                  static_cast<unsigned long long>(framesDumped_++), name.c_str());
    auto frame =
        std::make_shared<std::future<Result<pipeline::core::Image8>>>(display_->captureFrame());
    const fs::path path = options_.dumpFramesDir / file;
    dumpWorker_.post([frame, path] {
        if (frame->wait_for(20s) != std::future_status::ready) {
            logger().warn("frame dump {}: no frame drawn within 20 s", path.string());
            return;
        }
        auto img = frame->get();
        if (!img) {
            logger().warn("frame dump {}: {}", path.string(), img.error().message);
            return;
        }
        // Temp + rename so a reader never sees half a PNG.
        const fs::path tmp = path.parent_path() / ("." + path.filename().string());
        if (auto r = pipeline::core::writeImage(tmp.string(), *img); r) {
            std::error_code ec;
            fs::rename(tmp, path, ec);
        }
    });
}

void Daemon::setLed(Led led) {
    if (!capture_.led) return;
    Result<void> r;
    switch (led) {
        case Led::Off:
            r = capture_.led->set(capture::LedMode::Off);
            break;
        case Led::On:
            r = capture_.led->set(capture::LedMode::On);
            break;
        case Led::Blink:
            r = capture_.led->set(capture::LedMode::Blink, 500ms, 500ms);
            break;
        case Led::FastBlink:
            r = capture_.led->set(capture::LedMode::Blink, 120ms, 120ms);
            break;
    }
    if (!r) logger().warn("status LED: {}", r.error().message);
    scheduleLed();
}

void Daemon::scheduleLed() {
    loop_.cancelTimer(ledTimer_);
    if (!capture_.led) return;
    const auto due = capture_.led->nextDeadlineUs();
    if (!due) return;
    const auto wait =
        std::chrono::microseconds(std::max<std::int64_t>(0, *due - capture::monotonicUs()));
    ledTimer_ = loop_.addTimer(wait, [this] {
        if (auto r = capture_.led->tick(capture::monotonicUs()); !r)
            logger().warn("status LED: {}", r.error().message);
        scheduleLed();
    });
}

void Daemon::updateBusy() {
    const BoothState s = flow_.state();
    const bool busy = s == BoothState::Countdown || s == BoothState::Capturing ||
                      s == BoothState::Processing || s == BoothState::Result;
    if (busy == busyHeld_ || !busyFd_.valid()) return;
    if (::flock(busyFd_.get(), busy ? LOCK_EX | LOCK_NB : LOCK_UN) == 0)
        busyHeld_ = busy;
    else if (busy)
        // A batch runner holds LOCK_SH for an instant only; the next state change retries.
        logger().debug("busy lock momentarily held by a batch runner");
}

// --- inputs ----------------------------------------------------------------------------------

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

nlohmann::json Daemon::statusJson() {
    nlohmann::json cams = nlohmann::json::object();
    const std::pair<const char*, const config::CameraConfig*> roles[] = {
        {"front", &cfg_.cameras.front},
        {"profile", &cfg_.cameras.profile},
        {"profile_alt", &cfg_.cameras.profileAlt}};
    for (const auto& [role, c] : roles) {
        if (c->backend == config::CameraBackend::None) continue;
        cams[role] = {{"backend", config::toString(c->backend)},
                      {"state", cameraProblem_.empty() ? "ok" : "unavailable"}};
    }
    nlohmann::json disk = nlohmann::json::object();
    if (auto d = diskSpace(store_.root())) {
        disk["free_bytes"] = d->freeBytes;
        disk["total_bytes"] = d->totalBytes;
    }
    disk["min_free_bytes"] = cfg_.storage.retention.minFree.bytes;
    disk["full"] = diskFull_;
    nlohmann::json screens = nlohmann::json::object();
    for (const auto& [k, v] : screenCounts_) screens[k] = v;
    nlohmann::json j = {
        {"ok", true},
        {"state", toString(flow_.state())},
        {"status", status_},
        {"ready", ready_},
        {"pid", ::getpid()},
        {"version", versionString()},
        {"pipeline_version", options_.pipelineVersion},
        {"processor", {{"state", processorState_}, {"error", processorError_}}},
        {"uptime_s",
         std::chrono::duration<double>(std::chrono::steady_clock::now() - startedAt_).count()},
        {"cameras", cams},
        {"camera_problem", cameraProblem_},
        {"camera_recoveries", cameraRecoveries_},
        {"camera_faults", cameraFaults_},
        {"preview", {{"frames", previewFrames_}, {"running", previewRunning_.load()}}},
        {"last_session", flow_.lastSession()},
        {"last_error", flow_.lastError()},
        {"press_queued", flow_.pressQueued()},
        {"busy", busyHeld_},
        {"sessions_dir", store_.root().string()},
        {"disk", disk},
        {"captures", {{"ok", capturesOk_}, {"failed", capturesFailed_}}},
        {"processing", {{"ok", processedOk_}, {"failed", processedFailed_}}},
        {"screens", screens},
        {"recent_screens", recentScreens_},
    };
    if (!lastReloadError_.empty()) j["last_reload_error"] = lastReloadError_;
    if (display_) {
        const auto st = display_->stats();
        j["display"] = {{"frames", st.framesDrawn},
                        {"screen", display::toString(st.screen)},
                        {"error_screen", st.screen == display::ScreenKind::Error
                                             ? nlohmann::json{{"code", st.errorCode},
                                                              {"what", st.errorText.what},
                                                              {"todo", st.errorText.todo}}
                                             : nlohmann::json()},
                        {"has_model", st.hasModel},
                        {"last_error", st.lastError}};
    }
    return j;
}

nlohmann::json Daemon::control(const std::string& cmd, const nlohmann::json&) {
    auto error = [](Errc code, const std::string& message) {
        return nlohmann::json{{"ok", false}, {"error", {{"code", code}, {"message", message}}}};
    };
    if (cmd == "status") return statusJson();
    if (cmd == "trigger") {
        if (stopping_) return error(Errc::Stopping, "the booth daemon is stopping");
        const BoothState before = flow_.state();
        const bool queuedBefore = flow_.pressQueued();
        logger().info("trigger from the control socket");
        dispatch(event::Press{});
        const bool accepted = flow_.state() != before || flow_.pressQueued() != queuedBefore;
        return {{"ok", true},
                {"accepted", accepted},
                {"state", toString(flow_.state())},
                {"queued", flow_.pressQueued()}};
    }
    if (cmd == "press") {
        // Sim GPIO only: a real button press through the debouncer (tests, rehearsals).
        if (!capture_.sim) return error(Errc::NotSim, "press needs gpio.backend = \"sim\"");
        capture_.sim->press();
        loop_.addTimer(80ms, [this] { capture_.sim->release(); });
        return {{"ok", true}};
    }
    if (cmd == "reload") {
        reload();
        if (!lastReloadError_.empty()) return error(Errc::BadConfig, lastReloadError_);
        return {{"ok", true}};
    }
    return error(Errc::UnknownCommand, "unknown command '" + cmd.substr(0, 64) +
                                           "' (status, trigger, reload" +
                                           (capture_.sim ? ", press" : "") + ")");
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

// --- capture worker --------------------------------------------------------------------------

void Daemon::startCameras() {
    captureWorker_.post([this] {
        std::string why;
        const bool ok = camerasWork(why);
        loop_.post([this, ok, why] {
            if (!ok) dispatch(event::CameraLost{why});
            dispatch(event::Ready{});
            checkDisk();
            ready_ = true;
            notifier_.ready();
            logger().info("ready{}", ok ? "" : " (degraded: " + why + ")");
        });
        if (!ok) recoverCameras(why);
    });
}

bool Daemon::camerasWork(std::string& why, std::vector<std::string>* failed) {
    capture::CaptureRig& rig = *capture_.rig;
    if (auto r = rig.start(); !r) {
        // start() stops every camera when one fails; the message names the camera, not its role
        // in a form worth parsing: treat them all as failed.
        why = errcName(r.error().code) + ": " + r.error().message;
        if (failed)
            for (const char* role : {"front", "profile", "profile_alt"})
                if (rig.camera(role)) failed->push_back(role);
        return false;
    }
    bool ok = true;
    for (const char* role : {"front", "profile", "profile_alt"}) {
        capture::Camera* cam = rig.camera(role);
        if (!cam) continue;
        auto f = cam->grab(rig.options().frameTimeout, capture::GrabMode::Newest);
        if (!f) {
            if (ok)
                why = std::string(role) + " camera: " + errcName(f.error().code) + ": " +
                      f.error().message;
            ok = false;
            if (!failed) return false;
            failed->push_back(role);  // probe the others too: only failed cameras are reopened
        }
    }
    return ok;
}

void Daemon::recoverCameras(const std::string& firstWhy) {
    // ustreamer's habit: close, wait, reopen; say why meanwhile; log a repeated failure once.
    // Only the cameras that fail a probe are closed: the others keep streaming (and keep their
    // settled exposure), and one camera's fault never resets another's state.
    loop_.post([this, firstWhy] {
        if (firstWhy != cameraProblem_) dispatch(event::CameraLost{firstWhy});
    });
    auto backoff = 250ms;
    std::string why = firstWhy, lastLogged;
    std::vector<std::string> failing;
    camerasWork(why, &failing);
    for (;;) {
        if (why != lastLogged) {
            logger().warn("cameras unavailable ({}); reopening with backoff", why);
            lastLogged = why;
        }
        capture_.rig->stop();
        if (failing.empty())
            failing = {"front", "profile", "profile_alt"};  // probe passed: reset all
        for (const auto& role : failing)
            if (capture::Camera* cam = capture_.rig->camera(role)) cam->close();
        if (!captureWorker_.sleepFor(backoff)) return;
        failing.clear();
        if (camerasWork(why, &failing)) {
            logger().info("cameras are back");
            loop_.post([this] {
                ++cameraRecoveries_;
                dispatch(event::CameraBack{});
            });
            return;
        }
        loop_.post([this, why] {
            if (why != cameraProblem_) dispatch(event::CameraLost{why});
        });
        backoff = std::min<std::chrono::milliseconds>(backoff * 2, 5s);
    }
}

// --- live preview (capture worker) ----------------------------------------------------------

namespace {

constexpr int kPreviewFps = 12;        ///< the idle screen's mirror; the display coalesces frames
constexpr int kPreviewMaxWidth = 640;  ///< box-downscaled to at most this width before upload

/// Box filter by an integer factor (frame → preview texture; sRGB averaged as stored, which is
/// fine for a mirror image).
pipeline::core::Image8 downscale(const pipeline::core::Image8& in, int factor) {
    if (factor <= 1) return in;
    const int w = in.width / factor, h = in.height / factor, ch = in.channels;
    pipeline::core::Image8 out(w, h, ch);
    const int n = factor * factor;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < ch; ++c) {
                int sum = 0;
                for (int dy = 0; dy < factor; ++dy)
                    for (int dx = 0; dx < factor; ++dx)
                        sum += in.at(x * factor + dx, y * factor + dy, c);
                out.at(x, y, c) = static_cast<std::uint8_t>((sum + n / 2) / n);
            }
    return out;
}

}  // namespace

void Daemon::updatePreview() {
    const BoothState s = flow_.state();
    const bool want = display_ && capture_.rig && capture_.rig->camera("front") && !stopping_ &&
                      (s == BoothState::Idle || s == BoothState::Countdown);
    previewWanted_ = want;
    if (want && !previewRunning_.exchange(true)) captureWorker_.post([this] { previewJob(); });
}

void Daemon::previewJob() {
    for (;;) {
        previewLoop();
        previewRunning_ = false;
        // Wanted again between the loop's last check and the flag: resume (the loop thread saw
        // running = true and posted nothing). A queued job goes first; it ends in a state
        // change, whose updatePreview() posts a new preview job if still wanted.
        if (!previewWanted_ || captureWorker_.hasQueued() || previewRunning_.exchange(true)) return;
    }
}

void Daemon::previewLoop() {
    capture::CaptureRig& rig = *capture_.rig;
    capture::Camera* cam = rig.camera("front");
    const auto interval = std::chrono::milliseconds(1000 / kPreviewFps);
    while (previewWanted_ && !captureWorker_.hasQueued()) {
        const auto t0 = std::chrono::steady_clock::now();
        std::optional<Error> err;
        std::optional<capture::Frame> frame;
        if (auto r = rig.start(); !r)
            err = r.error();
        else if (auto g = cam->grab(rig.options().frameTimeout, capture::GrabMode::Newest); !g)
            err = g.error();
        else
            frame.emplace(std::move(*g));
        if (err) {
            // A visitor pressed meanwhile: the capture reports (and recovers) a real fault.
            if (!previewWanted_) return;
            logger().warn("preview: front camera: {}: {}", errcName(err->code), err->message);
            if (!isCameraError(err->code)) return;
            loop_.post([this, code = err->code] { ++cameraFaults_[errcName(code)]; });
            recoverCameras("front camera: " + errcName(err->code) + ": " + err->message);
            return;
        }
        auto rgb = capture::frameToRgb(*frame);
        if (rgb) {
            const int factor = (rgb->width + kPreviewMaxWidth - 1) / kPreviewMaxWidth;
            display_->previewFrame(downscale(*rgb, factor));
            loop_.post([this] {
                ++previewFrames_;
                dumpPreviewFrame();
            });
        }
        const auto left = interval - std::chrono::duration_cast<std::chrono::milliseconds>(
                                         std::chrono::steady_clock::now() - t0);
        if (left.count() > 0 && !captureWorker_.sleepUnlessQueued(left)) return;
    }
}

void Daemon::captureJob(std::uint64_t minFree) {
    if (auto d = diskSpace(store_.root()); d && d->freeBytes < minFree) {
        const std::string msg = "storage full: " + std::to_string(d->freeBytes >> 20) +
                                " MiB free, below storage.retention.min_free";
        loop_.post([this, msg] {
            ++capturesFailed_;
            diskFull_ = true;
            dispatch(event::CaptureFailed{Errc::DiskFull, msg});
        });
        return;
    }
    const auto t0 = std::chrono::steady_clock::now();
    auto pair = capture_.rig->capture();
    if (!pair) {
        const Error e = pair.error();
        logger().warn("capture failed: {}: {}", errcName(e.code), e.message);
        loop_.post([this, e] {
            ++capturesFailed_;
            if (isCameraError(e.code)) ++cameraFaults_[errcName(e.code)];
            dispatch(event::CaptureFailed{e.code, e.message});
        });
        if (isCameraError(e.code)) recoverCameras(errcName(e.code) + ": " + e.message);
        return;
    }
    auto session = storeCapture(*pair);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!session) {
        const Error e = session.error();
        logger().error("storing the capture failed: {}: {}", errcName(e.code), e.message);
        loop_.post([this, e] {
            ++capturesFailed_;
            if (e.code == Errc::DiskFull) diskFull_ = true;
            dispatch(event::CaptureFailed{e.code, e.message});
        });
        return;
    }
    logger().info("captured session {} in {:.2f} s ({} flash attempt{})", session->id, seconds,
                  pair->attempts, pair->attempts == 1 ? "" : "s");
    loop_.post([this, id = session->id] {
        ++capturesOk_;
        dispatch(event::CaptureDone{id});
    });
}

Result<SessionInfo> Daemon::storeCapture(const capture::CapturePair& pair) {
    // writeCapture encodes the images and the capture.json metadata; SessionStore::create then
    // makes them durable under the session's final name. The scratch directory lives on the
    // same file system, hidden inside .incoming (removed by the store's crash recovery).
    const fs::path scratch =
        store_.root() / ".incoming" /
        (".encode-" + std::to_string(::getpid()) + "-" + std::to_string(encodeCounter_++));
    std::error_code ec;
    fs::remove_all(scratch, ec);
    struct Cleanup {
        fs::path p;
        ~Cleanup() {
            std::error_code e;
            fs::remove_all(p, e);
        }
    } cleanup{scratch};
    if (auto r = capture::writeCapture(scratch.string(), pair); !r) {
        const auto d = diskSpace(store_.root());
        const bool full = d && d->freeBytes < (1u << 20) * 16;
        return makeError(full ? Errc::DiskFull : Errc::WriteFailed, r.error().message);
    }
    std::ifstream in(scratch / "capture.json");
    auto meta = nlohmann::json::parse(in, nullptr, false);
    if (meta.is_discarded() || !meta.is_object())
        return makeError(Errc::WriteFailed, "capture.json written by the rig is unreadable");
    std::vector<RawFile> files;
    for (const auto& e : fs::directory_iterator(scratch, ec)) {
        const std::string name = e.path().filename().string();
        if (name == "capture.json" || name.empty() || name[0] == '.') continue;
        auto bytes = readBytes(e.path());
        if (!bytes) return bytes.error();
        files.push_back({name, std::move(*bytes)});
    }
    std::sort(files.begin(), files.end(),
              [](const RawFile& a, const RawFile& b) { return a.name < b.name; });
    // "images" (docs/report.md "Session input"): which stored file is which view.
    nlohmann::json images = nlohmann::json::object();
    if (meta.contains("views") && meta["views"].is_object())
        for (const auto& [role, v] : meta["views"].items()) {
            if (v.contains("image")) images[role] = v["image"];
            if (v.contains("ambient")) images[role + "_ambient"] = v["ambient"];
        }
    meta["images"] = images;
    meta["booth"] = {{"daemon_version", versionString()}, {"config_hash", configHash(cfg_)}};
    return store_.create(files, std::move(meta));
}

// --- process worker --------------------------------------------------------------------------

std::optional<std::string> Daemon::ensureProcessor(const config::Config& cfg) {
    if (processor_ || !options_.processor) return std::nullopt;
    try {
        processor_ = options_.processor(cfg);
    } catch (const std::exception& e) {
        loop_.post([this, why = std::string(e.what())] {
            processorState_ = "unavailable";
            processorError_ = why;
        });
        return std::string(e.what());
    }
    loop_.post([this] {
        processorState_ = "ready";
        processorError_.clear();
    });
    return std::nullopt;
}

void Daemon::processJob(const std::string& sessionId, std::chrono::seconds timeout,
                        const config::Config& cfg) {
    auto fail = [this](Errc code, std::string message) {
        logger().warn("processing failed: {}: {}", errcName(code), message);
        loop_.post([this, code, message] {
            ++processedFailed_;
            dispatch(event::ProcessingFailed{code, message});
        });
    };
    if (auto why = ensureProcessor(cfg)) return fail(Errc::PipelineUnavailable, *why);
    if (!processor_)
        return fail(Errc::NoPipeline, "this headboothd has no pipeline; session " + sessionId +
                                          " is stored for headbooth batch");
    auto session = store_.open(sessionId);
    if (!session) return fail(session.error().code, session.error().message);
    std::optional<SessionLock> lock;
    for (int i = 0; i < 20 && !(lock = SessionLock::tryAcquire(session->path)); ++i)
        std::this_thread::sleep_for(100ms);
    if (!lock) return fail(Errc::Locked, "session " + sessionId + " is locked by another runner");
    auto staging = store_.beginOutput(*session);
    if (!staging) return fail(staging.error().code, staging.error().message);

    CancelToken token;
    token.deadline = std::chrono::steady_clock::now() + timeout;
    token.abort = &abort_;
    token.progress = [this](const std::string& stage, double fraction) {
        loop_.post([this, stage, fraction] { dispatch(event::Progress{stage, fraction}); });
    };
    const auto t0 = std::chrono::steady_clock::now();
    Result<void> r;
    try {
        r = processor_->process(*session, *staging, token);
    } catch (const std::exception& e) {
        r = makeError(Errc::Internal, std::string("processor threw: ") + e.what());
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (abort_) {
        // Stopping: leave the session "captured"; batch processes it later.
        store_.abandonOutput(*staging);
        logger().info("processing of {} abandoned (stopping)", sessionId);
        return;
    }
    std::error_code ec;
    if (fs::exists(*staging / "report.json", ec)) {
        // Failed reports are published too: they say why, and batch retries failed sessions.
        if (auto p = store_.publishOutput(*session, *staging); !p) {
            store_.abandonOutput(*staging);
            return fail(p.error().code, p.error().message);
        }
    } else {
        store_.abandonOutput(*staging);
        if (r) return fail(Errc::BadOutput, "the processor wrote no report.json");
    }
    if (!r) return fail(r.error().code, r.error().message);
    logger().info("processed session {} in {:.2f} s", sessionId, seconds);

    std::shared_ptr<const pipeline::core::HeadModel> model;
    const fs::path glb = session->path / "output" / "head.glb";
    if (display_ && fs::exists(glb, ec)) {
        auto m = pipeline::exporter::readGlb(glb.string());
        if (m)
            model = std::make_shared<const pipeline::core::HeadModel>(std::move(*m));
        else
            logger().warn("result model {}: {}", glb.string(), m.error().message);
    }
    loop_.post([this, sessionId, model] {
        if (model && display_) display_->showModel(model);
        ++processedOk_;
        dispatch(event::ProcessingDone{sessionId});
    });
}

void Daemon::shutdownWorkers() {
    // The capture worker finishes (and stores) a capture in hand; the process worker sees
    // abort_ and abandons its staging directory.
    abort_ = true;
    captureWorker_.stop();
    processWorker_.stop();
    dumpWorker_.stop();
    processor_.reset();
}

// ---------------------------------------------------------------------------------------------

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
