#include "headbooth/capture/camera.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <thread>

#include "convert.h"
#include "headbooth/capture/clock.h"

namespace headbooth::capture {

void Controls::mergeFrom(const Controls& o) {
    auto take = [](auto& dst, const auto& src) {
        if (src) dst = src;
    };
    take(autoExposure, o.autoExposure);
    take(exposureUs, o.exposureUs);
    take(analogueGain, o.analogueGain);
    take(autoWhiteBalance, o.autoWhiteBalance);
    take(colourTemperatureK, o.colourTemperatureK);
    take(redGain, o.redGain);
    take(blueGain, o.blueGain);
}

Errc errcFromErrno(int err) {
    switch (err) {
        case ENOENT:
        case ENXIO:
            return Errc::NoDevice;
        case ENODEV:
            return Errc::Disconnected;
        case EBUSY:
            return Errc::Busy;
        case ETIMEDOUT:
        case EAGAIN:
            return Errc::Timeout;
        case EINVAL:
        case ENOTTY:
            return Errc::Unsupported;
        default:
            return Errc::IoError;
    }
}

void sleepUntilUs(std::int64_t us) {
    const std::int64_t now = monotonicUs();
    if (us > now) std::this_thread::sleep_for(std::chrono::microseconds(us - now));
}

const char* pixelFormatName(PixelFormat f) {
    switch (f) {
        case PixelFormat::BGR24:
            return "BGR24";
        case PixelFormat::RGB24:
            return "RGB24";
        case PixelFormat::GREY:
            return "GREY";
        case PixelFormat::YUYV:
            return "YUYV";
    }
    return "?";
}

Frame::Frame(int width, int height, PixelFormat format, std::vector<std::uint8_t> pixels)
    : width_(width), height_(height), format_(format), owned_(std::move(pixels)) {
    stride_ = width * (format == PixelFormat::GREY ? 1 : format == PixelFormat::YUYV ? 2 : 3);
    data_ = owned_.data();
    size_ = owned_.size();
}

Frame::Frame(int width, int height, PixelFormat format, int stride, const std::uint8_t* data,
             std::size_t size, std::shared_ptr<const void> keepAlive, std::function<void()> release)
    : width_(width),
      height_(height),
      stride_(stride),
      format_(format),
      data_(data),
      size_(size),
      keepAlive_(std::move(keepAlive)),
      release_(std::move(release)) {}

Frame::Frame(Frame&& o) noexcept {
    *this = std::move(o);
}

Frame& Frame::operator=(Frame&& o) noexcept {
    if (this == &o) return *this;
    reset();
    timestampUs = o.timestampUs;
    exposureUs = o.exposureUs;
    sequence = o.sequence;
    source = std::move(o.source);
    width_ = o.width_;
    height_ = o.height_;
    stride_ = o.stride_;
    format_ = o.format_;
    size_ = o.size_;
    const bool ownedData = o.data_ != nullptr && o.data_ == o.owned_.data();
    owned_ = std::move(o.owned_);
    data_ = ownedData ? owned_.data() : o.data_;
    keepAlive_ = std::move(o.keepAlive_);
    release_ = std::move(o.release_);
    o.release_ = nullptr;
    o.data_ = nullptr;
    o.size_ = 0;
    return *this;
}

Frame::~Frame() {
    reset();
}

void Frame::reset() {
    if (release_) {
        auto release = std::move(release_);
        release_ = nullptr;
        release();
    }
    keepAlive_.reset();
    owned_.clear();
    data_ = nullptr;
    size_ = 0;
}

Result<pipeline::core::Image8> frameToRgb(const Frame& frame) {
    if (frame.empty() || frame.width() <= 0 || frame.height() <= 0)
        return makeError(Errc::BadFrame, "empty frame");
    const int w = frame.width(), h = frame.height();
    const int bpp = frame.format() == PixelFormat::GREY   ? 1
                    : frame.format() == PixelFormat::YUYV ? 2
                                                          : 3;
    if (frame.stride() < w * bpp ||
        frame.size() < static_cast<std::size_t>(frame.stride()) * (h - 1) + w * bpp)
        return makeError(Errc::BadFrame, "frame buffer of " + std::to_string(frame.size()) +
                                             " bytes is too small for " + std::to_string(w) + "x" +
                                             std::to_string(h) + " " +
                                             pixelFormatName(frame.format()));
    pipeline::core::Image8 out(w, h, 3);
    switch (frame.format()) {
        case PixelFormat::YUYV:
            detail::yuyvToPacked(frame.data(), w, h, frame.stride(), false, out.data.data());
            break;
        case PixelFormat::GREY:
            for (int y = 0; y < h; ++y) {
                const std::uint8_t* s = frame.data() + static_cast<std::size_t>(y) * frame.stride();
                std::uint8_t* d = out.row(y);
                for (int x = 0; x < w; ++x) d[3 * x] = d[3 * x + 1] = d[3 * x + 2] = s[x];
            }
            break;
        case PixelFormat::RGB24:
        case PixelFormat::BGR24: {
            const bool swap = frame.format() == PixelFormat::BGR24;
            for (int y = 0; y < h; ++y) {
                const std::uint8_t* s = frame.data() + static_cast<std::size_t>(y) * frame.stride();
                std::uint8_t* d = out.row(y);
                if (!swap) {
                    std::memcpy(d, s, static_cast<std::size_t>(w) * 3);
                    continue;
                }
                for (int x = 0; x < w; ++x) {
                    d[3 * x] = s[3 * x + 2];
                    d[3 * x + 1] = s[3 * x + 1];
                    d[3 * x + 2] = s[3 * x];
                }
            }
            break;
        }
    }
    return out;
}

double meanLuma(const pipeline::core::Image8& rgb, int step) {
    if (rgb.empty()) return 0.0;
    step = std::max(1, step);
    double sum = 0.0;
    std::size_t n = 0;
    for (int y = 0; y < rgb.height; y += step)
        for (int x = 0; x < rgb.width; x += step) {
            if (rgb.channels >= 3)
                sum += 0.299 * rgb.at(x, y, 0) + 0.587 * rgb.at(x, y, 1) + 0.114 * rgb.at(x, y, 2);
            else
                sum += rgb.at(x, y, 0);
            ++n;
        }
    return n ? sum / static_cast<double>(n) : 0.0;
}

}  // namespace headbooth::capture
