#include "daemon_impl.h"

#include <algorithm>

namespace headbooth::booth::detail {

using namespace std::chrono_literals;

bool isCameraError(Errc code) {
    return code == Errc::Timeout || code == Errc::Disconnected || code == Errc::NoDevice ||
           code == Errc::Busy || code == Errc::BadFrame || code == Errc::IoError;
}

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
    std::chrono::milliseconds backoff{250};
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

}  // namespace headbooth::booth::detail
