#include "daemon_impl.h"

#include <thread>

#include "headbooth/pipeline/export/gltf.h"

namespace headbooth::booth::detail {

using namespace std::chrono_literals;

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
    auto fail = [this](std::string code, std::string message) {
        logger().warn("processing failed: {}: {}", code, message);
        loop_.post([this, code, message] {
            ++processedFailed_;
            dispatch(event::ProcessingFailed{code, message});
        });
    };
    if (auto why = ensureProcessor(cfg)) return fail("PipelineUnavailable", *why);
    if (!processor_)
        return fail("NoPipeline", "this headboothd has no pipeline; session " + sessionId +
                                      " is stored for headbooth batch");
    auto session = store_.open(sessionId);
    if (!session) return fail(session.error().code, session.error().message);
    std::optional<SessionLock> lock;
    for (int i = 0; i < 20 && !(lock = SessionLock::tryAcquire(session->path)); ++i)
        std::this_thread::sleep_for(100ms);
    if (!lock) return fail("Locked", "session " + sessionId + " is locked by another runner");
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
        r = makeError("Internal", std::string("processor threw: ") + e.what());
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
        if (r) return fail("BadOutput", "the processor wrote no report.json");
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

}  // namespace headbooth::booth::detail
