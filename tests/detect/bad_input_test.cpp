// Bad input that needs no face: each case asserts the error code and the operator message.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/detect/detect.h"

using headbooth::Errc;

namespace {

using namespace headbooth::pipeline;
using ::testing::HasSubstr;

core::Image8 noise(int w, int h, unsigned seed) {
    core::Image8 img(w, h, 3);
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> d(0, 255);
    for (auto& v : img.data) v = static_cast<std::uint8_t>(d(rng));
    return img;
}

TEST(DetectBadInput, EmptyImageIsUniformImage) {
    detect::DetectParams p;
    std::vector<detect::Warning> w;
    auto r = detect::detectFront(core::Image8{}, p, w);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::UniformImage);
    EXPECT_THAT(r.error().message, HasSubstr("front camera: the image is empty"));
}

TEST(DetectBadInput, UniformGreyImage) {
    detect::DetectParams p;
    std::vector<detect::Warning> w;
    auto r = detect::detectFront(core::Image8(640, 480, 3, 128), p, w);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::UniformImage);
    EXPECT_THAT(r.error().message, HasSubstr("front camera: the image is uniform"));
    EXPECT_THAT(r.error().message, HasSubstr("lens cap"));
}

TEST(DetectBadInput, UniformProfileIsNamedInPairDetection) {
    const core::Image8 front = noise(640, 480, 1);
    const core::Image8 profile(640, 480, 3, 30);
    detect::DetectInput in;
    in.front = &front;
    in.profile = &profile;
    auto r = detect::detect(in, detect::DetectParams{});
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::UniformImage);
    EXPECT_THAT(r.error().message, HasSubstr("profile camera: the image is uniform"));
}

TEST(DetectBadInput, TinyImage50x50) {
    detect::DetectParams p;
    std::vector<detect::Warning> w;
    auto r = detect::detectFront(noise(50, 50, 2), p, w);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::ImageTooSmall);
    EXPECT_THAT(r.error().message, HasSubstr("the image is 50x50 pixels; at least 200"));
}

TEST(DetectBadInput, NoFaceInNoise) {
    for (auto det : {detect::FrontDetector::Dlib, detect::FrontDetector::Classic,
                     detect::FrontDetector::Auto}) {
        detect::DetectParams p;
        p.detector = det;
        std::vector<detect::Warning> w;
        auto r = detect::detectFront(noise(640, 480, 3), p, w);
        ASSERT_FALSE(r.ok()) << detect::toString(det);
        EXPECT_EQ(r.error().code, Errc::NoFace) << detect::toString(det);
        EXPECT_THAT(r.error().message, HasSubstr("front camera: no face found"));
    }
}

TEST(DetectBadInput, NoHeadInProfileNoise) {
    // Blue-green noise has no skin tone: the profile has no head to segment.
    core::Image8 img = noise(640, 480, 4);
    for (std::size_t i = 0; i < img.data.size(); i += 3) img.data[i] = 0;  // no red
    std::vector<detect::Warning> w;
    detect::SegmentHints hints{"profile", nullptr, nullptr};
    auto r = detect::segmentHead(img, hints, detect::DetectParams{}, w);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::NoHead);
    EXPECT_THAT(r.error().message, HasSubstr("profile camera: no head found"));
}

TEST(DetectBadInput, PlateOfWrongSize) {
    const core::Image8 img = noise(640, 480, 5), plate = noise(320, 240, 6);
    detect::FrontDetection face;
    face.faceBox = {250, 150, 140, 140};
    face.faceHeightPx = 130;
    std::vector<detect::Warning> w;
    detect::SegmentHints hints{"front", &plate, &face};
    auto r = detect::segmentHead(img, hints, detect::DetectParams{}, w);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::PlateMismatch);
    EXPECT_THAT(
        r.error().message,
        HasSubstr("front camera: the background plate is 320x240 but the photo is 640x480"));
}

class DetectFiles : public ::testing::Test {
  protected:
    std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("headbooth_detect_" + std::to_string(::getpid()));
    void SetUp() override { std::filesystem::create_directories(dir); }
    void TearDown() override { std::filesystem::remove_all(dir); }
    std::string write(const std::string& name, const std::string& bytes) {
        const auto p = dir / name;
        std::ofstream(p, std::ios::binary) << bytes;
        return p.string();
    }
};

// Files go through core::readImage, whose typed errors the detect command passes on.
TEST_F(DetectFiles, TruncatedPng) {
    const std::string path = (dir / "front.png").string();
    ASSERT_TRUE(core::writeImage(path, noise(320, 240, 7)).ok());
    std::filesystem::resize_file(path, std::filesystem::file_size(path) / 2);
    auto r = core::readImage(path);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::CorruptImage);
    EXPECT_THAT(r.error().message, HasSubstr("front.png: cannot decode"));
}

TEST_F(DetectFiles, UnsupportedFormat) {
    auto r = core::readImage(write("front.gif", "GIF89a\x01\0\x01\0\0\0\0;"));
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::CorruptImage);
    EXPECT_THAT(r.error().message, HasSubstr("not a PNG or JPEG image"));
}

TEST(DetectParamsNames, RoundTrip) {
    EXPECT_EQ(detect::frontDetectorFromString("classic"), detect::FrontDetector::Classic);
    EXPECT_EQ(detect::profileSideFromString("right"), core::ProfileSide::Right);
    EXPECT_FALSE(detect::profileSideFromString("up").has_value());
}

}  // namespace
