#include "headbooth/booth/state_machine.h"

#include <algorithm>
#include <map>

#include "headbooth/visitor_text.h"

namespace headbooth::booth {

namespace {
constexpr std::chrono::seconds kQueuedResult{5};

template <class... Ts>
struct Overload : Ts... {
    using Ts::operator()...;
};
template <class... Ts>
Overload(Ts...) -> Overload<Ts...>;

action::ShowScreen show(Screen screen, int countdown = 0, double progress = 0,
                        std::string text = {}, std::string sessionId = {}) {
    action::ShowScreen s;
    s.screen = screen;
    s.countdown = countdown;
    s.progress = progress;
    s.text = std::move(text);
    s.sessionId = std::move(sessionId);
    return s;
}

action::ShowScreen showReason(Screen screen, Errc code, std::string detail) {
    action::ShowScreen s = show(screen, 0, 0.0, visitorSentence(code));
    s.code = code;
    s.detail = std::move(detail);
    return s;
}

void append(std::vector<Action>& a, std::vector<Action> b) {
    a.insert(a.end(), b.begin(), b.end());
}
}  // namespace

const char* toString(BoothState s) {
    switch (s) {
        case BoothState::Starting:
            return "starting";
        case BoothState::Idle:
            return "idle";
        case BoothState::Countdown:
            return "countdown";
        case BoothState::Capturing:
            return "capturing";
        case BoothState::Processing:
            return "processing";
        case BoothState::Result:
            return "result";
        case BoothState::Error:
            return "error";
        case BoothState::Unavailable:
            return "unavailable";
        case BoothState::OutOfOrder:
            return "out-of-order";
    }
    return "?";
}

std::vector<Action> BoothFlow::enter(BoothState s, std::string detail, Errc code) {
    state_ = s;
    std::vector<Action> a;
    switch (s) {
        case BoothState::Idle:
            a.push_back(show(Screen::Idle));
            a.push_back(action::SetLed{Led::On});
            a.push_back(action::Status{"idle"});
            break;
        case BoothState::Countdown:
            a.push_back(show(Screen::Countdown, remaining_));
            a.push_back(action::SetLed{Led::Blink});
            a.push_back(action::Status{"countdown"});
            break;
        case BoothState::Capturing:
            a.push_back(show(Screen::Capturing));
            a.push_back(action::SetLed{Led::Off});
            a.push_back(action::Status{"capturing"});
            a.push_back(action::StartCapture{});
            break;
        case BoothState::Processing:
            a.push_back(show(Screen::Processing, 0, 0.0, {}, lastSession_));
            a.push_back(action::SetLed{Led::FastBlink});
            a.push_back(action::Status{"processing " + lastSession_});
            a.push_back(action::StartProcessing{lastSession_});
            break;
        case BoothState::Result:
            a.push_back(show(Screen::Result, 0, 1.0, {}, lastSession_));
            a.push_back(action::SetLed{Led::On});
            a.push_back(action::Status{"result " + lastSession_});
            a.push_back(action::StartTimer{settings_.resultDuration});
            break;
        case BoothState::Error:
            a.push_back(showReason(Screen::Error, code, std::move(detail)));
            a.push_back(action::SetLed{Led::Blink});
            a.push_back(action::Status{"error: " + lastError_});
            a.push_back(action::StartTimer{settings_.errorDuration});
            break;
        case BoothState::Unavailable:
            a.push_back(action::SetLed{Led::Off});
            a.push_back(action::Status{"unavailable: " + detail});
            a.insert(a.begin(), showReason(Screen::Unavailable, Errc::Unavailable, detail));
            break;
        case BoothState::OutOfOrder:
            a.push_back(action::SetLed{Led::Off});
            a.push_back(action::Status{"out of order: " + detail});
            a.insert(a.begin(), showReason(Screen::OutOfOrder, Errc::OutOfOrder, detail));
            break;
        case BoothState::Starting:
            break;
    }
    return a;
}

std::vector<Action> BoothFlow::enterIdle() {
    if (diskFull_) return enter(BoothState::OutOfOrder, "storage full");
    if (cameraLost_) return enter(BoothState::Unavailable, unavailableReason_);
    return enter(BoothState::Idle);
}

std::vector<Action> BoothFlow::startCountdown() {
    queued_ = false;
    remaining_ = settings_.countdownSeconds;
    if (remaining_ <= 0) return enter(BoothState::Capturing);
    auto a = enter(BoothState::Countdown);
    a.insert(a.begin(), action::StartCountdownTimer{});
    return a;
}

std::vector<Action> BoothFlow::handle(const Event& e) {
    return std::visit(
        Overload{
            [&](const event::Ready&) -> std::vector<Action> {
                if (state_ != BoothState::Starting) return {};
                return enterIdle();
            },
            [&](const event::Press&) -> std::vector<Action> {
                switch (state_) {
                    case BoothState::Idle:
                    case BoothState::Error: {
                        // An error screen kept up while a camera is reopened takes no press.
                        if (cameraLost_) return {};
                        std::vector<Action> a{action::CancelTimer{}};
                        append(a, startCountdown());
                        return a;
                    }
                    case BoothState::Result: {
                        std::vector<Action> a{action::CancelTimer{}};
                        append(a, startCountdown());
                        return a;
                    }
                    case BoothState::Processing:
                        if (settings_.pressDuringProcessing == PressPolicy::Queue) queued_ = true;
                        return {};
                    default:
                        return {};  // countdown/capture in progress, or the booth is unavailable
                }
            },
            [&](const event::Tick&) -> std::vector<Action> {
                if (state_ != BoothState::Countdown) return {};
                if (--remaining_ > 0) return {show(Screen::Countdown, remaining_)};
                std::vector<Action> a{action::StopCountdownTimer{}};
                append(a, enter(BoothState::Capturing));
                return a;
            },
            [&](const event::CaptureDone& c) -> std::vector<Action> {
                if (state_ != BoothState::Capturing) return {};
                lastSession_ = c.sessionId;
                return enter(BoothState::Processing);
            },
            [&](const event::CaptureFailed& f) -> std::vector<Action> {
                if (state_ != BoothState::Capturing) return {};
                lastError_ = errcName(f.code) + ": " + f.message;
                if (f.code == Errc::DiskFull) {
                    diskFull_ = true;
                    return enter(BoothState::OutOfOrder, f.message);
                }
                return enter(BoothState::Error, f.message, f.code);
            },
            [&](const event::Progress& p) -> std::vector<Action> {
                if (state_ != BoothState::Processing) return {};
                return {show(Screen::Processing, 0, p.fraction, p.stage, lastSession_)};
            },
            [&](const event::ProcessingDone& d) -> std::vector<Action> {
                if (state_ != BoothState::Processing) return {};
                lastSession_ = d.sessionId;
                // A warning that spoils the head (closed eyes, a turned face) asks the visitor
                // for new photos; the head built from these stays stored.
                for (Errc w : d.warnings)
                    if (warningUse(w) == WarningUse::Retake) {
                        lastError_ = errcName(w) + ": session " + d.sessionId +
                                     " was built; the visitor is asked for a retake";
                        queued_ = false;
                        return enter(BoothState::Error, "warning " + errcName(w), w);
                    }
                auto a = enter(BoothState::Result);
                for (Errc w : d.warnings)
                    if (warningUse(w) == WarningUse::Note) {
                        for (Action& x : a)
                            if (auto* s = std::get_if<action::ShowScreen>(&x))
                                s->note = visitorSentence(w);
                        break;
                    }
                if (queued_) {
                    // The next visitor is waiting: show this head briefly, then count down.
                    a.push_back(action::CancelTimer{});
                    a.push_back(
                        action::StartTimer{std::min(settings_.resultDuration, kQueuedResult)});
                }
                return a;
            },
            [&](const event::ProcessingFailed& f) -> std::vector<Action> {
                if (state_ != BoothState::Processing) return {};
                lastError_ = errcName(f.code) + ": " + f.message;
                queued_ = false;
                return enter(BoothState::Error, f.message, f.code);
            },
            [&](const event::Timeout&) -> std::vector<Action> {
                if (state_ == BoothState::Result && queued_) return startCountdown();
                if (state_ == BoothState::Result || state_ == BoothState::Error) return enterIdle();
                return {};
            },
            [&](const event::CameraLost& c) -> std::vector<Action> {
                cameraLost_ = true;
                unavailableReason_ = c.message;
                // Finish what is in hand; an error screen stays up for its time so the visitor
                // reads why the capture failed, then enterIdle() shows "unavailable".
                if (state_ == BoothState::Processing || state_ == BoothState::Result ||
                    state_ == BoothState::Starting || state_ == BoothState::OutOfOrder ||
                    state_ == BoothState::Error)
                    return {action::Status{"camera problem: " + c.message}};
                std::vector<Action> a{action::StopCountdownTimer{}, action::CancelTimer{}};
                append(a, enter(BoothState::Unavailable, c.message));
                return a;
            },
            [&](const event::CameraBack&) -> std::vector<Action> {
                cameraLost_ = false;
                if (state_ == BoothState::Unavailable)
                    return diskFull_ ? enter(BoothState::OutOfOrder, "storage full")
                                     : enter(BoothState::Idle);
                return {};
            },
            [&](const event::DiskFull& d) -> std::vector<Action> {
                diskFull_ = true;
                if (state_ == BoothState::Processing || state_ == BoothState::Starting) return {};
                std::vector<Action> a{action::StopCountdownTimer{}, action::CancelTimer{}};
                append(a, enter(BoothState::OutOfOrder, d.message));
                return a;
            },
            [&](const event::DiskOk&) -> std::vector<Action> {
                diskFull_ = false;
                if (state_ == BoothState::OutOfOrder)
                    return cameraLost_ ? enter(BoothState::Unavailable, unavailableReason_)
                                       : enter(BoothState::Idle);
                return {};
            },
        },
        e);
}

}  // namespace headbooth::booth
