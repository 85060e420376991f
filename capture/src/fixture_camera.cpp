#include "headbooth/capture/fixture_camera.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "headbooth/capture/clock.h"

namespace headbooth::capture {

namespace fs = std::filesystem;
using pipeline::core::Image8;

namespace {
constexpr std::int64_t kReadoutUs = 500;  // a frame is "delivered" this long after exposure end

Error badManifest(const std::string& file, const std::string& what) {
    return makeError(Errc::BadInput, file + ": " + what);
}
}  // namespace

Result<SequenceManifest> readSequence(const std::string& dir, std::int64_t defaultIntervalUs) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        return makeError(Errc::NoDevice, "fixture directory '" + dir + "' not found");
    SequenceManifest m;
    const fs::path manifestPath = fs::path(dir) / "manifest.json";
    if (!fs::exists(manifestPath, ec)) {
        // Any directory of images: ambient frames in name order.
        std::vector<std::string> files;
        for (const auto& e : fs::directory_iterator(dir, ec)) {
            std::string ext = e.path().extension().string();
            std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
            if (e.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".jpeg"))
                files.push_back(e.path().string());
        }
        std::sort(files.begin(), files.end());
        if (files.empty())
            return makeError(Errc::BadInput, "fixture directory '" + dir +
                                                 "' has no manifest.json and no "
                                                 ".png/.jpg images");
        m.camera = fs::path(dir).filename().string();
        m.frameIntervalUs = defaultIntervalUs;
        for (std::size_t i = 0; i < files.size(); ++i)
            m.frames.push_back(
                {files[i], static_cast<std::int64_t>(i) * defaultIntervalUs, 0, false});
        return m;
    }
    const std::string file = manifestPath.string();
    std::ifstream in(file);
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(in);
    } catch (const std::exception& e) {
        return badManifest(file, std::string("not valid JSON: ") + e.what());
    }
    try {
        if (!j.is_object()) return badManifest(file, "top level is not an object");
        if (j.value("format", std::string()) != "headbooth-sequence/1")
            return badManifest(file, "key 'format' must be \"headbooth-sequence/1\"");
        m.camera = j.value("camera", std::string());
        m.width = j.value("width", 0);
        m.height = j.value("height", 0);
        m.frameIntervalUs = j.value("frame_interval_us", std::int64_t{33333});
        if (m.frameIntervalUs <= 0) return badManifest(file, "key 'frame_interval_us' must be > 0");
        if (!j.contains("frames") || !j["frames"].is_array() || j["frames"].empty())
            return badManifest(file, "key 'frames' must be a non-empty array");
        const auto& frames = j["frames"];
        for (std::size_t i = 0; i < frames.size(); ++i) {
            const auto& f = frames[i];
            const std::string where = "frames[" + std::to_string(i) + "]";
            if (!f.is_object() || !f.contains("file") || !f["file"].is_string())
                return badManifest(file, where + ".file missing");
            SequenceFrame sf;
            sf.file = (fs::path(dir) / f["file"].get<std::string>()).string();
            if (!fs::exists(sf.file, ec))
                return badManifest(file, where + ".file: " + sf.file + " not found");
            sf.timestampUs =
                f.value("timestamp_us", static_cast<std::int64_t>(i) * m.frameIntervalUs);
            sf.exposureUs = f.value("exposure_us", std::int64_t{0});
            sf.flash = f.value("flash", false);
            if (sf.exposureUs < 0) return badManifest(file, where + ".exposure_us is negative");
            if (i > 0 && sf.timestampUs <= m.frames.back().timestampUs)
                return badManifest(file, where + ".timestamp_us does not increase");
            if (sf.flash) {
                if (m.flashIndex >= 0)
                    return badManifest(file, where + " is a second flash frame (one expected)");
                m.flashIndex = static_cast<int>(i);
            }
            m.frames.push_back(std::move(sf));
        }
    } catch (const nlohmann::json::exception& e) {
        return badManifest(file, std::string("wrong type: ") + e.what());
    }
    return m;
}

FixtureCamera::FixtureCamera(FixtureOptions options, std::shared_ptr<FlashTimeline> timeline)
    : options_(std::move(options)), timeline_(std::move(timeline)) {
    info_.backend = "fixture";
    info_.device = options_.path;
}

Result<void> FixtureCamera::open() {
    if (open_) return {};
    const std::int64_t defaultInterval =
        options_.fps > 0 ? static_cast<std::int64_t>(1e6 / options_.fps) : 33333;
    std::string dir = options_.path;
    std::error_code ec;
    if (!options_.camera.empty() && !fs::exists(fs::path(dir) / "manifest.json", ec) &&
        fs::is_directory(fs::path(dir) / "sequence" / options_.camera, ec))
        dir = (fs::path(dir) / "sequence" / options_.camera).string();
    info_.device = dir;
    auto m = readSequence(dir, defaultInterval);
    if (!m) return m.error();
    manifest_ = std::move(*m);
    intervalUs_ = options_.fps > 0 ? defaultInterval : manifest_.frameIntervalUs;
    ambient_.clear();
    const int n = static_cast<int>(manifest_.frames.size());
    for (int i = 0; i < n; ++i)
        if (!manifest_.frames[i].flash && (manifest_.flashIndex < 0 || i < manifest_.flashIndex))
            ambient_.push_back(i);
    if (ambient_.empty())
        for (int i = 0; i < n; ++i)
            if (!manifest_.frames[i].flash) ambient_.push_back(i);
    cache_.clear();
    auto first = load(0);
    if (!first) return first.error();
    if (manifest_.width == 0) {
        manifest_.width = (*first)->width;
        manifest_.height = (*first)->height;
    }
    info_.model =
        "recorded sequence" + (manifest_.camera.empty() ? "" : " '" + manifest_.camera + "'");
    info_.width = manifest_.width;
    info_.height = manifest_.height;
    info_.format = "RGB24 " + std::to_string(info_.width) + "x" + std::to_string(info_.height);
    delivered_ = 0;
    corrupt_ = 0;
    stalled_ = options_.stallAfterFrames == 0;
    disconnected_ = options_.disconnectAfterFrames == 0;
    open_ = true;
    return {};
}

Result<std::shared_ptr<const Image8>> FixtureCamera::load(int index) {
    if (auto it = cache_.find(index); it != cache_.end()) return it->second;
    const std::string& file = manifest_.frames.at(index).file;
    auto img = pipeline::core::readImage(file);
    if (!img)
        return makeError(Errc::BadFrame, "fixture frame " + file + ": " + img.error().message);
    if (manifest_.width > 0 && (img->width != manifest_.width || img->height != manifest_.height))
        return makeError(Errc::BadFrame, "fixture frame " + file + " is " +
                                             std::to_string(img->width) + "x" +
                                             std::to_string(img->height) + ", manifest says " +
                                             std::to_string(manifest_.width) + "x" +
                                             std::to_string(manifest_.height));
    auto shared = std::make_shared<const Image8>(std::move(*img));
    cache_[index] = shared;
    return shared;
}

Result<void> FixtureCamera::start() {
    if (auto r = open(); !r) return r;
    if (started_) return {};
    // The replayed sensor's frame clock is the recording's: the first slot starts at the first
    // time, from now on, whose phase (modulo the replay period) is that of the recorded first
    // frame. Sequences recorded together keep their recorded phase to each other however long
    // opening or starting each camera took, as two free-running sensors keep theirs whenever a
    // program starts reading them; a frame's timestamp is when it was exposed, never when this
    // process got round to it.
    t0_ = nextOnGrid(monotonicUs(), manifest_.frames.front().timestampUs, replayPeriodUs());
    last_ = -1;
    started_ = true;
    return {};
}

void FixtureCamera::stop() {
    started_ = false;
}

void FixtureCamera::close() {
    started_ = false;
    open_ = false;
    cache_.clear();
}

Result<void> FixtureCamera::setControls(const Controls& c) {
    // Recorded frames have fixed exposure; keep what was asked so metadata shows it.
    controls_.mergeFrom(c);
    return {};
}

static bool replayMode(const FixtureOptions& o, const std::shared_ptr<FlashTimeline>& t) {
    return !(t && o.followFlash);
}

std::int64_t nextOnGrid(std::int64_t nowUs, std::int64_t phaseUs, std::int64_t periodUs) {
    if (periodUs <= 0) return nowUs;
    const std::int64_t rem = ((phaseUs - nowUs) % periodUs + periodUs) % periodUs;
    return nowUs + rem;
}

bool FixtureCamera::evenlyPaced() const {
    return !replayMode(options_, timeline_) || options_.fps > 0;
}

std::int64_t FixtureCamera::replayPeriodUs() const {
    if (evenlyPaced()) return intervalUs_;
    // Plain replay at the recorded timestamps, looping with one interval between passes.
    const auto& f = manifest_.frames;
    return f.back().timestampUs - f.front().timestampUs + intervalUs_;
}

std::int64_t FixtureCamera::slotStartUs(std::int64_t k) const {
    if (evenlyPaced()) return t0_ + k * intervalUs_;
    const auto& f = manifest_.frames;
    const std::int64_t n = static_cast<std::int64_t>(f.size());
    return t0_ + (k / n) * replayPeriodUs() + (f[k % n].timestampUs - f.front().timestampUs);
}

int FixtureCamera::slotFrameIndex(std::int64_t k, const std::vector<FlashPulse>& pulses) const {
    const int n = static_cast<int>(manifest_.frames.size());
    if (replayMode(options_, timeline_)) return static_cast<int>(k % n);
    if (manifest_.flashIndex >= 0 && !options_.dropFlashFrame) {
        const std::int64_t s = slotStartUs(k);
        const std::int64_t e = manifest_.frames[manifest_.flashIndex].exposureUs;
        for (const FlashPulse& p : pulses) {
            // The first slot lit by the pulse shows the flash frame: the slot the pulse starts
            // in (short pulse inside its exposure) or the next one (long pulse around it).
            const std::int64_t k1 = (p.startUs - t0_) >= 0 ? (p.startUs - t0_) / intervalUs_ : -1;
            std::int64_t first = -1;
            if (k1 >= 0 && litByPulse(slotStartUs(k1), e, p))
                first = k1;
            else if (litByPulse(slotStartUs(k1 + 1), e, p))
                first = k1 + 1;
            if (k == first && litByPulse(s, e, p)) return manifest_.flashIndex;
        }
    }
    if (ambient_.empty()) return manifest_.flashIndex >= 0 ? manifest_.flashIndex : 0;
    return ambient_[static_cast<std::size_t>(k % static_cast<std::int64_t>(ambient_.size()))];
}

Result<Frame> FixtureCamera::grab(std::chrono::milliseconds timeout, GrabMode mode) {
    if (!started_) return makeError(Errc::BadInput, "grab() before start()");
    const std::int64_t deadline = monotonicUs() + timeout.count() * 1000;
    auto exposureOf = [&](std::int64_t k) {
        // The content is not known before the slot is evaluated; exposures within one sequence
        // are equal in practice, so the ambient frame's exposure times delivery.
        const int idx = ambient_.empty() ? 0
                                         : ambient_[static_cast<std::size_t>(
                                               k % static_cast<std::int64_t>(ambient_.size()))];
        return replayMode(options_, timeline_)
                   ? manifest_
                         .frames[static_cast<std::size_t>(
                             k % static_cast<std::int64_t>(manifest_.frames.size()))]
                         .exposureUs
                   : manifest_.frames[idx].exposureUs;
    };
    auto available = [&](std::int64_t k) { return slotStartUs(k) + exposureOf(k) + kReadoutUs; };
    for (;;) {
        if (disconnected_)
            return makeError(Errc::Disconnected,
                             "fixture camera " + info_.device + " disconnected (injected fault)");
        if (stalled_) {
            sleepUntilUs(deadline);
            return makeError(Errc::Timeout, "no frame from " + info_.device + " within " +
                                                std::to_string(timeout.count()) +
                                                " ms (injected stall)");
        }
        const std::int64_t now = monotonicUs();
        std::int64_t latest = last_;
        while (available(latest + 1) <= now) ++latest;
        if (latest <= last_) {
            const std::int64_t wake = available(last_ + 1);
            if (wake > deadline) {
                sleepUntilUs(deadline);
                return makeError(Errc::Timeout, "no frame from " + info_.device + " within " +
                                                    std::to_string(timeout.count()) + " ms");
            }
            sleepUntilUs(wake);
            continue;
        }
        const std::int64_t k =
            mode == GrabMode::Newest
                ? latest
                : std::max(last_ + 1, latest - std::max(1, options_.buffers) + 1);
        last_ = k;
        const int idx =
            slotFrameIndex(k, timeline_ ? timeline_->pulses() : std::vector<FlashPulse>{});
        const bool corruptSlot = options_.corruptEvery > 0 && (k + 1) % options_.corruptEvery == 0;
        if (corruptSlot || std::find(options_.corruptFrames.begin(), options_.corruptFrames.end(),
                                     idx) != options_.corruptFrames.end()) {
            ++corrupt_;  // a corrupt frame is skipped, as the V4L2 backend skips broken MJPEG
            continue;
        }
        auto img = load(idx);
        if (!img) return img.error();
        const Image8& im = **img;
        Frame frame(im.width, im.height, PixelFormat::RGB24,
                    std::vector<std::uint8_t>(im.data.begin(), im.data.end()));
        frame.timestampUs = slotStartUs(k);
        frame.exposureUs = manifest_.frames[idx].exposureUs;
        frame.sequence = static_cast<std::uint64_t>(k);
        frame.source = manifest_.frames[idx].file;
        ++delivered_;
        if (options_.stallAfterFrames >= 0 && delivered_ >= options_.stallAfterFrames)
            stalled_ = true;
        if (options_.disconnectAfterFrames >= 0 && delivered_ >= options_.disconnectAfterFrames)
            disconnected_ = true;
        return frame;
    }
}

}  // namespace headbooth::capture
