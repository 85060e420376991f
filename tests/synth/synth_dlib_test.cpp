// Realism check: dlib's frontal face detector (HOG) finds exactly one face in the front image of
// each of seeds 1–10, and the 68-point shape predictor (Debian libdlib-data) puts the inner
// landmarks 17–67 within 3 % of the face height of the ground truth on average.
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

    double worst = 0, total = 0;
    for (int seed = 1; seed <= 10; ++seed) {
        // The default 1600×1200 orthographic fixture; only the front view is rendered, with the
        // same pixels writeFixture stores as front.png.
        synth::FixtureOptions o;
        o.seed = static_cast<std::uint64_t>(seed);
        const synth::Scene scene = synth::makeScene(*src, o);
        const synth::RenderedView rendered = synth::renderView(scene, 0);
        const core::Image8 image = synth::exposeFrame(scene, 0, rendered, synth::kFlashFrame);
        const std::vector<Eigen::Vector2d> gt =
            synth::frontLandmarks(*src, scene.mesh, scene.views[0].view);

        dlib::array2d<dlib::rgb_pixel> d(image.height, image.width);
        for (int y = 0; y < image.height; ++y)
            for (int x = 0; x < image.width; ++x)
                d[y][x] = dlib::rgb_pixel(image.at(x, y, 0), image.at(x, y, 1), image.at(x, y, 2));
        const std::vector<dlib::rectangle> faces = detector(d);
        ASSERT_EQ(faces.size(), 1u)
            << "seed " << seed << ": dlib found " << faces.size() << " faces";
        const dlib::full_object_detection shape = predictor(d, faces[0]);
        double sum = 0;
        for (int k = 17; k < 68; ++k) {
            const auto& part = shape.part(static_cast<unsigned long>(k));
            sum += (Eigen::Vector2d(part.x(), part.y()) - gt[static_cast<std::size_t>(k)]).norm();
        }
        const double mean = sum / 51.0;
        const double faceHeight = (gt[27] - gt[8]).norm();  // fixture.json face_height_px
        const double rel = mean / faceHeight;
        worst = std::max(worst, rel);
        total += rel;
        std::printf(
            "seed %2d: 1 face, inner landmarks 17-67 mean error %.2f px = %.2f %% of face "
            "height %.1f px\n",
            seed, mean, 100.0 * rel, faceHeight);
        EXPECT_LT(rel, 0.03) << "seed " << seed;
    }
    std::printf("mean over seeds 1-10: %.2f %%, worst seed: %.2f %% of the face height\n",
                10.0 * total, 100.0 * worst);
}
