// libcamera backend: enumeration runs on a machine without cameras; real-camera tests skip.
#include <gtest/gtest.h>

#include "headbooth/capture/libcamera_camera.h"

namespace headbooth::capture {
namespace {

using namespace std::chrono_literals;

TEST(Libcamera, EnumerationRuns) {
    if (!libcameraAvailable()) GTEST_SKIP() << "built without libcamera";
    auto cams = listLibcameraCameras();
    ASSERT_TRUE(cams.ok()) << cams.error().message;
    // Twice: the process-wide camera manager is shared and restarted cleanly.
    auto again = listLibcameraCameras();
    ASSERT_TRUE(again.ok());
    EXPECT_EQ(cams->size(), again->size());
    for (const auto& c : *cams) EXPECT_FALSE(c.id.empty());
}

TEST(Libcamera, AbsentCameraIsNoDevice) {
    if (!libcameraAvailable()) GTEST_SKIP() << "built without libcamera";
    auto cams = listLibcameraCameras();
    ASSERT_TRUE(cams.ok());
    LibcameraOptions o;
    o.camera = "headbooth-no-such-camera";
    auto cam = makeLibcameraCamera(o);
    ASSERT_TRUE(cam.ok());
    auto r = (*cam)->open();
    ASSERT_FALSE(r.ok());
    EXPECT_TRUE((r.error().code == Errc::NoDevice)) << r.error().code;
    EXPECT_NE(r.error().message.find("headbooth-no-such-camera"), std::string::npos);
}

TEST(Libcamera, RealCameraStreams) {
    if (!libcameraAvailable()) GTEST_SKIP() << "built without libcamera";
    auto cams = listLibcameraCameras();
    if (!cams.ok() || cams->empty()) GTEST_SKIP() << "no libcamera camera on this machine";
    LibcameraOptions o;
    o.width = 640;
    o.height = 480;
    auto cam = makeLibcameraCamera(o);
    ASSERT_TRUE(cam.ok());
    ASSERT_TRUE((*cam)->start().ok());
    auto f = (*cam)->grab(3000ms);
    ASSERT_TRUE(f.ok()) << f.error().message;
    EXPECT_GT(f->width(), 0);
    Controls lock;
    lock.autoExposure = false;
    lock.autoWhiteBalance = false;
    EXPECT_TRUE((*cam)->setControls(lock).ok());
}

}  // namespace
}  // namespace headbooth::capture
