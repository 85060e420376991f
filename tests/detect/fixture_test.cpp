// Accuracy on synthetic fixtures with ground truth (issue 4 acceptance 1 and 3), and the
// bad-input cases that need a real face, built from fixture images.
//
// Fixtures are generated with the CLI (`headbooth fixtures synth`) once per test binary into a
// temporary directory. Defaults keep the run short (seeds 1–3, 800×600); the full table of
// docs/detection.md comes from
//   HEADBOOTH_DETECT_SEEDS=1-10 HEADBOOTH_DETECT_SIZE=1600x1200
//   build/tests/test_detect_fixtures --gtest_filter='*Accuracy*'
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/image_cv.h"
#include "headbooth/pipeline/detect/detect.h"

namespace {

namespace fs = std::filesystem;
using namespace headbooth::pipeline;
using ::testing::HasSubstr;

std::string env(const char* name, const std::string& fallback) {
    const char* v = std::getenv(name);
    return v && *v ? v : fallback;
}

std::vector<int> seeds() {
    const std::string s = env("HEADBOOTH_DETECT_SEEDS", "1-3");
    std::vector<int> out;
    const auto dash = s.find('-');
    if (dash == std::string::npos) {
        out.push_back(std::stoi(s));
    } else {
        for (int k = std::stoi(s.substr(0, dash)); k <= std::stoi(s.substr(dash + 1)); ++k)
            out.push_back(k);
    }
    return out;
}

struct Fixture {
    fs::path dir;
    nlohmann::json meta;
    core::Image8 front, profile;
    core::Image8 gtFront, gtProfile;  // silhouettes
};

// Generates (once per process) and loads fixture `seed` with camera `camera`.
const Fixture& fixture(int seed, const std::string& camera) {
    static std::mutex m;
    static std::map<std::string, Fixture> cache;
    static const fs::path root =
        fs::temp_directory_path() / ("headbooth_detect_fx_" + std::to_string(::getpid()));
    std::lock_guard lock(m);
    const std::string key = camera + std::to_string(seed);
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
    Fixture f;
    f.dir = root / key;
    const std::string cli =
        env("HEADBOOTH_CLI", std::string(HEADBOOTH_BINARY_DIR) + "/bin/headbooth");
    const std::string cmd = cli + " fixtures synth --seed " + std::to_string(seed) + " --out " +
                            f.dir.string() + " --size " + env("HEADBOOTH_DETECT_SIZE", "800x600") +
                            " --camera " + camera + " > /dev/null";
    fs::remove_all(f.dir);
    const int rc = std::system(cmd.c_str());
    EXPECT_EQ(rc, 0) << cmd;
    std::ifstream(f.dir / "fixture.json") >> f.meta;
    f.front = core::readImage((f.dir / f.meta["images"]["front"].get<std::string>()).string()).value();
    f.profile =
        core::readImage((f.dir / f.meta["images"]["profile"].get<std::string>()).string()).value();
    f.gtFront = core::readImage(
                    (f.dir / f.meta["ground_truth"]["silhouette_front"].get<std::string>()).string(),
                    true)
                    .value();
    f.gtProfile =
        core::readImage(
            (f.dir / f.meta["ground_truth"]["silhouette_profile"].get<std::string>()).string(), true)
            .value();
    return cache.emplace(key, std::move(f)).first->second;
}

double iou(const core::Image8& a, const core::Image8& b) {
    std::size_t inter = 0, uni = 0;
    for (std::size_t i = 0; i < a.data.size(); ++i) {
        const bool x = a.data[i] > 127, y = b.data[i] > 127;
        inter += x && y;
        uni += x || y;
    }
    return uni ? static_cast<double>(inter) / uni : 0.0;
}

Eigen::Vector2d pt(const nlohmann::json& j) { return {j[0].get<double>(), j[1].get<double>()}; }

// Mean front landmark error over all 68 points, in face heights.
double frontError(const detect::FrontDetection& d, const Fixture& f) {
    double sum = 0;
    for (int i = 0; i < 68; ++i)
        sum += (d.landmarks[i].position - pt(f.meta["landmarks"]["front"][i])).norm();
    return sum / 68 / f.meta["face_height_px"].get<double>();
}

// Classic detector error on the points it is asked for: eye centres, nose tip, mouth corners.
double classicError(const detect::FrontDetection& d, const Fixture& f) {
    const auto& gt = f.meta["landmarks"]["front"];
    auto gtEye = [&](int first) {
        Eigen::Vector2d s = Eigen::Vector2d::Zero();
        for (int i = first; i < first + 6; ++i) s += pt(gt[i]);
        return Eigen::Vector2d(s / 6);
    };
    const double e = (d.eyeCentre(true) - gtEye(36)).norm() + (d.eyeCentre(false) - gtEye(42)).norm() +
                     (d.landmarks[30].position - pt(gt[30])).norm() +
                     (d.landmarks[48].position - pt(gt[48])).norm() +
                     (d.landmarks[54].position - pt(gt[54])).norm();
    return e / 5 / f.meta["face_height_px"].get<double>();
}

const char* kProfileNames[] = {"pronasale", "nasion", "subnasale", "stomion", "pogonion", "menton"};

double profileError(const detect::ProfileDetection& p, const Fixture& f,
                    std::map<std::string, double>* each = nullptr) {
    double sum = 0;
    const double H = f.meta["head_height_px"].get<double>();
    for (const char* n : kProfileNames) {
        auto it = p.landmarks.find(n);
        const double e = it == p.landmarks.end()
                             ? 1.0
                             : (it->second.position - pt(f.meta["landmarks"]["profile"][n])).norm() / H;
        if (each) (*each)[n] = e;
        sum += e;
    }
    return sum / std::size(kProfileNames);
}

detect::DetectParams paramsFor(const Fixture& f) {
    detect::DetectParams p;
    p.profileSide = *detect::profileSideFromString(f.meta["profile_side"].get<std::string>());
    return p;
}

class Accuracy : public ::testing::TestWithParam<std::string> {};

TEST_P(Accuracy, DlibFrontProfileSilhouettes) {
    double fe = 0, pe = 0, ce = 0, iouF = 1, iouP = 1;
    std::map<std::string, double> perName;
    int n = 0;
    std::printf("| seed | camera | front err %% | classic err %% | profile err %% | IoU front | IoU profile |\n");
    for (int seed : seeds()) {
        const Fixture& f = fixture(seed, GetParam());
        detect::DetectInput in;
        in.front = &f.front;
        in.profile = &f.profile;
        auto r = detect::detect(in, paramsFor(f));
        ASSERT_TRUE(r.ok()) << "seed " << seed << ": " << r.error().code << ": " << r.error().message;
        EXPECT_EQ(r->front.detector, "dlib");
        std::map<std::string, double> each;
        const double e1 = frontError(r->front, f), e2 = profileError(r->profile, f, &each);
        const double i1 = iou(r->frontSilhouette.mask, f.gtFront);
        const double i2 = iou(r->profileSilhouette.mask, f.gtProfile);
        detect::DetectParams cp = paramsFor(f);
        cp.detector = detect::FrontDetector::Classic;
        std::vector<detect::Warning> w;
        auto c = detect::detectFront(f.front, cp, w);
        ASSERT_TRUE(c.ok()) << "classic, seed " << seed << ": " << c.error().message;
        const double e3 = classicError(*c, f);
        std::printf("| %d | %s | %.2f | %.2f | %.2f | %.4f | %.4f |\n", seed, GetParam().c_str(),
                    100 * e1, 100 * e3, 100 * e2, i1, i2);
        for (auto& [k, v] : each) perName[k] += v;
        fe += e1, pe += e2, ce += e3, ++n;
        iouF = std::min(iouF, i1), iouP = std::min(iouP, i2);
        EXPECT_GE(i1, 0.97) << "front silhouette, seed " << seed;
        EXPECT_GE(i2, 0.97) << "profile silhouette, seed " << seed;
    }
    std::printf("per profile landmark (mean %% of head height):");
    for (auto& [k, v] : perName) std::printf(" %s %.2f", k.c_str(), 100 * v / n);
    std::printf("\n");
    EXPECT_LE(fe / n, 0.02) << "front landmark error, mean over seeds";
    EXPECT_LE(pe / n, 0.02) << "profile landmark error, mean over seeds";
    EXPECT_LE(ce / n, 0.05) << "classic front error, mean over seeds";
}

INSTANTIATE_TEST_SUITE_P(Cameras, Accuracy, ::testing::Values("ortho", "pinhole"));

}  // namespace
