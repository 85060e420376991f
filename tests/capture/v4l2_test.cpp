// V4L2 backend against the test double: negotiation, MJPEG and YUYV, drain to newest, corrupt
// frames, stall → timeout → reopen, vanished device → Disconnected → recovery, no leaks.
#include <dirent.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "fake_v4l2.h"
#include "headbooth/capture/v4l2_camera.h"

namespace headbooth::capture {
namespace {

using test::FakeV4l2Driver;
using namespace std::chrono_literals;

std::vector<std::uint8_t> jpegOf(int w, int h, std::uint8_t b, std::uint8_t g, std::uint8_t r) {
    cv::Mat m(h, w, CV_8UC3, cv::Scalar(b, g, r));
    std::vector<std::uint8_t> out;
    cv::imencode(".jpg", m, out, {cv::IMWRITE_JPEG_QUALITY, 95});
    return out;
}

std::vector<std::uint8_t> yuyvOf(int w, int h, std::uint8_t y) {
    std::vector<std::uint8_t> out(static_cast<std::size_t>(w) * h * 2);
    for (std::size_t i = 0; i < out.size(); i += 2) {
        out[i] = y;
        out[i + 1] = 128;
    }
    return out;
}

std::shared_ptr<FakeV4l2Driver> mjpegDriver() {
    auto d = std::make_shared<FakeV4l2Driver>();
    d->formats = {{V4L2_PIX_FMT_MJPEG, {{320, 240}, {640, 480}}},
                  {V4L2_PIX_FMT_YUYV, {{320, 240}}}};
    d->generator = [](std::uint32_t seq, int w, int h) {
        // Colour encodes the sequence number so tests can tell frames apart.
        return FakeV4l2Driver::Payload{
            jpegOf(w, h, 20, static_cast<std::uint8_t>(40 + seq % 100), 200)};
    };
    return d;
}

V4l2Options opts(int w, int h, std::string format) {
    V4l2Options o;
    o.device = "/dev/video-fake";
    o.width = w;
    o.height = h;
    o.format = std::move(format);
    o.buffers = 4;
    o.backoffInitial = 20ms;
    o.backoffMax = 100ms;
    return o;
}

std::size_t openFdCount() {
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator("/proc/self/fd")) ++n;
    return n;
}

TEST(V4l2Camera, NegotiatesMjpegAtNearestSizeWithAWarning) {
    auto drv = mjpegDriver();
    V4l2Camera cam(opts(1600, 1200, "auto"), drv);
    ASSERT_TRUE(cam.start().ok());
    EXPECT_EQ(drv->fourcc, V4L2_PIX_FMT_MJPEG);
    EXPECT_EQ(drv->width, 640);
    EXPECT_EQ(drv->height, 480);
    const CameraInfo info = cam.info();
    EXPECT_EQ(info.format, "MJPG 640x480");
    ASSERT_EQ(info.warnings.size(), 1u);
    EXPECT_NE(info.warnings[0].find("nearest 640x480"), std::string::npos) << info.warnings[0];

    auto f = cam.grab(1000ms);
    ASSERT_TRUE(f.ok()) << f.error().message;
    EXPECT_EQ(f->format(), PixelFormat::BGR24);
    EXPECT_EQ(f->width(), 640);
    EXPECT_EQ(f->height(), 480);
    // BGR (20, g, 200) survives the JPEG round trip within a few levels.
    const std::uint8_t* px = f->data() + (240 * 640 + 320) * 3;
    EXPECT_NEAR(px[0], 20, 6);
    EXPECT_NEAR(px[2], 200, 6);
    EXPECT_GT(f->timestampUs, 0);
    EXPECT_EQ(drv->bufferCount(), 4u);
    EXPECT_EQ(drv->buffersQueued(), 4u);  // decoded frames re-queue their buffer at once
}

TEST(V4l2Camera, RejectsAFormatTheDeviceLacks) {
    auto drv = std::make_shared<FakeV4l2Driver>();
    drv->formats = {{V4L2_PIX_FMT_YUYV, {{320, 240}}}};
    V4l2Camera cam(opts(320, 240, "mjpeg"), drv);
    auto r = cam.open();
    ASSERT_FALSE(r.ok());
    EXPECT_TRUE((r.error().code == Errc::Unsupported));
    EXPECT_NE(r.error().message.find("offers: YUYV"), std::string::npos) << r.error().message;
}

TEST(V4l2Camera, YuyvConvertedToBgr) {
    auto drv = std::make_shared<FakeV4l2Driver>();
    drv->formats = {{V4L2_PIX_FMT_YUYV, {{320, 240}}}};
    drv->generator = [](std::uint32_t, int w, int h) {
        return FakeV4l2Driver::Payload{yuyvOf(w, h, 180)};
    };
    V4l2Camera cam(opts(320, 240, "yuyv"), drv);
    ASSERT_TRUE(cam.start().ok());
    auto f = cam.grab(1000ms);
    ASSERT_TRUE(f.ok()) << f.error().message;
    EXPECT_EQ(f->format(), PixelFormat::BGR24);
    // BT.601 limited range: Y=180 grey → 1.164 × (180 − 16) = 191.
    EXPECT_NEAR(f->data()[0], 191, 1);
    EXPECT_NEAR(f->data()[1], 191, 1);
    auto rgb = frameToRgb(*f);
    ASSERT_TRUE(rgb.ok());
    EXPECT_NEAR(meanLuma(*rgb), 191, 1);
}

TEST(V4l2Camera, YuyvBorrowedFrameReturnsItsBufferOnRelease) {
    auto drv = std::make_shared<FakeV4l2Driver>();
    drv->formats = {{V4L2_PIX_FMT_YUYV, {{320, 240}}}};
    drv->queued.push_back({yuyvOf(320, 240, 100)});
    auto o = opts(320, 240, "yuyv");
    o.convertToBgr = false;
    V4l2Camera cam(o, drv);
    ASSERT_TRUE(cam.start().ok());
    {
        auto f = cam.grab(1000ms);
        ASSERT_TRUE(f.ok()) << f.error().message;
        EXPECT_EQ(f->format(), PixelFormat::YUYV);
        EXPECT_EQ(f->data()[0], 100);
        EXPECT_EQ(drv->buffersQueued(), 3u);  // one buffer lent to the frame
    }
    EXPECT_EQ(drv->buffersQueued(), 4u);  // back with the driver after release
}

TEST(V4l2Camera, CorruptMjpegIsRequeuedNotReturned) {
    auto drv = mjpegDriver();
    drv->generator = nullptr;
    auto good = jpegOf(320, 240, 10, 10, 10);
    auto truncated = jpegOf(320, 240, 250, 250, 250);
    truncated.resize(truncated.size() / 3);  // what a USB hiccup delivers
    drv->queued.push_back({good});
    drv->queued.push_back({truncated});  // the newest, but corrupt
    V4l2Camera cam(opts(320, 240, "mjpeg"), drv);
    ASSERT_TRUE(cam.start().ok());
    auto f = cam.grab(1000ms);
    ASSERT_TRUE(f.ok()) << f.error().message;
    EXPECT_NEAR(f->data()[0], 10, 6);  // the older, valid frame
    EXPECT_EQ(cam.stats().corruptFrames, 1u);
    EXPECT_EQ(drv->buffersQueued(), 4u);  // the corrupt buffer went back to the driver

    // Only garbage (no JPEG marker, and a frame flagged V4L2_BUF_FLAG_ERROR): nothing returned.
    drv->queued.push_back({std::vector<std::uint8_t>(1000, 0)});
    drv->queued.push_back({good, true});
    auto none = cam.grab(150ms);
    ASSERT_FALSE(none.ok());
    EXPECT_TRUE((none.error().code == Errc::Timeout)) << none.error().code;
    EXPECT_EQ(cam.stats().corruptFrames, 3u);
}

TEST(V4l2Camera, NextModeKeepsEveryFrameNewestDrains) {
    auto drv = mjpegDriver();
    drv->generator = nullptr;
    for (int i = 0; i < 3; ++i)
        drv->queued.push_back({jpegOf(320, 240, static_cast<std::uint8_t>(50 + 50 * i), 0, 0)});
    V4l2Camera cam(opts(320, 240, "mjpeg"), drv);
    ASSERT_TRUE(cam.start().ok());
    auto a = cam.grab(1000ms, GrabMode::Next);
    ASSERT_TRUE(a.ok());
    EXPECT_EQ(a->sequence, 0u);
    auto c = cam.grab(1000ms, GrabMode::Newest);
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(c->sequence, 2u);
    EXPECT_NEAR(c->data()[0], 150, 6);
    EXPECT_EQ(cam.stats().droppedFrames, 1u);
}

TEST(V4l2Camera, StallTimesOutThenReopensAndFramesFlowAgain) {
    auto drv = mjpegDriver();
    V4l2Camera cam(opts(320, 240, "mjpeg"), drv);
    ASSERT_TRUE(cam.start().ok());
    ASSERT_TRUE(cam.grab(1000ms).ok());
    drv->stalled = true;
    auto t = cam.grab(100ms);
    ASSERT_FALSE(t.ok());
    EXPECT_TRUE((t.error().code == Errc::Timeout)) << t.error().code << ": " << t.error().message;
    EXPECT_EQ(drv->openFds(), 0u);  // closed while waiting to reopen
    drv->stalled = false;
    auto f = cam.grab(1000ms);
    ASSERT_TRUE(f.ok()) << f.error().message;
    EXPECT_EQ(cam.stats().reopens, 1u);
    EXPECT_EQ(drv->opens, 2);
    EXPECT_TRUE(drv->streaming());
}

TEST(V4l2Camera, VanishedDeviceGivesDisconnectedThenRecovers) {
    auto drv = mjpegDriver();
    V4l2Camera cam(opts(320, 240, "mjpeg"), drv);
    ASSERT_TRUE(cam.start().ok());
    ASSERT_TRUE(cam.grab(1000ms).ok());
    drv->present = false;  // unplugged
    auto d = cam.grab(200ms);
    ASSERT_FALSE(d.ok());
    EXPECT_TRUE((d.error().code == Errc::Disconnected)) << d.error().code;
    auto d2 = cam.grab(200ms);  // reopen attempts fail while it is gone
    ASSERT_FALSE(d2.ok());
    EXPECT_TRUE((d2.error().code == Errc::Disconnected)) << d2.error().code;
    EXPECT_NE(d2.error().message.find("retrying"), std::string::npos) << d2.error().message;
    drv->present = true;  // plugged back in
    Result<Frame> f = makeError(Errc::Timeout, "");
    for (int i = 0; i < 5 && !f.ok(); ++i) f = cam.grab(300ms);
    ASSERT_TRUE(f.ok()) << f.error().message;
    EXPECT_GE(cam.stats().reopens, 1u);
}

TEST(V4l2Camera, SourceChangeEventRenegotiates) {
    auto drv = mjpegDriver();
    V4l2Camera cam(opts(320, 240, "mjpeg"), drv);
    ASSERT_TRUE(cam.start().ok());
    ASSERT_TRUE(cam.grab(1000ms).ok());
    drv->sourceChangeEvents = 1;
    auto f = cam.grab(1000ms);
    ASSERT_TRUE(f.ok()) << f.error().message;
    EXPECT_EQ(cam.stats().reopens, 1u);
    EXPECT_EQ(drv->opens, 2);
}

TEST(V4l2Camera, LocksExposureAndWhiteBalance) {
    auto drv = mjpegDriver();
    V4l2Camera cam(opts(320, 240, "mjpeg"), drv);
    ASSERT_TRUE(cam.start().ok());
    Controls lock;
    lock.autoExposure = false;
    lock.autoWhiteBalance = false;
    auto r = cam.setControls(lock);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(drv->ctrls[V4L2_CID_EXPOSURE_AUTO], V4L2_EXPOSURE_MANUAL);
    EXPECT_EQ(drv->ctrls[V4L2_CID_AUTO_WHITE_BALANCE], 0);
    ASSERT_TRUE(cam.controls().exposureUs.has_value());
    EXPECT_EQ(*cam.controls().exposureUs, 15600);  // exposure_absolute 156 × 100 µs
    auto f = cam.grab(1000ms);
    ASSERT_TRUE(f.ok());
    EXPECT_EQ(f->exposureUs, 15600);

    Controls bad;
    bad.redGain = 3;  // the fake has no red_balance control
    auto u = cam.setControls(bad);
    ASSERT_FALSE(u.ok());
    EXPECT_TRUE((u.error().code == Errc::Unsupported));
    EXPECT_NE(u.error().message.find("red_balance"), std::string::npos) << u.error().message;

    // The lock survives a reopen.
    drv->ctrls[V4L2_CID_EXPOSURE_AUTO] = V4L2_EXPOSURE_APERTURE_PRIORITY;
    drv->sourceChangeEvents = 1;
    ASSERT_TRUE(cam.grab(1000ms).ok());
    EXPECT_EQ(drv->ctrls[V4L2_CID_EXPOSURE_AUTO], V4L2_EXPOSURE_MANUAL);
}

TEST(V4l2Camera, NoFdOrMappingLeaks) {
    const std::size_t fdsBefore = openFdCount();
    auto drv = mjpegDriver();
    {
        V4l2Camera cam(opts(320, 240, "mjpeg"), drv);
        ASSERT_TRUE(cam.start().ok());
        EXPECT_EQ(drv->liveMappings(), 4u);
        EXPECT_EQ(openFdCount(), fdsBefore + 1);
        ASSERT_TRUE(cam.grab(1000ms).ok());
        drv->stalled = true;
        EXPECT_FALSE(cam.grab(50ms).ok());
        drv->stalled = false;
        ASSERT_TRUE(cam.grab(1000ms).ok());
        drv->present = false;
        EXPECT_FALSE(cam.grab(50ms).ok());
        EXPECT_FALSE(cam.grab(50ms).ok());
        drv->present = true;
        Result<Frame> f = makeError(Errc::Timeout, "");
        for (int i = 0; i < 5 && !f.ok(); ++i) f = cam.grab(300ms);
        ASSERT_TRUE(f.ok());
        EXPECT_EQ(drv->liveMappings(), 4u);
        cam.stop();
        EXPECT_EQ(drv->liveMappings(), 0u);
        ASSERT_TRUE(cam.start().ok());
    }
    // A borrowed frame that outlives its camera keeps only its mapping, then frees it.
    {
        auto y = std::make_shared<FakeV4l2Driver>();
        y->formats = {{V4L2_PIX_FMT_YUYV, {{320, 240}}}};
        y->generator = [](std::uint32_t, int w, int h) {
            return FakeV4l2Driver::Payload{yuyvOf(w, h, 90)};
        };
        auto o = opts(320, 240, "yuyv");
        o.convertToBgr = false;
        Frame keep;
        {
            V4l2Camera cam(o, y);
            ASSERT_TRUE(cam.start().ok());
            auto f = cam.grab(1000ms);
            ASSERT_TRUE(f.ok());
            keep = std::move(*f);
        }
        EXPECT_EQ(y->openFds(), 0u);
        EXPECT_EQ(y->liveMappings(), 1u);
        EXPECT_EQ(keep.data()[0], 90);
        keep.reset();
        EXPECT_EQ(y->liveMappings(), 0u);
    }
    EXPECT_EQ(drv->openFds(), 0u);
    EXPECT_EQ(drv->liveMappings(), 0u);
    EXPECT_EQ(openFdCount(), fdsBefore);
}

TEST(V4l2Camera, ResolvesStableByIdNames) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("hb-byid-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const fs::path link = dir / "usb-Logitech_BRIO_ABC123-video-index0";
    fs::create_symlink("/dev/null", link);
    V4l2Options o;
    o.byIdDir = dir.string();
    o.byPathDir = (dir / "none").string();
    o.device = link.filename().string();
    auto exact = resolveV4l2Device(o);
    ASSERT_TRUE(exact.ok()) << exact.error().message;
    EXPECT_EQ(*exact, link.string());
    o.device = "BRIO_ABC123";
    auto sub = resolveV4l2Device(o);
    ASSERT_TRUE(sub.ok()) << sub.error().message;
    EXPECT_EQ(*sub, link.string());
    o.device = "Razer_Kiyo";
    auto none = resolveV4l2Device(o);
    ASSERT_FALSE(none.ok());
    EXPECT_TRUE((none.error().code == Errc::NoDevice));
    EXPECT_NE(none.error().message.find("Razer_Kiyo"), std::string::npos);
    fs::remove_all(dir);
}

TEST(V4l2Camera, MissingNodeIsNoDevice) {
    V4l2Options o;
    o.device = "/dev/video-headbooth-absent";
    V4l2Camera cam(o);
    auto r = cam.open();
    ASSERT_FALSE(r.ok());
    EXPECT_TRUE((r.error().code == Errc::NoDevice)) << r.error().code;
}

TEST(V4l2Hardware, RealDeviceStreams) {
    if (!std::filesystem::exists("/dev/video0")) GTEST_SKIP() << "no /dev/video0 on this machine";
    V4l2Options o;
    o.device = "/dev/video0";
    o.width = 640;
    o.height = 480;
    V4l2Camera cam(o);
    auto r = cam.start();
    if (!r.ok() && (r.error().code == Errc::Unsupported)) GTEST_SKIP() << r.error().message;
    ASSERT_TRUE(r.ok()) << r.error().message;
    auto f = cam.grab(2000ms);
    ASSERT_TRUE(f.ok()) << f.error().message;
    EXPECT_GT(f->width(), 0);
}

}  // namespace
}  // namespace headbooth::capture
