#include "daemon_impl.h"

#include <sys/file.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <future>

#include "headbooth/capture/clock.h"

namespace headbooth::booth::detail {

using namespace std::chrono_literals;

namespace {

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

std::string shortId(const std::string& sessionId) {
    const auto dash = sessionId.rfind('-');
    std::string s = dash == std::string::npos ? sessionId : sessionId.substr(dash + 1);
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::toupper(c); });
    return s;
}

}  // namespace

void Daemon::dispatch(const Event& e) {
    std::visit(
        Overload{[&](const event::CaptureFailed& f) {
                     lastErrorCode_ = f.code;
                     lastErrorDetail_ = f.message;
                 },
                 [&](const event::ProcessingFailed& f) {
                     lastErrorCode_ = f.code;
                     lastErrorDetail_ = f.message;
                 },
                 [&](const event::CameraLost& c) { cameraProblem_ = c.message; },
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
            d.errorCode = lastErrorCode_;
            d.errorDetail = lastErrorDetail_;
            break;
        case Screen::Unavailable:
            d.kind = display::ScreenKind::Error;
            d.errorCode = "Unavailable";
            d.errorDetail = s.text;
            break;
        case Screen::OutOfOrder:
            d.kind = display::ScreenKind::Error;
            d.errorCode = "OutOfOrder";
            d.errorDetail = s.text;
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

}  // namespace headbooth::booth::detail
