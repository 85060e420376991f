#pragma once
// The display thread: owns the surface, the EGL context and the renderer, and draws the current
// booth screen. Other threads talk to it only through post() — one typed message queue
// (docs/architecture.md §13) — which never waits on rendering: it takes a mutex for a push.
// Preview frames coalesce (only the newest waiting frame is kept), so a fast camera cannot flood
// the queue. The thread redraws when something changed or the screen animates (result
// turntable); kms frames are paced by vsync page flips, headless ones by `maxFps`.

#include <cstdint>
#include <future>
#include <memory>
#include <string>
#include <variant>

#include "headbooth/display/renderer.h"
#include "headbooth/display/screens.h"
#include "headbooth/display/surface.h"
#include "headbooth/pipeline/core/head_model.h"
#include "headbooth/result.h"

namespace headbooth::display {

struct DisplayOptions {
    std::string surface = "headless";  ///< surfaceNames(): "headless" or "kms"
    SurfaceOptions surfaceOptions;
    RendererOptions renderer;
    double maxFps = 30.0;  ///< headless frame cap (kms follows the display refresh)
};

namespace msg {
/// Show a model on the result screen (the display keeps the pointer until the next model).
struct ShowModel {
    std::shared_ptr<const pipeline::core::HeadModel> model;
};
struct ShowScreen {
    Screen screen;
};
/// Processing progress; also switches to the processing screen.
struct Progress {
    std::string stage;
    double fraction = 0.0;
};
/// Newest front-camera frame for idle/countdown (RGB, row 0 top).
struct PreviewFrame {
    pipeline::core::Image8 frame;
};
struct SetShading {
    Shading shading;
};
struct SetTexts {
    ScreenTexts texts;
};
}  // namespace msg

using DisplayMessage = std::variant<msg::ShowModel, msg::ShowScreen, msg::Progress,
                                    msg::PreviewFrame, msg::SetShading, msg::SetTexts>;

struct DisplayStats {
    std::uint64_t framesDrawn = 0;
    double fps = 0.0;  ///< over the last second of drawing
    ScreenKind screen = ScreenKind::Idle;
    Errc errorCode = Errc::Internal;  ///< ScreenKind::Error: the code shown
    ErrorText errorText;              ///< ScreenKind::Error: the two lines drawn for it
    bool hasModel = false;
    std::string lastError;  ///< last draw/present/model error ("code: message"), empty if none
};

class DisplayThread {
  public:
    /// Starts the thread and waits (up to 10 s) until its surface and renderer are up; their
    /// errors are returned here, so the daemon can refuse to report READY.
    static Result<std::unique_ptr<DisplayThread>> start(const DisplayOptions& options);
    ~DisplayThread();  ///< stops and joins
    DisplayThread(const DisplayThread&) = delete;
    DisplayThread& operator=(const DisplayThread&) = delete;

    /// Queues a message; returns at once.
    void post(DisplayMessage message);
    void showModel(std::shared_ptr<const pipeline::core::HeadModel> model) {
        post(msg::ShowModel{std::move(model)});
    }
    void showScreen(Screen screen) { post(msg::ShowScreen{std::move(screen)}); }
    void progress(std::string stage, double fraction) {
        post(msg::Progress{std::move(stage), fraction});
    }
    void previewFrame(pipeline::core::Image8 frame) { post(msg::PreviewFrame{std::move(frame)}); }

    /// The next frame drawn after all messages posted so far, read back as RGB (tests, the e2e
    /// test's "frame shown", operator screenshots). Wait on the future with a timeout.
    std::future<Result<pipeline::core::Image8>> captureFrame();

    DisplayStats stats() const;
    /// Surface size in pixels.
    int width() const;
    int height() const;
    std::string describe() const;

    struct Impl;

  private:
    explicit DisplayThread(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace headbooth::display
