// Acceptance (issue 3, point 4): dlib's frontal face detector (HOG) finds exactly one face in the
// front image of each of seeds 1–10, and the 68-point shape predictor (Debian libdlib-data) puts
// the inner landmarks 17–67 within 3 % of the face height of the ground truth on average.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/synth/fixture.h"
#include "headbooth/pipeline/synth/template_source.h"

using namespace headbooth::pipeline;
namespace fs = std::filesystem;

#ifndef HEADBOOTH_DLIB_MODEL
#define HEADBOOTH_DLIB_MODEL "/usr/share/dlib/shape_predictor_68_face_landmarks.dat"
#endif

TEST(SynthDlib, DetectorFindsOneFaceAndLandmarksAgreeForSeeds1To10) {
    if (!fs::exists(HEADBOOTH_DLIB_MODEL))
        GTEST_SKIP() << HEADBOOTH_DLIB_MODEL << " missing (install libdlib-data)";
    auto src = synth::builtinTemplateSource();
    ASSERT_TRUE(src.ok()) << src.error().message;
    dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
    dlib::shape_predictor predictor;
    dlib::deserialize(HEADBOOTH_DLIB_MODEL) >> predictor;

    const fs::path root =
        fs::temp_directory_path() / ("headbooth-synth-dlib-" + std::to_string(::getpid()));
    double worst = 0;
    for (int seed = 1; seed <= 10; ++seed) {
        synth::FixtureOptions o;  // the default 1600×1200 orthographic fixture
        o.seed = static_cast<std::uint64_t>(seed);
        const fs::path dir = root / std::to_string(seed);
        auto written = synth::writeFixture(*src, o, dir.string());
        ASSERT_TRUE(written.ok()) << written.error().message;
        const nlohmann::json& fx = written->fixture;
        auto img = core::readImage((dir / fx["images"]["front"].get<std::string>()).string());
        ASSERT_TRUE(img.ok());

        dlib::array2d<dlib::rgb_pixel> d(img->height, img->width);
        for (int y = 0; y < img->height; ++y)
            for (int x = 0; x < img->width; ++x)
                d[y][x] = dlib::rgb_pixel(img->at(x, y, 0), img->at(x, y, 1), img->at(x, y, 2));
        const std::vector<dlib::rectangle> faces = detector(d);
        ASSERT_EQ(faces.size(), 1u)
            << "seed " << seed << ": dlib found " << faces.size() << " faces";
        const dlib::full_object_detection shape = predictor(d, faces[0]);
        const auto& gt = fx["landmarks"]["front"];
        double sum = 0;
        for (int k = 17; k < 68; ++k) {
            const double dx =
                shape.part(static_cast<unsigned long>(k)).x() - gt[k][0].get<double>();
            const double dy =
                shape.part(static_cast<unsigned long>(k)).y() - gt[k][1].get<double>();
            sum += std::sqrt(dx * dx + dy * dy);
        }
        const double mean = sum / 51.0;
        const double faceHeight = fx["face_height_px"].get<double>();
        const double rel = mean / faceHeight;
        worst = std::max(worst, rel);
        std::printf(
            "seed %2d: 1 face, inner landmarks 17-67 mean error %.2f px = %.2f %% of face "
            "height %.1f px\n",
            seed, mean, 100.0 * rel, faceHeight);
        EXPECT_LT(rel, 0.03) << "seed " << seed;
        fs::remove_all(dir);
    }
    std::printf("worst seed: %.2f %% of the face height\n", 100.0 * worst);
    fs::remove_all(root);
}
