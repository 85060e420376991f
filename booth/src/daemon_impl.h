#pragma once
// The daemon's implementation, shared by its parts (internal header; daemon.h describes the
// threads). The Daemon runs on the loop thread and posts slow work to its workers:
//   daemon.cpp          start-up and runDaemon, the session paths and the config hash
//   daemon_config.cpp   the config mapped to the flow settings and the display options
//   daemon_flow.cpp     events into BoothFlow and the execution of its actions (screens, frame
//                       dumps, status LED, busy lock)
//   daemon_inputs.cpp   button, reload, signals, retention and disk space
//   daemon_status.cpp   the control socket's commands and the status JSON
//   daemon_cameras.cpp  camera start, probe and recovery, the live preview (capture worker)
//   daemon_capture.cpp  a capture and its durable storage (capture worker)
//   daemon_process.cpp  the process worker

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "headbooth/booth/control_socket.h"
#include "headbooth/booth/daemon.h"
#include "headbooth/booth/event_loop.h"
#include "headbooth/booth/notify.h"
#include "headbooth/booth/session_store.h"
#include "headbooth/booth/state_machine.h"
#include "headbooth/capture/from_config.h"
#include "headbooth/config/log.h"
#include "headbooth/display/display_thread.h"
#include "worker.h"

namespace headbooth::booth::detail {

namespace fs = std::filesystem;

template <class... Ts>
struct Overload : Ts... {
    using Ts::operator()...;
};
template <class... Ts>
Overload(Ts...) -> Overload<Ts...>;

inline spdlog::logger& logger() {
    return *log::get(log::Category::Booth);
}

// Config mapping (daemon_config.cpp).
FlowSettings flowSettings(const config::Config& c);
display::DisplayOptions displayOptions(const config::Config& c);

/// Capture and preview errors that mean a camera needs reopening (daemon_cameras.cpp).
bool isCameraError(const std::string& code);

struct DiskSpace {
    std::uint64_t freeBytes = 0, totalBytes = 0;
};
/// Free and total bytes of the file system holding `p` (daemon_inputs.cpp).
std::optional<DiskSpace> diskSpace(const fs::path& p);

class Daemon {
  public:
    Daemon(const DaemonOptions& options, config::Loaded loaded)
        : options_(options),
          cfg_(std::move(loaded.config)),
          configFiles_(std::move(loaded.files)),
          store_(sessionsRoot(cfg_)),
          flow_(flowSettings(cfg_)) {}

    ~Daemon() { shutdownWorkers(); }

    int start();
    int run() { return loop_.run(); }

  private:
    // Flow.
    void dispatch(const Event& e);
    void execute(const Action& a);
    void showScreen(const action::ShowScreen& s);
    void dumpFrame(const std::string& name);  ///< the next frame drawn, as DIR/NNNN-name.png
    void dumpPreviewFrame();
    void setLed(Led led);
    void scheduleLed();
    void updateBusy();

    // Inputs.
    void pollButton();
    void scheduleButton();
    nlohmann::json control(const std::string& cmd, const nlohmann::json& request);
    nlohmann::json statusJson();
    void reload();
    void terminate(const char* why);
    void checkDisk();
    void applyDisk();
    void runRetention();

    // Workers.
    void startCameras();
    void captureJob(std::uint64_t minFree);
    bool camerasWork(std::string& why, std::vector<std::string>* failed = nullptr);
    void recoverCameras(const std::string& why);
    void updatePreview();
    void previewJob();
    void previewLoop();
    Result<SessionInfo> storeCapture(const capture::CapturePair& pair);
    void processJob(const std::string& sessionId, std::chrono::seconds timeout,
                    const config::Config& cfg);
    /// Makes processor_ if there is none yet; the error message when the factory throws.
    std::optional<std::string> ensureProcessor(const config::Config& cfg);
    void shutdownWorkers();

    DaemonOptions options_;
    config::Config cfg_;
    std::vector<fs::path> configFiles_;
    EventLoop loop_;
    ServiceNotifier notifier_;
    SessionStore store_;
    BoothFlow flow_;
    std::unique_ptr<display::DisplayThread> display_;
    capture::CaptureSetup capture_;
    std::unique_ptr<ControlServer> control_;
    std::unique_ptr<SessionProcessor> processor_;  ///< process worker only
    Worker captureWorker_{"capture"}, processWorker_{"process"}, dumpWorker_{"dump"};
    std::atomic<bool> abort_{false};
    /// Live preview (idle/countdown): wanted is set by the loop thread from the booth state,
    /// running while a preview job is queued or runs on the capture worker.
    std::atomic<bool> previewWanted_{false}, previewRunning_{false};

    EventLoop::TimerId countdownTimer_ = 0, flowTimer_ = 0, buttonTimer_ = 0, ledTimer_ = 0;
    UniqueFd busyFd_;
    bool busyHeld_ = false;
    bool stopping_ = false;
    bool diskFull_ = false;
    bool ready_ = false;
    bool retentionPending_ = false;

    // What `status` reports (loop thread only).
    std::string status_ = "starting";
    std::string cameraProblem_;
    std::string lastErrorCode_, lastErrorDetail_;
    std::string lastReloadError_;
    std::map<std::string, std::uint64_t> screenCounts_;
    std::deque<std::string> recentScreens_;
    std::uint64_t capturesOk_ = 0, capturesFailed_ = 0, processedOk_ = 0, processedFailed_ = 0;
    std::uint64_t framesDumped_ = 0;
    std::uint64_t cameraRecoveries_ = 0;
    std::map<std::string, std::uint64_t> cameraFaults_;  ///< by error code, capture + preview
    std::uint64_t previewFrames_ = 0;
    bool previewDumped_ = false;  ///< a frame with the preview was dumped for this screen
    std::string processorState_ = "none", processorError_;  ///< none, loading, ready, unavailable
    std::chrono::steady_clock::time_point startedAt_ = std::chrono::steady_clock::now();
    std::uint64_t encodeCounter_ = 0;  ///< capture worker only
};

}  // namespace headbooth::booth::detail
