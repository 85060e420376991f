#include "headbooth/display/display_thread.h"

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

namespace headbooth::display {

using Clock = std::chrono::steady_clock;
using pipeline::core::Image8;

struct DisplayThread::Impl {
    DisplayOptions options;
    std::thread thread;

    mutable std::mutex mutex;
    std::condition_variable wake;
    std::deque<DisplayMessage> queue;
    std::optional<Image8> pendingPreview;  // coalesced
    std::vector<std::promise<Result<Image8>>> captures;
    bool stopping = false;
    DisplayStats stats;
    int width = 0, height = 0;
    std::string description;

    // Start-up handshake.
    std::promise<Result<void>> ready;

    void run();
};

void DisplayThread::Impl::run() {
    auto surface = createSurface(options.surface, options.surfaceOptions);
    if (!surface) {
        ready.set_value(surface.error());
        return;
    }
    auto renderer = Renderer::create(options.renderer);
    if (!renderer) {
        ready.set_value(renderer.error());
        return;
    }
    Surface& s = **surface;
    Renderer& r = **renderer;
    {
        std::lock_guard lock(mutex);
        width = s.width();
        height = s.height();
        description = std::string(s.name()) + " " + std::to_string(width) + "x" +
                      std::to_string(height) + ", " + r.describe();
    }
    ready.set_value(Result<void>{});

    Screen screen;
    ScreenTexts texts = options.renderer.texts;  // as the renderer has them, for stats
    std::shared_ptr<const pipeline::core::HeadModel> model;
    Clock::time_point screenSince = Clock::now();
    bool dirty = true;
    std::string lastError;
    auto fail = [&](const Error& e) {
        const std::string text = errcName(e.code) + ": " + e.message;
        if (text != lastError) spdlog::error("display: {}", text);  // a repeat is logged once
        lastError = text;
        std::lock_guard lock(mutex);
        stats.lastError = text;
    };
    const auto minInterval = std::chrono::duration<double>(1.0 / std::max(1.0, options.maxFps));
    Clock::time_point lastFrame = Clock::now() - std::chrono::hours(1);
    Clock::time_point fpsWindow = Clock::now();
    std::uint64_t fpsFrames = 0;

    for (;;) {
        std::deque<DisplayMessage> messages;
        std::optional<Image8> preview;
        std::vector<std::promise<Result<Image8>>> wanted;
        {
            std::unique_lock lock(mutex);
            const bool animating = screen.kind == ScreenKind::Result && model;
            const auto next = lastFrame + std::chrono::duration_cast<Clock::duration>(minInterval);
            if (!dirty && !animating) {
                wake.wait(lock, [&] {
                    return stopping || !queue.empty() || pendingPreview || !captures.empty();
                });
            } else if (!s.vsync()) {
                wake.wait_until(lock, next, [&] { return stopping; });
            }
            if (stopping) break;
            messages.swap(queue);
            preview.swap(pendingPreview);
            wanted.swap(captures);
        }
        for (auto& m : messages) {
            dirty = true;
            std::visit(
                [&](auto& v) {
                    using T = std::decay_t<decltype(v)>;
                    if constexpr (std::is_same_v<T, msg::ShowModel>) {
                        model = v.model;
                        if (!model) {
                            r.clearModel();
                        } else if (auto res = r.setModel(*model); !res) {
                            fail(res.error());
                            model.reset();
                            r.clearModel();
                        }
                        screenSince = Clock::now();
                    } else if constexpr (std::is_same_v<T, msg::ShowScreen>) {
                        if (v.screen.kind != screen.kind) screenSince = Clock::now();
                        screen = v.screen;
                    } else if constexpr (std::is_same_v<T, msg::Progress>) {
                        if (screen.kind != ScreenKind::Processing) screenSince = Clock::now();
                        screen.kind = ScreenKind::Processing;
                        screen.stage = v.stage;
                        screen.progress = v.fraction;
                    } else if constexpr (std::is_same_v<T, msg::PreviewFrame>) {
                        r.setPreview(v.frame);
                    } else if constexpr (std::is_same_v<T, msg::SetShading>) {
                        r.setShading(v.shading);
                    } else if constexpr (std::is_same_v<T, msg::SetTexts>) {
                        r.setTexts(v.texts);
                        texts = v.texts;
                    }
                },
                m);
        }
        if (preview) {
            r.setPreview(*preview);
            dirty = true;
        }
        const double t = std::chrono::duration<double>(Clock::now() - screenSince).count();
        const RenderTarget target{s.framebuffer(), s.width(), s.height()};
        if (auto res = r.renderScreen(target, screen, t); !res) fail(res.error());
        {
            // Before fulfilling captures, so a caller who got the frame sees matching stats.
            std::lock_guard lock(mutex);
            stats.screen = screen.kind;
            stats.errorCode = screen.errorCode;
            stats.errorText = screen.kind == ScreenKind::Error
                                  ? errorTextFor(texts, screen.errorCode)
                                  : ErrorText{};
            stats.hasModel = static_cast<bool>(model);
        }
        if (!wanted.empty()) {
            auto frame = s.readFrame();
            for (auto& p : wanted) p.set_value(frame);
        }
        if (auto res = s.present(); !res) fail(res.error());
        dirty = false;
        lastFrame = Clock::now();
        ++fpsFrames;
        const double window = std::chrono::duration<double>(lastFrame - fpsWindow).count();
        std::lock_guard lock(mutex);
        ++stats.framesDrawn;
        if (window >= 1.0) {
            stats.fps = double(fpsFrames) / window;
            fpsFrames = 0;
            fpsWindow = lastFrame;
        }
    }
    // Fail outstanding capture requests rather than leaving them waiting.
    std::lock_guard lock(mutex);
    for (auto& p : captures) p.set_value(makeError(Errc::Stopped, "display thread stopped"));
    captures.clear();
}

DisplayThread::DisplayThread(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

DisplayThread::~DisplayThread() {
    {
        std::lock_guard lock(impl_->mutex);
        impl_->stopping = true;
    }
    impl_->wake.notify_all();
    if (impl_->thread.joinable()) impl_->thread.join();
}

Result<std::unique_ptr<DisplayThread>> DisplayThread::start(const DisplayOptions& options) {
    auto impl = std::make_unique<Impl>();
    impl->options = options;
    auto ready = impl->ready.get_future();
    Impl* raw = impl.get();
    impl->thread = std::thread([raw] { raw->run(); });
    std::unique_ptr<DisplayThread> dt(new DisplayThread(std::move(impl)));
    if (ready.wait_for(std::chrono::seconds(10)) != std::future_status::ready)
        return makeError(Errc::Timeout,
                         "display '" + options.surface + "' did not start within 10 s");
    if (auto r = ready.get(); !r) return r.error();  // the thread has returned; ~ joins it
    return dt;
}

void DisplayThread::post(DisplayMessage message) {
    {
        std::lock_guard lock(impl_->mutex);
        if (auto* p = std::get_if<msg::PreviewFrame>(&message))
            impl_->pendingPreview = std::move(p->frame);
        else
            impl_->queue.push_back(std::move(message));
    }
    impl_->wake.notify_one();
}

std::future<Result<Image8>> DisplayThread::captureFrame() {
    std::promise<Result<Image8>> p;
    auto f = p.get_future();
    {
        std::lock_guard lock(impl_->mutex);
        if (impl_->stopping)
            p.set_value(makeError(Errc::Stopped, "display thread stopped"));
        else
            impl_->captures.push_back(std::move(p));
    }
    impl_->wake.notify_one();
    return f;
}

DisplayStats DisplayThread::stats() const {
    std::lock_guard lock(impl_->mutex);
    return impl_->stats;
}
int DisplayThread::width() const {
    std::lock_guard lock(impl_->mutex);
    return impl_->width;
}
int DisplayThread::height() const {
    std::lock_guard lock(impl_->mutex);
    return impl_->height;
}
std::string DisplayThread::describe() const {
    std::lock_guard lock(impl_->mutex);
    return impl_->description;
}

}  // namespace headbooth::display
