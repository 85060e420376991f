#pragma once
// headboothd: the booth appliance (docs/architecture.md §8). One event loop decides; everything
// slow runs on a worker thread and posts its result back:
//
//   loop thread     signals (TERM/INT/HUP), timers, button fd, control socket, watchdog,
//                   BoothFlow (state_machine.h) and the execution of its actions
//   capture worker  owns the CaptureRig: captures, stores them durably (SessionStore::create),
//                   reopens failed cameras with backoff, grabs front preview frames (~12 fps)
//                   while idle/counting down and gives way as soon as another job is posted
//   process worker  owns the SessionProcessor: beginOutput → process → publishOutput, retention
//   display thread  DisplayThread (display/), fed by post() only
//
// Files (all derived from the config, so tests can point them at a temp dir):
//   <storage.state_dir>/sessions/          SessionStore root
//   booth.control_socket                   control socket (status / trigger / reload)
//   <dir of control_socket>/busy.lock      flock(LOCK_EX) held while a visitor is served
//                                          (countdown → result); `headbooth batch` yields to it
//                                          (BatchOptions::boothBusyLock = busyLockPath(config))

#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "headbooth/booth/batch.h"
#include "headbooth/config/config.h"

namespace headbooth::booth {

struct DaemonOptions {
    std::filesystem::path configPath;  ///< config::load location ("" = /etc/headbooth)
    /// Makes the processor of captured sessions (once, on the process worker, from the config
    /// in use then; may throw std::exception with an operator message). Empty: no pipeline in
    /// this build — captures are stored and the visitor is told staff will process them.
    std::function<std::unique_ptr<SessionProcessor>(const config::Config&)> processor;
    /// Written into status and the log; the processor's reports carry their own.
    std::string pipelineVersion;
    /// Debug/tests: write the first frame drawn after every screen change as
    /// DIR/NNNN-<screen>.png (NNNN counts from 0), and on idle/countdown the first frame with
    /// the live preview in it as DIR/NNNN-<screen>-preview.png. Empty: off.
    std::filesystem::path dumpFramesDir;
};

/// Sessions root of a config.
std::filesystem::path sessionsRoot(const config::Config& config);
/// The busy lock file of a config (next to the control socket).
std::filesystem::path busyLockPath(const config::Config& config);
/// Stable 16-hex-digit FNV-1a hash of the whole effective config (config::dump of every
/// section, no calibration files), recorded in each session's meta.json as booth.config_hash:
/// which configuration the booth captured with. Not the pipeline's hash of report.json and the
/// batch (pipeline::pipelineConfigHash: the [pipeline] tables and the calibration they name).
std::string fullConfigHash(const config::Config& config);

/// Runs the daemon until SIGTERM/SIGINT. Exit codes: 0 clean stop, 1 start-up failure
/// (display, control socket, state directory), 2 config error at start-up.
int runDaemon(const DaemonOptions& options);

}  // namespace headbooth::booth
