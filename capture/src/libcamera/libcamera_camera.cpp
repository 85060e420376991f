// libcamera backend, libcamera 0.0.3 API (Debian 12).
#include "headbooth/capture/libcamera_camera.h"

#include <libcamera/libcamera.h>
#include <sys/mman.h>

#include <spdlog/spdlog.h>
#include <algorithm>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <map>
#include <mutex>

#include "headbooth/capture/clock.h"

namespace headbooth::capture {

namespace lc = libcamera;

bool libcameraAvailable() {
    return true;
}

namespace {

/// libcamera allows one CameraManager per process: share it while anyone uses it.
std::shared_ptr<lc::CameraManager> sharedManager(std::string* error) {
    static std::mutex mutex;
    static std::weak_ptr<lc::CameraManager> weak;
    std::lock_guard lock(mutex);
    if (auto m = weak.lock()) return m;
    // libcamera logs every pipeline handler probe at INFO; keep operators' terminals readable.
    // libcamera reads LIBCAMERA_LOG_LEVELS when its logger starts; categories made later (the
    // IPA manager's) are not reached by logSetLevel(), so set the default through the variable.
    if (!std::getenv("LIBCAMERA_LOG_LEVELS")) {
        ::setenv("LIBCAMERA_LOG_LEVELS", "*:ERROR", 0);
        lc::logSetLevel("*", "ERROR");
    }
    std::shared_ptr<lc::CameraManager> m(new lc::CameraManager, [](lc::CameraManager* cm) {
        cm->stop();
        delete cm;
    });
    if (const int rc = m->start(); rc < 0) {
        if (error)
            *error = "libcamera camera manager failed to start (error " + std::to_string(rc) + ")";
        return nullptr;
    }
    weak = m;
    return m;
}

std::string propertyModel(const lc::Camera& cam) {
    if (auto model = cam.properties().get(lc::properties::Model)) return *model;
    return "";
}

std::string propertyLocation(const lc::Camera& cam) {
    if (auto loc = cam.properties().get(lc::properties::Location)) {
        switch (*loc) {
            case lc::properties::CameraLocationFront:
                return "front";
            case lc::properties::CameraLocationBack:
                return "back";
            case lc::properties::CameraLocationExternal:
                return "external";
            default:
                break;
        }
    }
    return "";
}

class LibcameraCamera final : public Camera {
  public:
    explicit LibcameraCamera(LibcameraOptions options) : options_(std::move(options)) {
        info_.backend = "libcamera";
        info_.device = options_.camera;
    }
    ~LibcameraCamera() override { close(); }

    Result<void> open() override {
        if (camera_) return {};
        std::string err;
        manager_ = sharedManager(&err);
        if (!manager_) return makeError(Errc::IoError, err);
        const auto cams = manager_->cameras();
        const std::string& want = options_.camera;
        std::shared_ptr<lc::Camera> cam;
        const bool numeric = !want.empty() && std::all_of(want.begin(), want.end(), ::isdigit);
        if (numeric && std::stoul(want) < cams.size()) cam = cams[std::stoul(want)];
        if (!cam) cam = manager_->get(want);
        if (!cam)
            return makeError(Errc::NoDevice, "libcamera camera '" + want + "' not found (" +
                                                 std::to_string(cams.size()) +
                                                 " camera(s) present)");
        if (cam->acquire() < 0)
            return makeError(Errc::Busy,
                             "libcamera camera " + cam->id() + " is in use by another process");
        camera_ = cam;
        info_.device = cam->id();
        info_.model = propertyModel(*cam);
        info_.warnings.clear();

        config_ = cam->generateConfiguration({lc::StreamRole::StillCapture});
        if (!config_ || config_->empty()) {
            close();
            return makeError(Errc::Unsupported, cam->id() + " has no still-capture stream");
        }
        lc::StreamConfiguration& sc = config_->at(0);
        sc.size =
            lc::Size(static_cast<unsigned>(options_.width), static_cast<unsigned>(options_.height));
        const bool yuyv = options_.format == "yuyv";
        if (!yuyv && options_.format != "bgr") {
            close();
            return makeError(Errc::BadInput,
                             "libcamera format '" + options_.format + "' unknown (bgr or yuyv)");
        }
        sc.pixelFormat = yuyv ? lc::formats::YUYV : lc::formats::RGB888;
        sc.bufferCount = static_cast<unsigned>(std::max(2, options_.buffers));
        const auto status = config_->validate();
        if (status == lc::CameraConfiguration::Invalid) {
            close();
            return makeError(Errc::Unsupported, cam->id() + " rejects the stream configuration");
        }
        if (status == lc::CameraConfiguration::Adjusted) {
            info_.warnings.push_back(cam->id() + ": asked " + std::to_string(options_.width) + "x" +
                                     std::to_string(options_.height) + " " +
                                     (yuyv ? "YUYV" : "RGB888") + ", using " + sc.toString());
            spdlog::warn("capture: {}", info_.warnings.back());
        }
        if (sc.pixelFormat != lc::formats::RGB888 && sc.pixelFormat != lc::formats::YUYV) {
            close();
            return makeError(Errc::Unsupported, cam->id() + " offers " + sc.pixelFormat.toString() +
                                                    " only; need RGB888 or YUYV");
        }
        if (cam->configure(config_.get()) < 0) {
            close();
            return makeError(Errc::IoError, "cannot configure " + cam->id());
        }
        stream_ = sc.stream();
        format_ = sc.pixelFormat == lc::formats::YUYV ? PixelFormat::YUYV : PixelFormat::BGR24;
        width_ = static_cast<int>(sc.size.width);
        height_ = static_cast<int>(sc.size.height);
        stride_ = static_cast<int>(sc.stride);
        info_.width = width_;
        info_.height = height_;
        info_.format = sc.toString();

        allocator_ = std::make_unique<lc::FrameBufferAllocator>(cam);
        if (allocator_->allocate(stream_) < 0) {
            close();
            return makeError(Errc::IoError, "cannot allocate buffers on " + cam->id());
        }
        for (const auto& buffer : allocator_->buffers(stream_)) {
            const lc::FrameBuffer::Plane& plane = buffer->planes()[0];
            const std::size_t len = plane.offset + plane.length;
            void* addr = ::mmap(nullptr, len, PROT_READ, MAP_SHARED, plane.fd.get(), 0);
            if (addr == MAP_FAILED) {
                close();
                return makeError(Errc::IoError, "cannot map a libcamera buffer of " + cam->id());
            }
            maps_[buffer.get()] = {static_cast<const std::uint8_t*>(addr) + plane.offset, len,
                                   addr};
            std::unique_ptr<lc::Request> req = cam->createRequest(requests_.size());
            if (!req || req->addBuffer(stream_, buffer.get()) < 0) {
                close();
                return makeError(Errc::IoError, "cannot create a request on " + cam->id());
            }
            requests_.push_back(std::move(req));
        }
        cam->requestCompleted.connect(this, &LibcameraCamera::onRequestCompleted);
        cam->disconnected.connect(this, &LibcameraCamera::onDisconnected);
        return {};
    }

    Result<void> start() override {
        if (auto r = open(); !r) return r;
        if (running_) return {};
        lc::ControlList initial = pending_;
        pending_.clear();
        if (camera_->start(&initial) < 0)
            return makeError(Errc::IoError, "cannot start " + camera_->id());
        running_ = true;
        lastFrameUs_ = monotonicUs();
        for (auto& req : requests_) {
            req->reuse(lc::Request::ReuseBuffers);
            if (camera_->queueRequest(req.get()) < 0) {
                stop();
                return makeError(Errc::IoError, "cannot queue a request on " + camera_->id());
            }
        }
        return {};
    }

    Result<Frame> grab(std::chrono::milliseconds timeout, GrabMode mode) override {
        if (!running_) {
            if (disconnected_) {
                // Try to come back: the camera may have been re-plugged.
                close();
                disconnected_ = false;
                if (auto r = start(); !r)
                    return makeError(Errc::Disconnected, "libcamera camera " + options_.camera +
                                                             " is gone: " + r.error().message);
            } else {
                return makeError(Errc::BadInput, "grab() before start()");
            }
        }
        const auto wait = timeout;
        std::unique_lock lock(mutex_);
        if (!cv_.wait_for(lock, wait, [&] { return !completed_.empty() || disconnected_; })) {
            lock.unlock();
            if (monotonicUs() - lastFrameUs_ >= options_.requestTimeout.count() * 1000) {
                // The pipeline stopped completing requests: restart it (rpicam-apps does this too).
                spdlog::warn("capture: {} completed no request in {} ms; restarting", camera_->id(),
                             wait.count());
                stop();
                if (auto r = start(); !r) return r.error();
            }
            return makeError(Errc::Timeout, "no frame from libcamera camera " + camera_->id() +
                                                " within " + std::to_string(wait.count()) + " ms");
        }
        if (disconnected_) {
            lock.unlock();
            running_ = false;
            return makeError(Errc::Disconnected,
                             "libcamera camera " + info_.device + " disconnected");
        }
        std::vector<lc::Request*> take(completed_.begin(), completed_.end());
        completed_.clear();
        lock.unlock();
        lc::Request* chosen = mode == GrabMode::Newest ? take.back() : take.front();
        if (mode == GrabMode::Next) {
            lock.lock();
            completed_.insert(completed_.begin(), take.begin() + 1, take.end());
            lock.unlock();
        }
        Frame frame = toFrame(chosen);
        for (lc::Request* r : take)
            if (r == chosen || mode == GrabMode::Newest) requeue(r);
        if (frame.empty()) return makeError(Errc::BadFrame, "libcamera returned a failed frame");
        lastFrameUs_ = monotonicUs();
        return frame;
    }

    Result<void> setControls(const Controls& c) override {
        Controls supported = c;
        supported.colourTemperatureK.reset();  // rejected below: not remembered as applied
        controls_.mergeFrom(supported);
        std::lock_guard lock(mutex_);
        if (c.autoExposure) {
            pending_.set(lc::controls::AeEnable, *c.autoExposure);
            if (!*c.autoExposure) {
                // Lock at what the AE loop reached (last frame's metadata) unless told otherwise.
                const std::int64_t exp = c.exposureUs ? *c.exposureUs : lastExposureUs_;
                const double gain = c.analogueGain ? *c.analogueGain : lastGain_;
                if (exp > 0) {
                    pending_.set(lc::controls::ExposureTime, static_cast<std::int32_t>(exp));
                    controls_.exposureUs = exp;
                }
                if (gain > 0) {
                    pending_.set(lc::controls::AnalogueGain, static_cast<float>(gain));
                    controls_.analogueGain = gain;
                }
            }
        } else {
            if (c.exposureUs)
                pending_.set(lc::controls::ExposureTime, static_cast<std::int32_t>(*c.exposureUs));
            if (c.analogueGain)
                pending_.set(lc::controls::AnalogueGain, static_cast<float>(*c.analogueGain));
        }
        if (c.autoWhiteBalance) pending_.set(lc::controls::AwbEnable, *c.autoWhiteBalance);
        if ((c.autoWhiteBalance && !*c.autoWhiteBalance) || c.redGain || c.blueGain) {
            const float r = static_cast<float>(c.redGain ? *c.redGain : lastRed_);
            const float b = static_cast<float>(c.blueGain ? *c.blueGain : lastBlue_);
            if (r > 0 && b > 0) {
                pending_.set(lc::controls::ColourGains, lc::Span<const float, 2>({r, b}));
                controls_.redGain = r;
                controls_.blueGain = b;
            }
        }
        if (c.colourTemperatureK)
            return makeError(Errc::Unsupported,
                             "libcamera 0.0.3 has no colour-temperature control; give "
                             "red/blue gains instead");
        return {};
    }

    Controls controls() const override { return controls_; }

    void stop() override {
        if (!camera_ || !running_) return;
        camera_->stop();  // completes outstanding requests as cancelled
        running_ = false;
        std::lock_guard lock(mutex_);
        completed_.clear();
    }

    void close() override {
        stop();
        if (camera_) {
            camera_->requestCompleted.disconnect(this);
            camera_->disconnected.disconnect(this);
        }
        requests_.clear();
        for (auto& [buf, m] : maps_) ::munmap(m.base, m.length);
        maps_.clear();
        if (allocator_ && stream_) allocator_->free(stream_);
        allocator_.reset();
        config_.reset();
        if (camera_) camera_->release();
        camera_.reset();
        stream_ = nullptr;
    }

    CameraInfo info() const override { return info_; }

  private:
    struct Mapping {
        const std::uint8_t* data;
        std::size_t length;
        void* base;
    };

    void onRequestCompleted(lc::Request* request) {
        if (request->status() == lc::Request::RequestCancelled) return;
        {
            std::lock_guard lock(mutex_);
            completed_.push_back(request);
        }
        cv_.notify_one();
    }
    void onDisconnected() {
        {
            std::lock_guard lock(mutex_);
            disconnected_ = true;
        }
        cv_.notify_one();
    }

    void requeue(lc::Request* r) {
        if (!running_) return;
        r->reuse(lc::Request::ReuseBuffers);
        {
            std::lock_guard lock(mutex_);
            if (!pending_.empty()) {
                r->controls().merge(pending_);
                pending_.clear();
            }
        }
        camera_->queueRequest(r);
    }

    Frame toFrame(lc::Request* r) {
        auto it = r->buffers().find(stream_);
        if (it == r->buffers().end()) return Frame();
        lc::FrameBuffer* buffer = it->second;
        const auto& md = buffer->metadata();
        if (md.status != lc::FrameMetadata::FrameSuccess) return Frame();
        const Mapping& m = maps_.at(buffer);
        const std::size_t used = md.planes()[0].bytesused;
        const int bpp = format_ == PixelFormat::YUYV ? 2 : 3;
        std::vector<std::uint8_t> pixels(static_cast<std::size_t>(width_) * height_ * bpp);
        if (used < static_cast<std::size_t>(stride_) * (height_ - 1) + width_ * bpp) return Frame();
        for (int y = 0; y < height_; ++y)
            std::copy_n(m.data + static_cast<std::size_t>(y) * stride_, width_ * bpp,
                        pixels.data() + static_cast<std::size_t>(y) * width_ * bpp);
        Frame f(width_, height_, format_, std::move(pixels));
        const lc::ControlList& meta = r->metadata();
        // SensorTimestamp: start of exposure of the first line, CLOCK_MONOTONIC ns.
        const auto ts = meta.get(lc::controls::SensorTimestamp);
        f.timestampUs = ts ? *ts / 1000 : static_cast<std::int64_t>(md.timestamp / 1000);
        if (auto e = meta.get(lc::controls::ExposureTime)) {
            f.exposureUs = *e;
            lastExposureUs_ = *e;
        }
        if (auto g = meta.get(lc::controls::AnalogueGain)) lastGain_ = *g;
        if (auto cg = meta.get(lc::controls::ColourGains)) {
            lastRed_ = (*cg)[0];
            lastBlue_ = (*cg)[1];
        }
        f.sequence = md.sequence;
        return f;
    }

    LibcameraOptions options_;
    CameraInfo info_;
    Controls controls_;
    std::shared_ptr<lc::CameraManager> manager_;
    std::shared_ptr<lc::Camera> camera_;
    std::unique_ptr<lc::CameraConfiguration> config_;
    std::unique_ptr<lc::FrameBufferAllocator> allocator_;
    lc::Stream* stream_ = nullptr;
    std::vector<std::unique_ptr<lc::Request>> requests_;
    std::map<const lc::FrameBuffer*, Mapping> maps_;
    PixelFormat format_ = PixelFormat::BGR24;
    int width_ = 0, height_ = 0, stride_ = 0;
    bool running_ = false;

    std::mutex mutex_;
    std::condition_variable cv_;
    std::deque<lc::Request*> completed_;
    bool disconnected_ = false;
    lc::ControlList pending_{lc::controls::controls};
    std::int64_t lastExposureUs_ = 0, lastFrameUs_ = 0;
    double lastGain_ = 0, lastRed_ = 0, lastBlue_ = 0;
};

}  // namespace

Result<std::vector<LibcameraCameraInfo>> listLibcameraCameras() {
    std::string err;
    auto m = sharedManager(&err);
    if (!m) return makeError(Errc::IoError, err);
    std::vector<LibcameraCameraInfo> out;
    for (const auto& cam : m->cameras()) {
        LibcameraCameraInfo info;
        info.id = cam->id();
        info.model = propertyModel(*cam);
        info.location = propertyLocation(*cam);
        if (auto cfg = cam->generateConfiguration({lc::StreamRole::StillCapture});
            cfg && !cfg->empty()) {
            const lc::StreamFormats& formats = cfg->at(0).formats();
            for (const lc::PixelFormat& pf : formats.pixelformats()) {
                std::vector<std::pair<int, int>> sizes;
                for (const lc::Size& s : formats.sizes(pf))
                    sizes.emplace_back(static_cast<int>(s.width), static_cast<int>(s.height));
                info.formats.emplace_back(pf.toString(), std::move(sizes));
            }
        }
        out.push_back(std::move(info));
    }
    return out;
}

Result<std::unique_ptr<Camera>> makeLibcameraCamera(LibcameraOptions options) {
    return std::unique_ptr<Camera>(std::make_unique<LibcameraCamera>(std::move(options)));
}

}  // namespace headbooth::capture
