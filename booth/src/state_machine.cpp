#include "headbooth/booth/state_machine.h"

#include <algorithm>
#include <map>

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

std::string visitorMessage(const std::string& code, const std::string& fallback) {
    static const std::map<std::string, std::string> messages = {
        {"NoFace", "We couldn't see your face. Please look at the front camera and press again."},
        {"TwoFaces", "We saw more than one face. Please step in alone and press again."},
        {"FaceCut",
         "Your face was partly outside the picture. Please stand in the middle and press again."},
        {"NoProfile",
         "The side camera couldn't see your profile. Please stand on the marks and press again."},
        {"WrongProfileSide",
         "The side camera is set up the wrong way round. Please ask staff for help."},
        {"NoFlash", "The flash didn't reach the cameras. Please press again."},
        {"Timeout", "A camera didn't answer in time. Please press again."},
        {"Disconnected", "A camera was disconnected. Please ask staff for help."},
        {"FitFailed", "We couldn't build your head from these photos. Please press again."},
        {"DiskFull", "This booth is out of order (storage full). Please ask staff for help."},
    };
    auto it = messages.find(code);
    if (it != messages.end()) return it->second;
    return fallback.empty() ? "Something went wrong. Please press the button to try again."
                            : fallback;
}

std::vector<Action> BoothFlow::enter(BoothState s, std::string text) {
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
            a.push_back(show(Screen::Error, 0, 0.0, text));
            a.push_back(action::SetLed{Led::Blink});
            a.push_back(action::Status{"error: " + lastError_});
            a.push_back(action::StartTimer{settings_.errorDuration});
            break;
        case BoothState::Unavailable:
            a.push_back(show(Screen::Unavailable, 0, 0.0, text));
            a.push_back(action::SetLed{Led::Off});
            a.push_back(action::Status{"unavailable: " + text});
            break;
        case BoothState::OutOfOrder:
            a.push_back(show(Screen::OutOfOrder, 0, 0.0, text));
            a.push_back(action::SetLed{Led::Off});
            a.push_back(action::Status{"out of order: " + text});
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
                lastError_ = f.code + ": " + f.message;
                if (f.code == "DiskFull") {
                    diskFull_ = true;
                    return enter(BoothState::OutOfOrder, f.message);
                }
                return enter(BoothState::Error, visitorMessage(f.code, {}));
            },
            [&](const event::Progress& p) -> std::vector<Action> {
                if (state_ != BoothState::Processing) return {};
                return {show(Screen::Processing, 0, p.fraction, p.stage, lastSession_)};
            },
            [&](const event::ProcessingDone& d) -> std::vector<Action> {
                if (state_ != BoothState::Processing) return {};
                lastSession_ = d.sessionId;
                auto a = enter(BoothState::Result);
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
                lastError_ = f.code + ": " + f.message;
                queued_ = false;
                return enter(BoothState::Error, visitorMessage(f.code, {}));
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
