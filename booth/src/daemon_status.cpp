#include "daemon_impl.h"

#include <unistd.h>

#include "headbooth/config/version.h"

namespace headbooth::booth::detail {

using namespace std::chrono_literals;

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
                        {"has_model", st.hasModel},
                        {"last_error", st.lastError}};
    }
    return j;
}

nlohmann::json Daemon::control(const std::string& cmd, const nlohmann::json&) {
    auto error = [](const std::string& code, const std::string& message) {
        return nlohmann::json{{"ok", false}, {"error", {{"code", code}, {"message", message}}}};
    };
    if (cmd == "status") return statusJson();
    if (cmd == "trigger") {
        if (stopping_) return error("Stopping", "the booth daemon is stopping");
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
        if (!capture_.sim) return error("NotSim", "press needs gpio.backend = \"sim\"");
        capture_.sim->press();
        loop_.addTimer(80ms, [this] { capture_.sim->release(); });
        return {{"ok", true}};
    }
    if (cmd == "reload") {
        reload();
        if (!lastReloadError_.empty()) return error("BadConfig", lastReloadError_);
        return {{"ok", true}};
    }
    return error("UnknownCommand", "unknown command '" + cmd.substr(0, 64) +
                                       "' (status, trigger, reload" +
                                       (capture_.sim ? ", press" : "") + ")");
}

}  // namespace headbooth::booth::detail
