// `headbooth calibrate background` through the CLI, with fixture cameras replaying an empty
// booth, and the stored plates picked up by `headbooth detect`; the model-path config keys
// (pipeline.detect.shape_predictor / haar_dir) through the CLI and the API.
//
// The empty booth is the fixture's own scene with the head taken out of the render layers
// (synth::renderView → coverage 0), exposed frame by frame like the recorded sequence: the same
// backdrop, flash and sensor noise as the photographs, without the person.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>

#include <opencv2/imgproc.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fixture_util.h"
#include "headbooth/config/config.h"
#include "headbooth/pipeline/core/image_cv.h"
#include "headbooth/pipeline/detect/background_plate.h"
#include "headbooth/pipeline/pipeline.h"
#include "headbooth/pipeline/synth/fixture.h"
#include "headbooth/pipeline/synth/template_source.h"
#include "headbooth_test/paths.h"

using headbooth::Errc;

namespace {

using namespace detect_test;
using namespace headbooth::pipeline;
using ::testing::HasSubstr;

std::string cli() {
    return env("HEADBOOTH_CLI", (headbooth::test::binaryDir() / "bin/headbooth").string());
}

struct CliRun {
    int exitCode = -1;
    std::string out, err;
};

// Runs the CLI with `args`, capturing stdout and stderr.
CliRun run(const std::string& args, const fs::path& scratch) {
    const fs::path o = scratch / "stdout.txt", e = scratch / "stderr.txt";
    const std::string cmd = cli() + " " + args + " > " + o.string() + " 2> " + e.string();
    const int rc = std::system(cmd.c_str());
    CliRun r;
    r.exitCode = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
    auto slurp = [](const fs::path& p) {
        std::ifstream in(p);
        return std::string(std::istreambuf_iterator<char>(in), {});
    };
    r.out = slurp(o);
    r.err = slurp(e);
    return r;
}

// The empty booth of fixture (seed, camera): replaces every frame of its recorded sequences
// (sequence/<view>/frames/NNN.png) by the same exposure without the head, in `dir`.
void writeEmptyBooth(const Fixture& f, int seed, const fs::path& dir) {
    auto source = synth::builtinTemplateSource();
    ASSERT_TRUE(source.ok()) << source.error().message;
    synth::FixtureOptions o;
    o.seed = seed;
    o.width = f.meta["width"].get<int>();
    o.height = f.meta["height"].get<int>();
    o.camera =
        f.meta["camera"] == "pinhole" ? core::Projection::Pinhole : core::Projection::Orthographic;
    o.profileSide = *detect::profileSideFromString(f.meta["profile_side"].get<std::string>());
    const synth::Scene scene = synth::makeScene(*source, o);
    const char* names[] = {"front", "profile"};
    for (std::size_t vi = 0; vi < 2; ++vi) {
        synth::RenderedView rv = synth::renderView(scene, vi);
        std::fill(rv.layers.coverage.begin(), rv.layers.coverage.end(), 0.f);
        std::fill(rv.layers.albedo.begin(), rv.layers.albedo.end(), synth::Rgb{0, 0, 0});
        std::fill(rv.layers.lit.begin(), rv.layers.lit.end(), synth::Rgb{0, 0, 0});
        const fs::path seq = dir / "sequence" / names[vi];
        fs::create_directories(seq);
        fs::copy_file(f.dir / "sequence" / names[vi] / "manifest.json", seq / "manifest.json",
                      fs::copy_options::overwrite_existing);
        nlohmann::json m;
        std::ifstream(seq / "manifest.json") >> m;
        int k = 0;
        for (const auto& fr : m["frames"]) {
            const fs::path file = seq / fr["file"].get<std::string>();
            fs::create_directories(file.parent_path());
            auto w = core::writeImage(file.string(), synth::exposeFrame(scene, vi, rv, k++));
            ASSERT_TRUE(w.ok()) << w.error().message;
        }
    }
}

// A booth config with fixture cameras replaying `fixtureDir`, the sim GPIO and `stateDir`.
struct Booth {
    std::string frontBackend = "fixture", profileBackend = "fixture";
    std::string frontFixtureExtra;  // extra keys of [cameras.front.fixture]
};
std::string boothConfig(const fs::path& fixtureDir, const fs::path& stateDir, const Booth& b = {}) {
    const std::string d = "directory = \"" + fixtureDir.string() + "\"\n";
    return "[cameras.front]\nbackend = \"" + b.frontBackend + "\"\n[cameras.front.fixture]\n" + d +
           b.frontFixtureExtra + "[cameras.profile]\nbackend = \"" + b.profileBackend +
           "\"\n[cameras.profile.fixture]\n" + d +
           "[gpio]\nbackend = \"sim\"\n"
           // Lenient flash timing: the fixture replay runs on a loaded build machine.
           "[rig]\nsettle_time = \"100ms\"\nflash_pulse = \"200ms\"\n"
           "retries = 4\n"
           "[storage]\nstate_dir = \"" +
           stateDir.string() + "\"\n";
}

class CalibrateBackground : public ::testing::Test {
  protected:
    static void SetUpTestSuite() {
        root_ = fs::temp_directory_path() / ("hb-calibrate-" + std::to_string(::getpid()));
        fs::remove_all(root_);
        fs::create_directories(root_);
        writeEmptyBooth(fixture(4, "ortho"), 4, root_ / "empty");
    }
    static void TearDownTestSuite() { fs::remove_all(root_); }
    fs::path writeConfig(const std::string& name, const std::string& text) {
        const fs::path p = root_ / (name + ".toml");
        std::ofstream(p) << text;
        return p;
    }
    static fs::path root_;
};
fs::path CalibrateBackground::root_;

TEST_F(CalibrateBackground, StoresPlatesThatDetectUses) {
    const Fixture& f = fixture(4, "ortho");
    const fs::path state = root_ / "state";
    const fs::path cfg = writeConfig("booth", boothConfig(root_ / "empty", state));
    CliRun r = run("--config " + cfg.string() + " calibrate background --camera both", root_);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_THAT(r.out, HasSubstr("front: stored " + (state / "background/front.png").string()));
    EXPECT_THAT(r.out, HasSubstr("profile: stored " + (state / "background/profile.png").string()));
    for (const char* cam : {"front", "profile"}) {
        auto plate = core::readImage((state / "background" / (std::string(cam) + ".png")).string());
        ASSERT_TRUE(plate.ok()) << plate.error().message;
        EXPECT_EQ(plate->width, f.front.width);
        EXPECT_EQ(plate->height, f.front.height);
    }
    // No temp files left next to the plates (atomic replace).
    int files = 0;
    for (const auto& e : fs::directory_iterator(state / "background")) (void)e, ++files;
    EXPECT_EQ(files, 2);

    // detect picks the stored plates up: plate-difference silhouettes, as accurate as GrabCut.
    const fs::path out = root_ / "detect-out";
    r = run("--config " + cfg.string() + " detect --front " + (f.dir / "front.png").string() +
                " --profile " + (f.dir / "profile.png").string() + " --out " + out.string(),
            root_);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_THAT(r.err, HasSubstr("front camera: using the stored background plate"));
    nlohmann::json j;
    std::ifstream(out / "detect.json") >> j;
    EXPECT_EQ(j["front_silhouette"]["method"], "plate") << j.dump(1).substr(0, 2000);
    EXPECT_EQ(j["profile_silhouette"]["method"], "plate");
    EXPECT_EQ(j["inputs"]["front_plate"], (state / "background/front.png").string());

    // The same pair through the API with those plates: IoU against ground truth.
    auto fp = detect::loadPlate((state / "background").string(), "front");
    auto pp = detect::loadPlate((state / "background").string(), "profile");
    ASSERT_TRUE(fp.ok() && fp->has_value() && pp.ok() && pp->has_value());
    detect::DetectInput in;
    in.front = &f.front;
    in.profile = &f.profile;
    in.frontPlate = &**fp;
    in.profilePlate = &**pp;
    auto d = detect::detect(in, paramsFor(f));
    ASSERT_TRUE(d.ok()) << d.error().message;
    EXPECT_EQ(d->frontSilhouette.method, detect::SilhouetteMethod::Plate);
    const double iF = iou(d->frontSilhouette.mask, f.gtFront);
    const double iP = iou(d->profileSilhouette.mask, f.gtProfile);
    std::printf("plate silhouettes, seed 4 ortho: IoU front %.4f, profile %.4f\n", iF, iP);
    EXPECT_GE(iF, 0.97);
    EXPECT_GE(iP, 0.97);

    // The pipeline (`headbooth process`, the daemon, batch) picks the stored plates up from
    // pipeline.detect.background_dir by itself: report.json's detection says "plate" for both
    // silhouettes and their boxes are the ground truth's. The run stops after the detect stage.
    {
        const headbooth::config::Loaded loaded = headbooth::config::load(cfg);
        EXPECT_EQ(loaded.config.pipeline.detect.backgroundDir, (state / "background").string());
        auto pipe = Pipeline::create(loaded.config.pipeline);
        ASSERT_TRUE(pipe.ok()) << pipe.error().message;
        PipelineInputs pin;
        pin.front = (f.dir / "front.png").string();
        pin.profile = (f.dir / "profile.png").string();
        pin.profileSide = paramsFor(f).profileSide;
        bool detected = false;
        RunOptions ro;
        ro.progress = [&](std::string_view stage, double fraction) {
            if (stage == "detect" && fraction >= 1.0) detected = true;
        };
        ro.cancelled = [&] { return detected; };
        const RunOutput out = (*pipe)->run(pin, ro);
        ASSERT_TRUE(detected) << out.report.dump(1).substr(0, 2000);
        const nlohmann::json& det = out.report["detection"];
        ASSERT_TRUE(det.is_object()) << out.report.dump(1).substr(0, 2000);
        for (const char* view : {"front", "profile"}) {
            const nlohmann::json& sil = det[view]["silhouette"];
            EXPECT_EQ(sil["method"], "plate") << view;
            cv::Mat gt = core::toMat(std::string(view) == "front" ? f.gtFront : f.gtProfile);
            const cv::Rect g = cv::boundingRect(gt > 127);
            const std::array<int, 4> box = sil["box"].get<std::array<int, 4>>();
            // Within 1 % of the image width on every edge.
            const int tol = f.front.width / 100;
            EXPECT_NEAR(box[0], g.x, tol) << view;
            EXPECT_NEAR(box[1], g.y, tol) << view;
            EXPECT_NEAR(box[0] + box[2], g.x + g.width, tol) << view;
            EXPECT_NEAR(box[1] + box[3], g.y + g.height, tol) << view;
        }
    }

    // --no-plates ignores them.
    r = run("--config " + cfg.string() + " detect --no-plates --front " +
                (f.dir / "front.png").string() + " --profile " + (f.dir / "profile.png").string() +
                " --out " + out.string(),
            root_);
    ASSERT_EQ(r.exitCode, 0) << r.err;
    std::ifstream(out / "detect.json") >> j;
    EXPECT_EQ(j["front_silhouette"]["method"], "grabcut");
}

TEST_F(CalibrateBackground, NoCameraConfigured) {
    Booth b;
    b.profileBackend = "none";
    const fs::path cfg =
        writeConfig("nocam", boothConfig(root_ / "empty", root_ / "state-nocam", b));
    CliRun r = run("--config " + cfg.string() + " calibrate background --camera profile", root_);
    EXPECT_EQ(r.exitCode, 2);
    EXPECT_THAT(r.err, HasSubstr("NoCamera: no profile camera is configured (cameras.profile."
                                 "backend = \"none\")"));
    EXPECT_FALSE(fs::exists(root_ / "state-nocam" / "background" / "profile.png"));
}

TEST_F(CalibrateBackground, CameraFailureStoresNothing) {
    // The front fixture camera stops delivering frames after the first one: the capture times
    // out and no plate is written.
    const fs::path state = root_ / "state-fail";
    Booth b;
    b.frontFixtureExtra = "stall_after = 1\n";
    const fs::path cfg = writeConfig("fail", boothConfig(root_ / "empty", state, b));
    CliRun r = run("--config " + cfg.string() + " calibrate background --camera front", root_);
    EXPECT_EQ(r.exitCode, 1) << r.out;
    EXPECT_THAT(r.err, HasSubstr("the capture failed, no plate stored"));
    EXPECT_THAT(r.err, HasSubstr("front"));
    EXPECT_FALSE(fs::exists(state / "background" / "front.png"));
}

TEST_F(CalibrateBackground, UnwritableStateDirectory) {
    // A state directory below a regular file can never be created (also as root).
    const fs::path file = root_ / "not-a-dir";
    std::ofstream(file) << "x";
    const fs::path cfg = writeConfig("unwritable", boothConfig(root_ / "empty", file / "state"));
    CliRun r = run("--config " + cfg.string() + " calibrate background --camera front", root_);
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_THAT(r.err, HasSubstr("NotWritable: background plate directory " +
                                 (file / "state" / "background").string()));
}

TEST_F(CalibrateBackground, PlateForAPhotoOfAnotherSizeIsUnusable) {
    // The plate process and fit use for a photo: none, the stored one, or PlateUnusable naming
    // the file, the sizes and the remedy when it does not fit the photo.
    const fs::path dir = root_ / "plates-for";
    const core::Image8 photo(64, 48, 3, 100), other(32, 48, 3, 100);
    auto none = detect::loadPlateFor(dir.string(), "front", photo);
    ASSERT_TRUE(none.ok());
    EXPECT_FALSE(none->has_value());
    ASSERT_TRUE(detect::storePlate(dir.string(), "front", photo).ok());
    auto same = detect::loadPlateFor(dir.string(), "front", photo);
    ASSERT_TRUE(same.ok());
    ASSERT_TRUE(same->has_value());
    EXPECT_EQ((*same)->width, 64);
    auto wrong = detect::loadPlateFor(dir.string(), "front", other);
    ASSERT_FALSE(wrong.ok());
    EXPECT_EQ(wrong.error().code, Errc::PlateUnusable);
    const std::string& m = wrong.error().message;
    EXPECT_NE(m.find(detect::platePath(dir.string(), "front")), std::string::npos) << m;
    EXPECT_NE(m.find("64x48 but the photo is 32x48; not used"), std::string::npos) << m;
    EXPECT_NE(m.find("headbooth calibrate background --camera front"), std::string::npos) << m;
}

TEST(DetectModels, MissingShapePredictorIsNamed) {
    detect::DetectParams p;
    p.detector = detect::FrontDetector::Dlib;
    p.shapePredictor = "/nonexistent/dir/sp68.dat";
    auto r = detect::preloadModels(p);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::ModelMissing);
    EXPECT_THAT(r.error().message, HasSubstr("dlib landmark model /nonexistent/dir/sp68.dat is "
                                             "missing (pipeline.detect.shape_predictor"));
    // auto: no error up front; each photo falls back to classic with a warning naming the file.
    p.detector = detect::FrontDetector::Auto;
    EXPECT_TRUE(detect::preloadModels(p).ok());
    const Fixture& f = fixture(1, "ortho");
    std::vector<detect::Warning> w;
    auto d = detect::detectFront(f.front, p, w);
    ASSERT_TRUE(d.ok()) << d.error().message;
    EXPECT_EQ(d->detector, "classic");
    ASSERT_FALSE(w.empty());
    EXPECT_EQ(w[0].code, Errc::DlibFallback);
    EXPECT_THAT(w[0].message, HasSubstr("/nonexistent/dir/sp68.dat"));
    // dlib only: the photo fails with the same message.
    p.detector = detect::FrontDetector::Dlib;
    d = detect::detectFront(f.front, p, w);
    ASSERT_FALSE(d.ok());
    EXPECT_EQ(d.error().code, Errc::ModelMissing);
    EXPECT_THAT(d.error().message, HasSubstr("/nonexistent/dir/sp68.dat"));
}

TEST(DetectModels, MissingHaarDirectoryIsNamed) {
    detect::DetectParams p;
    p.detector = detect::FrontDetector::Classic;
    p.haarDir = "/nonexistent/haar";
    auto r = detect::preloadModels(p);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, Errc::ModelMissing);
    EXPECT_THAT(r.error().message, HasSubstr("Haar cascade directory /nonexistent/haar does not "
                                             "exist (pipeline.detect.haar_dir"));
    const Fixture& f = fixture(1, "ortho");
    std::vector<detect::Warning> w;
    auto d = detect::detectFront(f.front, p, w);
    ASSERT_FALSE(d.ok());
    EXPECT_THAT(d.error().message, HasSubstr("/nonexistent/haar"));
    // A directory without the cascades names the first missing file.
    p.haarDir = fs::temp_directory_path().string();
    r = detect::preloadModels(p);
    ASSERT_FALSE(r.ok());
    EXPECT_THAT(r.error().message,
                HasSubstr("Haar cascade " + p.haarDir + "/haarcascade_frontalface_alt2.xml"));
}

TEST(DetectModels, ConfigKeysReachTheDetectCommand) {
    const Fixture& f = fixture(1, "ortho");
    const fs::path dir = fs::temp_directory_path() / ("hb-models-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    std::ofstream(dir / "models.toml") << "[pipeline.detect]\ndetector = \"dlib\"\n"
                                          "shape_predictor = \""
                                       << (dir / "missing.dat").string() << "\"\n";
    CliRun r = run("--config " + (dir / "models.toml").string() + " detect --front " +
                       (f.dir / "front.png").string() + " --profile " +
                       (f.dir / "profile.png").string() + " --out " + (dir / "out").string(),
                   dir);
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_THAT(r.err, HasSubstr("ModelMissing: dlib landmark model " +
                                 (dir / "missing.dat").string() + " is missing"));
    std::ofstream(dir / "haar.toml") << "[pipeline.detect]\ndetector = \"classic\"\n"
                                        "haar_dir = \""
                                     << (dir / "nohaar").string() << "\"\n";
    r = run("--config " + (dir / "haar.toml").string() + " detect --front " +
                (f.dir / "front.png").string() + " --profile " + (f.dir / "profile.png").string() +
                " --out " + (dir / "out").string(),
            dir);
    EXPECT_EQ(r.exitCode, 1);
    EXPECT_THAT(r.err, HasSubstr("Haar cascade directory " + (dir / "nohaar").string()));
    fs::remove_all(dir);
}

}  // namespace
