#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "headbooth/pipeline/core/image.h"

using headbooth::Errc;

using namespace headbooth::pipeline::core;
namespace fs = std::filesystem;

class ImageIo : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("headbooth-image-" + std::to_string(::getpid()));
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    fs::path dir_;
};

TEST_F(ImageIo, PngRoundTripKeepsRgbOrder) {
    Image8 img(4, 3, 3);
    img.at(1, 2, 0) = 200;  // red
    const auto path = (dir_ / "a.png").string();
    ASSERT_TRUE(writeImage(path, img).ok());
    auto back = readImage(path);
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(back->at(1, 2, 0), 200);
    EXPECT_EQ(back->at(1, 2, 2), 0);
    EXPECT_FALSE(fs::exists(dir_ / ".a.png.tmp"));
}

TEST_F(ImageIo, BadFilesGetNamedErrors) {
    EXPECT_EQ(readImage((dir_ / "missing.png").string()).error().code, Errc::NotFound);
    std::ofstream((dir_ / "empty.jpg").string()).close();
    EXPECT_EQ(readImage((dir_ / "empty.jpg").string()).error().code, Errc::CorruptImage);
    std::ofstream((dir_ / "text.png").string()) << "this is not an image";
    EXPECT_EQ(readImage((dir_ / "text.png").string()).error().code, Errc::CorruptImage);
    Image8 big(64, 64, 3);
    ASSERT_TRUE(writeImage((dir_ / "big.jpg").string(), big).ok());
    auto r = readImage((dir_ / "big.jpg").string(), false, 1000);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::TooLarge);
}
