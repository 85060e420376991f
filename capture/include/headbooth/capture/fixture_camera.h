#pragma once
// Fixture camera: replays a recorded sequence (docs/architecture.md §12.2 "Recorded sequence":
// DIR/sequence/<camera>/manifest.json + frames/NNN.png) or any directory of images, paced in
// real time on CLOCK_MONOTONIC, with fault injection for tests. The replayed frame clock keeps the
// recorded phase (timestamps modulo the replay period), so cameras recorded together stay as far
// apart as they were, whenever each one was opened or started.
//
// Two ways to replay:
//  * follow the flash (a FlashTimeline is given, the default for rigs): ambient frames loop at
//    the frame interval; the first frame whose exposure lies inside a recorded flash pulse shows
//    the sequence's flash frame — what a real camera does when the sim flash fires;
//  * plain replay (no timeline): all frames in manifest order at their recorded timestamps
//    (or at `fps`), looping.

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "headbooth/capture/camera.h"
#include "headbooth/capture/flash_timeline.h"

namespace headbooth::capture {

struct SequenceFrame {
    std::string file;  ///< absolute path
    std::int64_t timestampUs = 0;
    std::int64_t exposureUs = 0;
    bool flash = false;
};

struct SequenceManifest {
    std::string camera;
    int width = 0, height = 0;
    std::int64_t frameIntervalUs = 33333;
    std::vector<SequenceFrame> frames;
    int flashIndex = -1;  ///< index of the flash frame, -1 when there is none
};

/// Reads DIR/manifest.json (format "headbooth-sequence/1") or, without a manifest, takes every
/// .png/.jpg/.jpeg in DIR in name order as ambient frames at `defaultIntervalUs`. Errors name
/// the file and the key: NoDevice (directory absent), InvalidArgument (bad manifest).
Result<SequenceManifest> readSequence(const std::string& dir,
                                      std::int64_t defaultIntervalUs = 33333);

/// The first time >= `nowUs` that is congruent to `phaseUs` modulo `periodUs` (`nowUs` when the
/// period is not positive): where a replayed frame clock with the recording's phase next ticks.
std::int64_t nextOnGrid(std::int64_t nowUs, std::int64_t phaseUs, std::int64_t periodUs);

struct FixtureOptions {
    /// DIR/sequence/<camera>, a fixture root DIR (then DIR/sequence/<camera> is used, see
    /// `camera`), or a directory of images.
    std::string path;
    std::string camera;       ///< role ("front", "profile", "profile_alt") for a fixture root
    double fps = 0;           ///< 0: manifest frame_interval_us (image directories: 30 fps)
    bool followFlash = true;  ///< only with a timeline
    int buffers = 16;         ///< frames kept for GrabMode::Next before older ones drop
    // Fault injection (tests, booth rehearsals). Counters restart at open().
    int stallAfterFrames = -1;       ///< after N delivered frames deliver nothing (Timeout)
    int disconnectAfterFrames = -1;  ///< after N frames grab() says Disconnected until reopen
    std::vector<int> corruptFrames;  ///< manifest indices that arrive corrupt (skipped)
    int corruptEvery = 0;            ///< every N-th delivered slot arrives corrupt (0: never)
    bool dropFlashFrame = false;     ///< replay as if this camera never saw the flash
};

class FixtureCamera final : public Camera {
  public:
    explicit FixtureCamera(FixtureOptions options,
                           std::shared_ptr<FlashTimeline> timeline = nullptr);

    Result<void> open() override;
    Result<void> start() override;
    Result<Frame> grab(std::chrono::milliseconds timeout,
                       GrabMode mode = GrabMode::Newest) override;
    Result<void> setControls(const Controls& controls) override;
    Controls controls() const override { return controls_; }
    void stop() override;
    void close() override;
    CameraInfo info() const override { return info_; }

    const SequenceManifest& manifest() const { return manifest_; }
    std::uint64_t corruptFrames() const { return corrupt_; }

  private:
    bool evenlyPaced() const;  ///< slots one interval apart (following the flash, or `fps`)
    std::int64_t replayPeriodUs() const;
    std::int64_t slotStartUs(std::int64_t k) const;
    int slotFrameIndex(std::int64_t k, const std::vector<FlashPulse>& pulses) const;
    Result<std::shared_ptr<const pipeline::core::Image8>> load(int index);

    FixtureOptions options_;
    std::shared_ptr<FlashTimeline> timeline_;
    SequenceManifest manifest_;
    std::vector<int> ambient_;
    CameraInfo info_;
    Controls controls_;
    bool open_ = false, started_ = false, stalled_ = false, disconnected_ = false;
    std::int64_t intervalUs_ = 33333, t0_ = 0, last_ = -1;
    std::int64_t delivered_ = 0;
    std::uint64_t corrupt_ = 0;
    std::map<int, std::shared_ptr<const pipeline::core::Image8>> cache_;
};

}  // namespace headbooth::capture
