#include <gtest/gtest.h>

#include "headbooth/booth/state_machine.h"
#include "headbooth/visitor_text.h"

using namespace headbooth::booth;
using headbooth::Errc;

namespace {

template <class T>
bool has(const std::vector<Action>& actions) {
    for (const auto& a : actions)
        if (std::holds_alternative<T>(a)) return true;
    return false;
}

const action::ShowScreen* screenOf(const std::vector<Action>& actions) {
    const action::ShowScreen* last = nullptr;
    for (const auto& a : actions)
        if (auto* s = std::get_if<action::ShowScreen>(&a)) last = s;
    return last;
}

BoothFlow readyFlow(FlowSettings s = {}) {
    BoothFlow f(s);
    f.handle(event::Ready{});
    return f;
}

}  // namespace

TEST(BoothFlow, HappyPathVisitsEveryScreen) {
    BoothFlow f = readyFlow();
    EXPECT_EQ(f.state(), BoothState::Idle);
    auto a = f.handle(event::Press{});
    EXPECT_EQ(f.state(), BoothState::Countdown);
    EXPECT_EQ(screenOf(a)->countdown, 3);
    EXPECT_TRUE(has<action::StartCountdownTimer>(a));
    EXPECT_EQ(screenOf(f.handle(event::Tick{}))->countdown, 2);
    EXPECT_EQ(screenOf(f.handle(event::Tick{}))->countdown, 1);
    a = f.handle(event::Tick{});
    EXPECT_EQ(f.state(), BoothState::Capturing);
    EXPECT_TRUE(has<action::StartCapture>(a));
    EXPECT_TRUE(has<action::StopCountdownTimer>(a));
    a = f.handle(event::CaptureDone{"2026-12-12/101500-abcdef"});
    EXPECT_EQ(f.state(), BoothState::Processing);
    ASSERT_TRUE(has<action::StartProcessing>(a));
    EXPECT_EQ(screenOf(f.handle(event::Progress{"texture", 0.6}))->progress, 0.6);
    a = f.handle(event::ProcessingDone{"2026-12-12/101500-abcdef", {}});
    EXPECT_EQ(f.state(), BoothState::Result);
    EXPECT_EQ(screenOf(a)->sessionId, "2026-12-12/101500-abcdef");
    EXPECT_TRUE(has<action::StartTimer>(a));
    f.handle(event::Timeout{});
    EXPECT_EQ(f.state(), BoothState::Idle);
}

TEST(BoothFlow, ErrorsShowAnActionableScreenAndReturnToIdle) {
    BoothFlow f = readyFlow(FlowSettings{0});
    f.handle(event::Press{});
    EXPECT_EQ(f.state(), BoothState::Capturing);  // countdown 0 goes straight to capture
    f.handle(event::CaptureDone{"s"});
    auto a = f.handle(event::ProcessingFailed{Errc::NoFace, "no face in front.jpg"});
    EXPECT_EQ(f.state(), BoothState::Error);
    EXPECT_NE(screenOf(a)->text.find("couldn't see your face"), std::string::npos);
    f.handle(event::Timeout{});
    EXPECT_EQ(f.state(), BoothState::Idle);
    // A press on the error screen retries at once.
    f.handle(event::Press{});
    f.handle(event::CaptureFailed{Errc::NoFlash, "front camera missed the flash"});
    EXPECT_EQ(f.state(), BoothState::Error);
    f.handle(event::Press{});
    EXPECT_EQ(f.state(), BoothState::Capturing);
}

TEST(BoothFlow, EachRefusalShowsItsOwnVisitorText) {
    for (Errc code : {Errc::AmbiguousFace, Errc::NoHead, Errc::FaceCut, Errc::WrongProfileSide}) {
        SCOPED_TRACE(headbooth::errcName(code));
        BoothFlow f = readyFlow(FlowSettings{0});
        f.handle(event::Press{});
        f.handle(event::CaptureDone{"s"});
        const auto a = f.handle(event::ProcessingFailed{code, "detail for staff"});
        const action::ShowScreen* s = screenOf(a);
        ASSERT_NE(s, nullptr);
        EXPECT_EQ(s->screen, Screen::Error);
        EXPECT_EQ(s->code, code);
        EXPECT_EQ(s->detail, "detail for staff");
        EXPECT_EQ(s->text, headbooth::visitorSentence(code));
        EXPECT_EQ(s->text.find("Something went wrong"), std::string::npos) << s->text;
    }
    // An operator-only code: the generic text, the code for staff.
    BoothFlow f = readyFlow(FlowSettings{0});
    f.handle(event::Press{});
    f.handle(event::CaptureDone{"s"});
    const auto a = f.handle(event::ProcessingFailed{Errc::CorruptGlb, "head.glb: bad chunk"});
    EXPECT_EQ(screenOf(a)->code, Errc::CorruptGlb);
    EXPECT_NE(screenOf(a)->text.find("Something went wrong"), std::string::npos);
    EXPECT_NE(f.lastError().find("CorruptGlb: head.glb: bad chunk"), std::string::npos);
}

TEST(BoothFlow, DetectionWarningsAskForARetakeOrBecomeANote) {
    using headbooth::WarningUse;
    EXPECT_EQ(headbooth::warningUse(Errc::EyesClosed), WarningUse::Retake);
    EXPECT_EQ(headbooth::warningUse(Errc::FaceTurned), WarningUse::Retake);
    EXPECT_EQ(headbooth::warningUse(Errc::SeveralFaces), WarningUse::Note);
    EXPECT_EQ(headbooth::warningUse(Errc::DlibFallback), WarningUse::Ignore);
    auto done = [](std::vector<Errc> warnings) {
        BoothFlow f = readyFlow(FlowSettings{0});
        f.handle(event::Press{});
        f.handle(event::CaptureDone{"s"});
        auto a = f.handle(event::ProcessingDone{"s", std::move(warnings)});
        return std::pair{f.state(), a};
    };
    // Closed eyes (even after a note-only warning): the error screen asks for new photos.
    for (Errc w : {Errc::EyesClosed, Errc::FaceTurned}) {
        auto [state, a] = done({Errc::SeveralFaces, w});
        EXPECT_EQ(state, BoothState::Error);
        ASSERT_NE(screenOf(a), nullptr);
        EXPECT_EQ(screenOf(a)->code, w);
        EXPECT_EQ(screenOf(a)->text, headbooth::visitorSentence(w));
        EXPECT_TRUE(has<action::StartTimer>(a));
    }
    // Another face in the picture: the head, with a note.
    auto [state, a] = done({Errc::DlibFallback, Errc::SeveralFaces});
    EXPECT_EQ(state, BoothState::Result);
    EXPECT_EQ(screenOf(a)->screen, Screen::Result);
    EXPECT_EQ(screenOf(a)->note, headbooth::visitorSentence(Errc::SeveralFaces));
    // Operator-only warnings change nothing the visitor sees.
    auto [plain, b] = done({Errc::DlibFallback, Errc::LowConfidence});
    EXPECT_EQ(plain, BoothState::Result);
    EXPECT_TRUE(screenOf(b)->note.empty());
}

TEST(BoothFlow, PressDuringProcessingIsQueuedOrRefused) {
    BoothFlow q = readyFlow(FlowSettings{0});
    q.handle(event::Press{});
    q.handle(event::CaptureDone{"a"});
    q.handle(event::Press{});
    EXPECT_TRUE(q.pressQueued());
    q.handle(event::ProcessingDone{"a", {}});
    EXPECT_EQ(q.state(), BoothState::Result);
    q.handle(event::Timeout{});
    EXPECT_EQ(q.state(), BoothState::Capturing) << "the queued visitor gets their turn";

    FlowSettings refuse{0};
    refuse.pressDuringProcessing = PressPolicy::Refuse;
    BoothFlow r = readyFlow(refuse);
    r.handle(event::Press{});
    r.handle(event::CaptureDone{"a"});
    r.handle(event::Press{});
    EXPECT_FALSE(r.pressQueued());
    r.handle(event::ProcessingDone{"a", {}});
    r.handle(event::Timeout{});
    EXPECT_EQ(r.state(), BoothState::Idle);
}

TEST(BoothFlow, CameraLossAndDiskFullBlockCapturesUntilRecovered) {
    BoothFlow f = readyFlow();
    auto a = f.handle(event::CameraLost{"front camera disconnected"});
    EXPECT_EQ(f.state(), BoothState::Unavailable);
    EXPECT_TRUE(has<action::Status>(a));
    f.handle(event::Press{});
    EXPECT_EQ(f.state(), BoothState::Unavailable);
    f.handle(event::CameraBack{});
    EXPECT_EQ(f.state(), BoothState::Idle);
    f.handle(event::DiskFull{"only 10 MiB free"});
    EXPECT_EQ(f.state(), BoothState::OutOfOrder);
    f.handle(event::Press{});
    EXPECT_EQ(f.state(), BoothState::OutOfOrder);
    f.handle(event::DiskOk{});
    EXPECT_EQ(f.state(), BoothState::Idle);
}

TEST(BoothFlow, CameraLossDuringProcessingFinishesTheVisitorFirst) {
    BoothFlow f = readyFlow(FlowSettings{0});
    f.handle(event::Press{});
    f.handle(event::CaptureDone{"a"});
    f.handle(event::CameraLost{"profile camera stalled"});
    EXPECT_EQ(f.state(), BoothState::Processing);
    f.handle(event::ProcessingDone{"a", {}});
    EXPECT_EQ(f.state(), BoothState::Result);
    f.handle(event::Timeout{});
    EXPECT_EQ(f.state(), BoothState::Unavailable);
}

TEST(BoothFlow, CameraLostAfterAFailedCaptureKeepsTheErrorScreenThenUnavailable) {
    BoothFlow f = readyFlow(FlowSettings{0});
    f.handle(event::Press{});
    f.handle(event::CaptureFailed{Errc::Timeout, "camera 'front': no frame (injected stall)"});
    EXPECT_EQ(f.state(), BoothState::Error);
    // The daemon reopens the camera at once and says so; the visitor still reads the error.
    auto a = f.handle(event::CameraLost{"front camera: Timeout"});
    EXPECT_EQ(f.state(), BoothState::Error);
    EXPECT_EQ(screenOf(a), nullptr);
    ASSERT_TRUE(has<action::Status>(a));
    // No capture while the camera is being reopened.
    EXPECT_TRUE(f.handle(event::Press{}).empty());
    EXPECT_EQ(f.state(), BoothState::Error);
    // Back before the error screen's time is up: the error timeout leads to idle, and a press
    // works again meanwhile.
    f.handle(event::CameraBack{});
    EXPECT_EQ(f.state(), BoothState::Error);
    f.handle(event::Press{});
    EXPECT_EQ(f.state(), BoothState::Capturing);
    f.handle(event::CaptureFailed{Errc::Disconnected, "camera 'profile': disconnected"});
    f.handle(event::CameraLost{"profile camera: Disconnected"});
    f.handle(event::Timeout{});
    EXPECT_EQ(f.state(), BoothState::Unavailable);
    f.handle(event::CameraBack{});
    EXPECT_EQ(f.state(), BoothState::Idle);
}
