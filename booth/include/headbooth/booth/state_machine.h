#pragma once
// The booth's visitor flow as a pure state machine (docs/architecture.md §8): events in, actions
// out, no I/O — the daemon executes the actions (screens, LED, capture, processing) and feeds
// results back as events. Every error path leads to an error screen and back to idle.
//
//   idle ──press──▶ countdown ──(N ticks)──▶ capturing ──ok──▶ processing ──ok──▶ result ──▶ idle
//     ▲                                          │fail              │fail            │timeout/press
//     └──────────────── error (timeout) ◀────────┴──────────────────┘                │
//   any ──camera lost──▶ unavailable ──camera back──▶ idle;  any ──disk full──▶ out of order

#include <chrono>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "headbooth/errc.h"

namespace headbooth::booth {

enum class BoothState {
    Starting,
    Idle,
    Countdown,
    Capturing,
    Processing,
    Result,
    Error,
    Unavailable,
    OutOfOrder
};
const char* toString(BoothState s);

enum class PressPolicy { Queue, Refuse };  ///< a press while processing

struct FlowSettings {
    int countdownSeconds = 3;
    std::chrono::seconds resultDuration{20};
    std::chrono::seconds errorDuration{8};
    PressPolicy pressDuringProcessing = PressPolicy::Queue;
};

namespace event {
struct Ready {};  ///< cameras and display are up
struct Press {};  ///< button or control-socket trigger
struct Tick {};   ///< one countdown second elapsed
struct CaptureDone {
    std::string sessionId;
};
struct CaptureFailed {
    Errc code = Errc::Internal;
    std::string message;
};
struct Progress {
    std::string stage;
    double fraction = 0;
};
struct ProcessingDone {
    std::string sessionId;
    std::vector<Errc> warnings;  ///< detection warnings of the run (report.json "warnings")
};
struct ProcessingFailed {
    Errc code = Errc::Internal;
    std::string message;
};
struct Timeout {};  ///< the result / error screen timer expired
struct CameraLost {
    std::string message;
};
struct CameraBack {};
struct DiskFull {
    std::string message;
};
struct DiskOk {};
}  // namespace event
using Event =
    std::variant<event::Ready, event::Press, event::Tick, event::CaptureDone, event::CaptureFailed,
                 event::Progress, event::ProcessingDone, event::ProcessingFailed, event::Timeout,
                 event::CameraLost, event::CameraBack, event::DiskFull, event::DiskOk>;

enum class Screen {
    Idle,
    Countdown,
    Capturing,
    Processing,
    Result,
    Error,
    Unavailable,
    OutOfOrder
};
enum class Led { Off, On, Blink, FastBlink };

namespace action {
struct ShowScreen {
    Screen screen;
    int countdown = 0;
    double progress = 0;
    std::string text;  ///< Processing: the stage; Error, Unavailable, OutOfOrder: visitorSentence
    std::string sessionId;
    Errc code = Errc::Internal;  ///< Error, Unavailable, OutOfOrder: what the visitor is told
    std::string detail;          ///< Error, Unavailable, OutOfOrder: for the operator
    std::string note;            ///< Result: a warning's visitor sentence (WarningUse::Note)
};
struct SetLed {
    Led led;
};
struct StartCountdownTimer {};  ///< deliver Tick every second until told otherwise
struct StopCountdownTimer {};
struct StartCapture {};
struct StartProcessing {
    std::string sessionId;
};
struct StartTimer {
    std::chrono::seconds after;
};  ///< deliver Timeout once
struct CancelTimer {};
struct Status {
    std::string text;
};  ///< systemd STATUS= and `headbooth status`
}  // namespace action
using Action =
    std::variant<action::ShowScreen, action::SetLed, action::StartCountdownTimer,
                 action::StopCountdownTimer, action::StartCapture, action::StartProcessing,
                 action::StartTimer, action::CancelTimer, action::Status>;

class BoothFlow {
  public:
    explicit BoothFlow(FlowSettings settings) : settings_(settings) {}
    std::vector<Action> handle(const Event& e);
    BoothState state() const { return state_; }
    const std::string& lastSession() const { return lastSession_; }
    const std::string& lastError() const { return lastError_; }
    bool pressQueued() const { return queued_; }
    void setSettings(const FlowSettings& s) { settings_ = s; }

  private:
    std::vector<Action> enter(BoothState s, std::string detail = {}, Errc code = Errc::Internal);
    std::vector<Action> startCountdown();
    std::vector<Action> enterIdle();  ///< idle, or unavailable / out of order while blocked

    FlowSettings settings_;
    BoothState state_ = BoothState::Starting;
    int remaining_ = 0;
    bool queued_ = false;
    bool cameraLost_ = false;
    bool diskFull_ = false;
    std::string lastSession_;
    std::string lastError_;
    std::string unavailableReason_;
};

}  // namespace headbooth::booth
