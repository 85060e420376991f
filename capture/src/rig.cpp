#include "headbooth/capture/rig.h"

#include <fcntl.h>
#include <unistd.h>

#include <spdlog/spdlog.h>
#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <thread>

#include "headbooth/capture/clock.h"
#include "headbooth/utc_time.h"

namespace headbooth::capture {

using pipeline::core::Image8;

namespace {

struct Collected {
    Image8 image;
    std::int64_t timestampUs = 0, exposureUs = 0;
    std::uint64_t sequence = 0;
    std::string source;
};

/// Collects every frame of one camera (GrabMode::Next: none skipped) until a frame starts after
/// `stopAfterUs`, the deadline passes or the camera fails.
struct Collector {
    Camera* camera = nullptr;
    std::string role;
    std::int64_t deadlineUs = 0;
    std::chrono::milliseconds frameTimeout{1000};
    const std::atomic<std::int64_t>* stopAfterUs = nullptr;
    std::vector<Collected> frames;
    std::optional<Error> error;

    void run() {
        for (int guard = 0; guard < 256; ++guard) {
            const std::int64_t now = monotonicUs();
            const std::int64_t left = deadlineUs - now;
            if (left <= 0) {
                error = makeError(Errc::Timeout, "camera '" + role +
                                                     "' delivered no frame after the flash "
                                                     "before the capture timeout");
                return;
            }
            const auto wait = std::min<std::int64_t>(frameTimeout.count(), (left + 999) / 1000);
            auto f = camera->grab(std::chrono::milliseconds(wait), GrabMode::Next);
            if (!f) {
                error = Error{f.error().code, "camera '" + role + "': " + f.error().message};
                return;
            }
            auto rgb = frameToRgb(*f);
            if (!rgb) continue;
            Collected c{std::move(*rgb), f->timestampUs, f->exposureUs, f->sequence, f->source};
            const bool past = c.timestampUs > stopAfterUs->load();
            frames.push_back(std::move(c));
            if (past) return;
        }
    }
};

}  // namespace

bool lightsAll(const std::vector<FrameClock>& clocks, std::int64_t widthUs, std::int64_t latencyUs,
               std::int64_t startUs) {
    const FlashPulse light{startUs + latencyUs, startUs + latencyUs + widthUs};
    for (const auto& c : clocks) {
        if (c.intervalUs <= 0) return false;
        // The exposures around the light's start are the only ones that can be lit.
        const std::int64_t rel = light.startUs - c.anchorUs;
        const std::int64_t m =
            rel >= 0 ? rel / c.intervalUs : -((-rel + c.intervalUs - 1) / c.intervalUs);
        bool lit = false;
        for (std::int64_t k = m - 1; k <= m + 1 && !lit; ++k)
            lit = litByPulse(c.anchorUs + k * c.intervalUs, c.exposureUs, light);
        if (!lit) return false;
    }
    return true;
}

std::optional<std::int64_t> planFlash(const std::vector<FrameClock>& clocks, std::int64_t widthUs,
                                      std::int64_t latencyUs, std::int64_t notBeforeUs,
                                      std::int64_t notAfterUs) {
    if (clocks.empty()) return std::nullopt;
    for (const auto& c : clocks)
        if (c.intervalUs <= 0) return std::nullopt;
    auto litAll = [&](std::int64_t start) { return lightsAll(clocks, widthUs, latencyUs, start); };
    std::optional<std::int64_t> best;
    for (const auto& c : clocks) {
        const std::int64_t offset = c.exposureUs / 2 - widthUs / 2 - latencyUs;
        // First exposure whose centred pulse starts at or after notBeforeUs.
        const std::int64_t rel = notBeforeUs - offset - c.anchorUs;
        std::int64_t n =
            rel >= 0 ? (rel + c.intervalUs - 1) / c.intervalUs : -((-rel) / c.intervalUs);
        for (;; ++n) {
            const std::int64_t start = c.anchorUs + n * c.intervalUs + offset;
            if (start > notAfterUs || (best && start >= *best)) break;
            if (start >= notBeforeUs && litAll(start)) {
                best = start;
                break;
            }
        }
    }
    return best;
}

CaptureRig::CaptureRig(std::vector<RigCamera> cameras, std::unique_ptr<FlashOutput> flash,
                       const RigOptions& o)
    : cameras_(std::move(cameras)), flash_(std::move(flash)), options_(o) {}

CaptureRig::~CaptureRig() {
    stop();
}

Result<std::unique_ptr<CaptureRig>> CaptureRig::create(std::vector<RigCamera> cameras,
                                                       std::unique_ptr<FlashOutput> flash,
                                                       RigOptions options) {
    auto count = [&](const char* role) {
        return std::count_if(cameras.begin(), cameras.end(),
                             [&](const RigCamera& c) { return c.role == role; });
    };
    for (const RigCamera& c : cameras) {
        if (!c.camera) return makeError(Errc::BadInput, "rig camera '" + c.role + "' is null");
        if (c.role != "front" && c.role != "profile" && c.role != "profile_alt")
            return makeError(Errc::BadInput, "rig camera role '" + c.role +
                                                 "' unknown (front, profile, "
                                                 "profile_alt)");
    }
    if (count("front") != 1 || count("profile") != 1 || count("profile_alt") > 1)
        return makeError(Errc::BadInput,
                         "the rig needs exactly one 'front' and one 'profile' camera (and at "
                         "most one 'profile_alt')");
    if (!flash) return makeError(Errc::BadInput, "the rig needs a flash output");
    if (options.minBrightnessJump <= 0 || options.minRelativeJump < 0 || options.retries < 0 ||
        options.frameTimeout.count() <= 0 || options.captureTimeout.count() <= 0)
        return makeError(Errc::BadInput,
                         "rig options: brightness jump and timeouts must be > 0, retries >= 0");
    return std::unique_ptr<CaptureRig>(
        new CaptureRig(std::move(cameras), std::move(flash), options));
}

Camera* CaptureRig::camera(const std::string& role) {
    for (auto& c : cameras_)
        if (c.role == role) return c.camera.get();
    return nullptr;
}

Result<void> CaptureRig::start() {
    if (started_) return {};
    for (auto& c : cameras_) {
        if (auto r = c.camera->start(); !r) {
            for (auto& o : cameras_) o.camera->stop();
            return Error{r.error().code, "camera '" + c.role + "': " + r.error().message};
        }
    }
    started_ = true;
    startedAtUs_ = monotonicUs();
    return {};
}

void CaptureRig::stop() {
    if (!started_) return;
    for (auto& c : cameras_) c.camera->stop();
    started_ = false;
}

Result<CapturePair> CaptureRig::capture() {
    const std::int64_t t0 = monotonicUs();
    const std::int64_t deadline = t0 + options_.captureTimeout.count() * 1000;
    if (auto r = start(); !r) return r.error();

    auto grabNewest = [&](RigCamera& c) -> Result<Frame> {
        const std::int64_t left = deadline - monotonicUs();
        if (left <= 0)
            return makeError(Errc::Timeout, "camera '" + c.role + "': capture timeout of " +
                                                std::to_string(options_.captureTimeout.count()) +
                                                " ms reached");
        const auto wait =
            std::min<std::int64_t>(options_.frameTimeout.count(), (left + 999) / 1000);
        auto f = c.camera->grab(std::chrono::milliseconds(wait), GrabMode::Newest);
        if (!f) return Error{f.error().code, "camera '" + c.role + "': " + f.error().message};
        return f;
    };

    // 1. Settle: let auto exposure / white balance converge while frames flow.
    std::vector<std::string> warnings;
    // Auto modes have been running since start() or the end of the previous capture.
    const std::int64_t settleUntil = startedAtUs_ + options_.settle.count() * 1000;
    // Two frames per camera at least: their timestamps and sequence numbers give the frame clock.
    struct Seen {
        std::int64_t ts = 0;
        std::uint64_t seq = 0;
        bool any = false;
    };
    std::vector<Seen> firstSeen(cameras_.size()), lastSeen(cameras_.size());
    for (int round = 0; round < 2 || monotonicUs() < settleUntil; ++round)
        for (std::size_t i = 0; i < cameras_.size(); ++i) {
            auto f = grabNewest(cameras_[i]);
            if (!f) return f.error();
            if (!firstSeen[i].any) firstSeen[i] = {f->timestampUs, f->sequence, true};
            lastSeen[i] = {f->timestampUs, f->sequence, true};
        }
    std::vector<std::int64_t> intervals(cameras_.size(), 0);
    for (std::size_t i = 0; i < cameras_.size(); ++i)
        if (lastSeen[i].seq > firstSeen[i].seq && lastSeen[i].ts > firstSeen[i].ts)
            intervals[i] = (lastSeen[i].ts - firstSeen[i].ts) /
                           static_cast<std::int64_t>(lastSeen[i].seq - firstSeen[i].seq);

    // 2. Lock, so the ambient and the flash frame are exposed alike.
    Controls lock;
    if (options_.lockExposure) lock.autoExposure = false;
    if (options_.lockWhiteBalance) lock.autoWhiteBalance = false;
    const bool locking = options_.lockExposure || options_.lockWhiteBalance;
    if (locking)
        for (auto& c : cameras_) {
            auto r = c.camera->setControls(lock);
            if (!r && (r.error().code == Errc::Unsupported)) {
                warnings.push_back(c.role + ": " + r.error().message);
                spdlog::warn("capture: {}", warnings.back());
            } else if (!r) {
                return Error{r.error().code, "camera '" + c.role + "': " + r.error().message};
            }
        }
    struct Unlock {
        std::vector<RigCamera>& cams;
        std::int64_t& autoSince;
        bool active;
        ~Unlock() {
            autoSince = monotonicUs();
            if (!active) return;
            Controls c;
            c.autoExposure = true;
            c.autoWhiteBalance = true;
            for (auto& cam : cams) cam.camera->setControls(c);
        }
    } unlock{cameras_, startedAtUs_, locking};

    std::string lastMiss;
    for (int attempt = 1; attempt <= 1 + options_.retries; ++attempt) {
        if (attempt > 1) {
            spdlog::warn("capture: {}; retrying the flash", lastMiss);
            std::this_thread::sleep_for(options_.retryDelay);
        }
        // 3. Ambient frame per camera (after the lock: what the scene looks like without flash).
        std::vector<Collected> ambient;
        for (auto& c : cameras_) {
            auto f = grabNewest(c);
            if (!f) return f.error();
            auto rgb = frameToRgb(*f);
            if (!rgb)
                return Error{rgb.error().code, "camera '" + c.role + "': " + rgb.error().message};
            ambient.push_back(
                {std::move(*rgb), f->timestampUs, f->exposureUs, f->sequence, f->source});
        }

        // 4. Collect every following frame while the flash fires.
        std::atomic<std::int64_t> stopAfter{std::numeric_limits<std::int64_t>::max()};
        std::vector<Collector> collectors(cameras_.size());
        std::vector<std::thread> threads;
        for (std::size_t i = 0; i < cameras_.size(); ++i) {
            collectors[i].camera = cameras_[i].camera.get();
            collectors[i].role = cameras_[i].role;
            collectors[i].deadlineUs = deadline;
            collectors[i].frameTimeout = options_.frameTimeout;
            collectors[i].stopAfterUs = &stopAfter;
            threads.emplace_back([&c = collectors[i]] { c.run(); });
        }
        if (options_.syncFlash) {
            std::vector<FrameClock> clocks;
            for (std::size_t i = 0; i < cameras_.size(); ++i)
                clocks.push_back({ambient[i].timestampUs, intervals[i], ambient[i].exposureUs});
            std::int64_t horizon = 0;
            for (auto t : intervals) horizon = std::max(horizon, 4 * t);
            const std::int64_t now = monotonicUs();
            // 2 ms margin for the wake-up; never wait past the capture deadline.
            const std::int64_t width = flash_->width().count();
            const std::int64_t latency = options_.flashLatency.count();
            std::int64_t from = now;
            for (int tries = 0; tries < 4; ++tries) {
                auto at = planFlash(clocks, width, latency, from + 2000,
                                    std::min(deadline, from + horizon));
                if (!at) {
                    spdlog::debug(
                        "capture: no common flash time for the cameras' frame clocks; "
                        "firing at once");
                    break;
                }
                sleepUntilUs(*at);
                const std::int64_t woke = monotonicUs();
                // Woken late (a busy machine) beyond the slack: take the next opportunity
                // rather than light half a frame.
                if (lightsAll(clocks, width, latency, woke)) break;
                from = woke;
            }
        }
        auto pulse = flash_->fire();
        if (pulse)
            stopAfter = pulse->endUs + options_.flashLatency.count();
        else
            stopAfter = std::numeric_limits<std::int64_t>::min();  // stop the collectors
        for (auto& t : threads) t.join();
        if (!pulse) return Error{pulse.error().code, "flash: " + pulse.error().message};
        for (const auto& c : collectors)
            if (c.error) return *c.error;

        // 5. Per camera: the first frame lit through its whole exposure (litByPulse).
        const std::int64_t winStart = pulse->startUs + options_.flashLatency.count();
        const std::int64_t winEnd = pulse->endUs + options_.flashLatency.count();
        std::vector<std::optional<std::size_t>> chosen(cameras_.size());
        std::vector<double> jumps(cameras_.size(), 0.0), lumas(cameras_.size(), 0.0);
        std::vector<double> ambLumas(cameras_.size(), 0.0);
        std::string missed;
        for (std::size_t i = 0; i < cameras_.size(); ++i) {
            ambLumas[i] = meanLuma(ambient[i].image, options_.lumaStep);
            const auto& frames = collectors[i].frames;
            for (std::size_t k = 0; k < frames.size(); ++k) {
                const auto& f = frames[k];
                if (litByPulse(f.timestampUs, f.exposureUs, FlashPulse{winStart, winEnd})) {
                    chosen[i] = k;
                    break;
                }
            }
            std::string why;
            if (!chosen[i]) {
                why = "no frame exposed inside the flash window (" + std::to_string(frames.size()) +
                      " frames looked at)";
            } else {
                lumas[i] = meanLuma(frames[*chosen[i]].image, options_.lumaStep);
                jumps[i] = lumas[i] - ambLumas[i];
                const double relative = jumps[i] / std::max(1.0, ambLumas[i]);
                char buf[160];
                if (jumps[i] < options_.minBrightnessJump) {
                    std::snprintf(buf, sizeof buf, "brightness jump %.1f < %.1f over ambient",
                                  jumps[i], options_.minBrightnessJump);
                    why = buf;
                } else if (relative < options_.minRelativeJump) {
                    std::snprintf(buf, sizeof buf,
                                  "brightness jump %.0f %% < %.0f %% over ambient (luma %.1f)",
                                  100 * relative, 100 * options_.minRelativeJump, ambLumas[i]);
                    why = buf;
                }
            }
            if (!why.empty())
                missed += std::string(missed.empty() ? "" : "; ") + "camera '" + cameras_[i].role +
                          "' missed the flash: " + why;
        }
        if (!missed.empty()) {
            lastMiss = missed;
            continue;
        }

        // 6. The pair.
        CapturePair pair;
        pair.flash = *pulse;
        pair.attempts = attempt;
        pair.startedUs = t0;
        pair.capturedAt = utcTimestamp();
        for (std::size_t i = 0; i < cameras_.size(); ++i) {
            auto& f = collectors[i].frames[*chosen[i]];
            CapturedView v;
            const CameraInfo info = cameras_[i].camera->info();
            v.meta.role = cameras_[i].role;
            v.meta.backend = info.backend;
            v.meta.device = info.device;
            v.meta.model = info.model;
            v.meta.format = info.format;
            v.meta.width = f.image.width;
            v.meta.height = f.image.height;
            v.meta.controls = cameras_[i].camera->controls();
            v.meta.ambientTimestampUs = ambient[i].timestampUs;
            v.meta.ambientSequence = ambient[i].sequence;
            v.meta.ambientSource = ambient[i].source;
            v.meta.timestampUs = f.timestampUs;
            v.meta.exposureUs = f.exposureUs;
            v.meta.sequence = f.sequence;
            v.meta.source = f.source;
            v.meta.ambientLuma = ambLumas[i];
            v.meta.flashLuma = lumas[i];
            v.meta.brightnessJump = jumps[i];
            v.meta.warnings = info.warnings;
            for (const auto& w : warnings)
                if (w.rfind(cameras_[i].role + ":", 0) == 0) v.meta.warnings.push_back(w);
            v.image = std::move(f.image);
            v.ambient = std::move(ambient[i].image);
            if (cameras_[i].role == "front")
                pair.front = std::move(v);
            else if (cameras_[i].role == "profile")
                pair.profile = std::move(v);
            else
                pair.profileAlt = std::move(v);
        }
        pair.finishedUs = monotonicUs();
        return pair;
    }
    return makeError(Errc::NoFlash, lastMiss + " (after " + std::to_string(1 + options_.retries) +
                                        " flash attempt" + (options_.retries ? "s" : "") + ")");
}

// ---- capture.json ------------------------------------------------------------------------

namespace {

nlohmann::json controlsJson(const Controls& c) {
    nlohmann::json j = nlohmann::json::object();
    if (c.autoExposure) j["auto_exposure"] = *c.autoExposure;
    if (c.exposureUs) j["exposure_us"] = *c.exposureUs;
    if (c.analogueGain) j["analogue_gain"] = *c.analogueGain;
    if (c.autoWhiteBalance) j["auto_white_balance"] = *c.autoWhiteBalance;
    if (c.colourTemperatureK) j["colour_temperature_k"] = *c.colourTemperatureK;
    if (c.redGain) j["red_gain"] = *c.redGain;
    if (c.blueGain) j["blue_gain"] = *c.blueGain;
    return j;
}

nlohmann::json viewJson(const CapturedView& v, const std::string& image,
                        const std::string& ambient) {
    const ViewMetadata& m = v.meta;
    nlohmann::json j{{"image", image},
                     {"ambient", ambient},
                     {"backend", m.backend},
                     {"device", m.device},
                     {"model", m.model},
                     {"format", m.format},
                     {"width", m.width},
                     {"height", m.height},
                     {"controls", controlsJson(m.controls)},
                     {"timestamp_us", m.timestampUs},
                     {"exposure_us", m.exposureUs},
                     {"sequence", m.sequence},
                     {"ambient_timestamp_us", m.ambientTimestampUs},
                     {"ambient_sequence", m.ambientSequence},
                     {"ambient_luma", m.ambientLuma},
                     {"flash_luma", m.flashLuma},
                     {"brightness_jump", m.brightnessJump},
                     {"warnings", m.warnings}};
    if (!m.source.empty()) j["source"] = m.source;
    if (!m.ambientSource.empty()) j["ambient_source"] = m.ambientSource;
    return j;
}

}  // namespace

Result<void> writeCapture(const std::string& dir, const CapturePair& pair) {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) return makeError(Errc::IoError, "cannot create " + dir + ": " + ec.message());
    nlohmann::json views = nlohmann::json::object();
    auto write = [&](const CapturedView& v, const std::string& role) -> Result<void> {
        const std::string image = role + ".png", ambient = role + "_ambient.png";
        if (auto r = pipeline::core::writeImage((fs::path(dir) / image).string(), v.image); !r)
            return r;
        if (auto r = pipeline::core::writeImage((fs::path(dir) / ambient).string(), v.ambient); !r)
            return r;
        views[role] = viewJson(v, image, ambient);
        return {};
    };
    if (auto r = write(pair.front, "front"); !r) return r;
    if (auto r = write(pair.profile, "profile"); !r) return r;
    if (pair.profileAlt)
        if (auto r = write(*pair.profileAlt, "profile_alt"); !r) return r;
    nlohmann::json j{{"format", "headbooth-capture/1"},
                     {"captured_at", pair.capturedAt},
                     {"attempts", pair.attempts},
                     {"flash", {{"start_us", pair.flash.startUs}, {"end_us", pair.flash.endUs}}},
                     {"duration_ms", (pair.finishedUs - pair.startedUs) / 1000.0},
                     {"views", views}};
    // Written last and atomically (temp, fsync, rename): its presence means the images are there.
    const fs::path final = fs::path(dir) / "capture.json";
    const fs::path tmp = fs::path(dir) / ".capture.json.tmp";
    {
        std::ofstream out(tmp);
        out << j.dump(2) << "\n";
        if (!out) return makeError(Errc::IoError, "cannot write " + tmp.string());
    }
    if (const int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC); fd >= 0) {
        ::fsync(fd);
        ::close(fd);
    }
    fs::rename(tmp, final, ec);
    if (ec) return makeError(Errc::IoError, "cannot rename " + tmp.string() + ": " + ec.message());
    return {};
}

}  // namespace headbooth::capture
