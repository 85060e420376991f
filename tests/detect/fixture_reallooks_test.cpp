// Front detection on synthetic fixtures that look like the real booth photographs
// (`fixtures synth --dark-hair --dark-backdrop --curtain-folds --flash-falloff --yaw`, at
// 972×544 as JPEG): the front silhouette keeps dark hair on a dark folded curtain, a face
// turned by 10° is not "turned", open eyes are not "closed", and painted-shut eyes still are.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "fixture_util.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/image_cv.h"
#include "headbooth/pipeline/detect/detect.h"
#include "headbooth_test/paths.h"
#include "headbooth_test/scratch.h"

using headbooth::Errc;
using headbooth::errcName;

namespace {

using namespace headbooth::pipeline;
namespace fs = std::filesystem;

struct Looks {
    core::Image8 front;
    core::Image8 gtFront;
    nlohmann::json meta;
};

const char* kLooks = "--dark-hair --dark-backdrop --curtain-folds --flash-falloff";

// A fixture of `seed` with `extra` options at the real photographs' size and JPEG quality,
// generated once per process by the CLI.
const Looks& looks(int seed, const std::string& extra) {
    static std::mutex m;
    static std::map<std::string, Looks> cache;
    std::lock_guard lock(m);
    const std::string key = std::to_string(seed) + extra;
    if (auto it = cache.find(key); it != cache.end()) return it->second;
    static const headbooth::test::ScratchDir root("headbooth_reallooks_");
    const fs::path dir = root.path() / std::to_string(cache.size());
    fs::remove_all(dir);
    const std::string cmd = (headbooth::test::binaryDir() / "bin/headbooth").string() + " fixtures synth" +
                            " --seed " + std::to_string(seed) + " --camera pinhole" +
                            " --size 972x544 --jpeg-quality 75 " + extra + " --out " +
                            dir.string() + " > /dev/null";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    Looks l;
    std::ifstream(dir / "fixture.json") >> l.meta;
    l.front =
        core::readImage((dir / l.meta["images"]["front"].get<std::string>()).string()).value();
    l.gtFront =
        core::readImage(
            (dir / l.meta["ground_truth"]["silhouette_front"].get<std::string>()).string(), true)
            .value();
    fs::remove_all(dir);
    return cache.emplace(key, std::move(l)).first->second;
}

bool has(const std::vector<detect::Warning>& w, const std::string& code) {
    for (const auto& x : w)
        if (errcName(x.code) == code) return true;
    return false;
}

// Front detection and silhouette of a fixture; nullopt (with the failure recorded) when either
// step refuses.
struct FrontResult {
    detect::FrontDetection det;
    detect::Silhouette sil;
};
std::optional<FrontResult> frontOf(const Looks& l, int seed, std::vector<detect::Warning>& w) {
    detect::DetectParams p;
    auto det = detect::detectFront(l.front, p, w);
    if (!det.ok()) {
        ADD_FAILURE() << "seed " << seed << ": " << det.error().message;
        return std::nullopt;
    }
    detect::SegmentHints hints;
    hints.face = &*det;
    auto sil = detect::segmentHead(l.front, hints, p, w);
    if (!sil.ok()) {
        ADD_FAILURE() << "seed " << seed << ": " << sil.error().message;
        return std::nullopt;
    }
    return FrontResult{std::move(*det), std::move(*sil)};
}

// Dark hair on a dark, folded, unevenly lit curtain: the silhouette must keep the hair. The
// GrabCut on colour alone, seeded from the face box, lost the dark top of the head here.
TEST(RealLooks, FrontSilhouetteKeepsDarkHairOnDarkCurtain) {
    double meanTopError = 0;
    for (int seed : {1, 2, 3}) {
        const Looks& l = looks(seed, kLooks);
        std::vector<detect::Warning> w;
        const auto r = frontOf(l, seed, w);
        if (!r) continue;
        const detect::FrontDetection& det = r->det;
        const detect::Silhouette& sil = r->sil;
        const double v = detect_test::iou(sil.mask, l.gtFront);
        // The top of the head (the dark crown on the dark curtain) is what a colour-only cut
        // leaves out: its row must be within 6 % of the head height of the truth (0 / 3.3 /
        // 0.8 % on seeds 1 / 2 / 3), and the open eyes must not read as closed. The IoU bound
        // needs the refinement's half-way condition (silhouette_front.cpp): without it the
        // outline takes in the JPEG's blur round the head (IoU 0.926–0.942; with it 0.962).
        int gtTop = -1;
        for (int y = 0; y < l.gtFront.height && gtTop < 0; ++y)
            for (int x = 0; x < l.gtFront.width; ++x)
                if (l.gtFront.data[static_cast<std::size_t>(y) * l.gtFront.width + x] > 127) {
                    gtTop = y;
                    break;
                }
        const double headH = l.meta["head_height_px"].get<double>();
        std::printf("seed %d: front IoU %.4f, top %d (truth %d) (%s)\n", seed, v, sil.box.y, gtTop,
                    toString(sil.method));
        const double topError = std::abs(sil.box.y - gtTop) / headH;
        meanTopError += topError / 3;
        EXPECT_LE(topError, 0.06) << "seed " << seed;
        EXPECT_GE(v, 0.95) << "seed " << seed;
        EXPECT_FALSE(has(w, "EyesClosed")) << "seed " << seed;
        EXPECT_FALSE(has(w, "FaceTurned")) << "seed " << seed << " yaw " << det.yawDeg;
    }
    EXPECT_LE(meanTopError, 0.03);
}

// GrabCut seeds its colour models from the thread's RNG. A photograph must give the same outline
// whatever ran on the thread before it (the gallery and the batch run many pairs per worker).
TEST(RealLooks, FrontSilhouetteDoesNotDependOnWhatRanBefore) {
    for (int seed : {1, 2, 3}) {
        const Looks& l = looks(seed, kLooks);
        std::vector<cv::Mat> masks;
        for (const std::uint64_t state : {1ull, 0x5DEECE66Dull, 987654321ull}) {
            cv::theRNG() = cv::RNG(state);
            std::vector<detect::Warning> w;
            const auto r = frontOf(l, seed, w);
            if (!r) return;
            masks.push_back(core::toMat(r->sil.mask).clone());
        }
        for (std::size_t i = 1; i < masks.size(); ++i)
            EXPECT_EQ(cv::countNonZero(masks[0] != masks[i]), 0)
                << "seed " << seed << ": the outline changed with the RNG's state " << i;
    }
}

// A visitor facing the camera within ±10° is not asked to turn (real faces looking at the
// camera reach 20°); 35° still is.
TEST(RealLooks, TenDegreesIsNotTurnedThirtyFiveIs) {
    for (const double yaw : {-10.0, 10.0, 35.0}) {
        const Looks& l = looks(2, std::string(kLooks) + " --yaw " + std::to_string(yaw));
        EXPECT_DOUBLE_EQ(l.meta["looks"]["yaw_deg"].get<double>(), yaw);
        detect::DetectParams p;
        std::vector<detect::Warning> w;
        auto det = detect::detectFront(l.front, p, w);
        ASSERT_TRUE(det.ok()) << "yaw " << yaw << ": " << det.error().message;
        std::printf("yaw %.0f: estimated %.1f\n", yaw, det->yawDeg);
        EXPECT_EQ(has(w, "FaceTurned"), std::abs(yaw) > 30)
            << "yaw " << yaw << " estimated " << det->yawDeg;
        EXPECT_GT(det->yawDeg * yaw, 0) << "the turn's direction, yaw " << yaw;
        EXPECT_FALSE(has(w, "EyesClosed")) << "yaw " << yaw;
    }
}

// Painted-shut eyes on the real-looking fixture are still caught.
TEST(RealLooks, ClosedEyesAreCaught) {
    const Looks& l = looks(1, kLooks);
    cv::Mat a = core::toMat(l.front).clone();
    const auto& gt = l.meta["landmarks"]["front"];
    detect_test::paintEyesShut(a, gt);
    detect::DetectParams p;
    std::vector<detect::Warning> w;
    auto det = detect::detectFront(core::fromMat8(a), p, w);
    ASSERT_TRUE(det.ok()) << det.error().message;
    EXPECT_TRUE(has(w, "EyesClosed")) << "open eyes found: " << det->openEyes;
    EXPECT_EQ(det->openEyes, 0);
}

}  // namespace
