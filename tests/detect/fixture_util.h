#pragma once
// Helpers of the detection fixture tests: fixtures generated once per process by the CLI,
// metrics against their ground truth.
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/detect/detect.h"
#include "headbooth_test/paths.h"

namespace detect_test {

using namespace headbooth::pipeline;
namespace fs = std::filesystem;

inline std::string env(const char* name, const std::string& fallback) {
    const char* v = std::getenv(name);
    return v && *v ? v : fallback;
}

inline std::vector<int> seeds() {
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

// Generates (once per process) and loads fixture `seed` with camera `camera` and the further
// `fixtures synth` options `extra` (e.g. "--profile-panel").
inline const Fixture& fixture(int seed, const std::string& camera, const std::string& extra = "") {
    static std::mutex m;
    static std::map<std::string, Fixture> cache;
    static const fs::path root =
        fs::temp_directory_path() / ("headbooth_detect_fx_" + std::to_string(::getpid()));
    // Removed when the test binary exits (HEADBOOTH_DETECT_KEEP=1 keeps them for a look).
    static const struct Cleanup {
        fs::path dir;
        ~Cleanup() {
            std::error_code ec;
            if (env("HEADBOOTH_DETECT_KEEP", "").empty()) fs::remove_all(dir, ec);
        }
    } cleanup{root};
    std::lock_guard lock(m);
    std::string key = camera + std::to_string(seed);
    for (char c : extra) key += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
    Fixture f;
    f.dir = root / key;
    const std::string cli =
        env("HEADBOOTH_CLI", (headbooth::test::binaryDir() / "bin/headbooth").string());
    const std::string cmd = cli + " fixtures synth --seed " + std::to_string(seed) + " --out " +
                            f.dir.string() + " --size " + env("HEADBOOTH_DETECT_SIZE", "800x600") +
                            " --camera " + camera + " " + extra + " > /dev/null";
    fs::remove_all(f.dir);
    const int rc = std::system(cmd.c_str());
    EXPECT_EQ(rc, 0) << cmd;
    std::ifstream(f.dir / "fixture.json") >> f.meta;
    f.front =
        core::readImage((f.dir / f.meta["images"]["front"].get<std::string>()).string()).value();
    f.profile =
        core::readImage((f.dir / f.meta["images"]["profile"].get<std::string>()).string()).value();
    f.gtFront =
        core::readImage(
            (f.dir / f.meta["ground_truth"]["silhouette_front"].get<std::string>()).string(), true)
            .value();
    f.gtProfile =
        core::readImage(
            (f.dir / f.meta["ground_truth"]["silhouette_profile"].get<std::string>()).string(),
            true)
            .value();
    return cache.emplace(key, std::move(f)).first->second;
}

inline double iou(const core::Image8& a, const core::Image8& b) {
    std::size_t inter = 0, uni = 0;
    for (std::size_t i = 0; i < a.data.size(); ++i) {
        const bool x = a.data[i] > 127, y = b.data[i] > 127;
        inter += x && y;
        uni += x || y;
    }
    return uni ? static_cast<double>(inter) / uni : 0.0;
}

inline Eigen::Vector2d pt(const nlohmann::json& j) {
    return {j[0].get<double>(), j[1].get<double>()};
}

// Mean front landmark error over all 68 points, in face heights. The jaw line 0–16 is a
// contour (docs/architecture.md §12.4): its points count by their distance to the ground-truth jaw
// polyline; the inner points 17–67 by their distance to the ground-truth point.
inline double segmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                              const Eigen::Vector2d& b) {
    const Eigen::Vector2d d = b - a;
    const double t =
        d.squaredNorm() > 0 ? std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
    return (p - a - t * d).norm();
}

inline double frontError(const detect::FrontDetection& d, const Fixture& f,
                         double* inner = nullptr) {
    const auto& gt = f.meta["landmarks"]["front"];
    double jaw = 0, in = 0;
    for (int i = 0; i <= 16; ++i) {
        double best = 1e18;
        for (int j = 0; j < 16; ++j)
            best =
                std::min(best, segmentDistance(d.landmarks[i].position, pt(gt[j]), pt(gt[j + 1])));
        jaw += best;
    }
    for (int i = 17; i < 68; ++i) in += (d.landmarks[i].position - pt(gt[i])).norm();
    const double fh = f.meta["face_height_px"].get<double>();
    if (inner) *inner = in / 51 / fh;
    return (jaw + in) / 68 / fh;
}

// Classic detector error on the points it is asked for: eye centres, nose tip, mouth corners.
inline double classicError(const detect::FrontDetection& d, const Fixture& f) {
    const auto& gt = f.meta["landmarks"]["front"];
    auto gtEye = [&](int first) {
        Eigen::Vector2d s = Eigen::Vector2d::Zero();
        for (int i = first; i < first + 6; ++i) s += pt(gt[i]);
        return Eigen::Vector2d(s / 6);
    };
    const double e = (d.eyeCentre(true) - gtEye(36)).norm() +
                     (d.eyeCentre(false) - gtEye(42)).norm() +
                     (d.landmarks[30].position - pt(gt[30])).norm() +
                     (d.landmarks[48].position - pt(gt[48])).norm() +
                     (d.landmarks[54].position - pt(gt[54])).norm();
    return e / 5 / f.meta["face_height_px"].get<double>();
}

inline const char* kProfileNames[] = {"pronasale", "nasion",   "subnasale",
                                      "stomion",   "pogonion", "menton"};

inline double profileError(const detect::ProfileDetection& p, const Fixture& f,
                           std::map<std::string, double>* each = nullptr) {
    double sum = 0;
    const double H = f.meta["head_height_px"].get<double>();
    for (const char* n : kProfileNames) {
        auto it = p.landmarks.find(n);
        const double e =
            it == p.landmarks.end()
                ? 1.0
                : (it->second.position - pt(f.meta["landmarks"]["profile"][n])).norm() / H;
        if (each) (*each)[n] = e;
        sum += e;
    }
    return sum / std::size(kProfileNames);
}

// Paints each eye of a front photograph (BGR) over with skin from just below it and draws the
// closed lid's lash line; `gt` = the fixture's ground-truth front landmarks.
inline void paintEyesShut(cv::Mat& a, const nlohmann::json& gt) {
    for (int first : {36, 42}) {
        std::vector<cv::Point> eye;
        for (int i = first; i < first + 6; ++i)
            eye.emplace_back(cvRound(gt[i][0].get<double>()), cvRound(gt[i][1].get<double>()));
        const cv::Rect box = cv::boundingRect(eye);
        const int pad = box.height;
        const cv::Rect region(box.x - pad, box.y - pad / 2, box.width + 2 * pad, box.height + pad);
        const cv::Scalar skin = cv::mean(a(cv::Rect(box.x, box.br().y + pad, box.width, pad)));
        cv::ellipse(a,
                    cv::RotatedRect(cv::Point2f(box.x + box.width / 2.f, box.y + box.height / 2.f),
                                    cv::Size2f(region.width, region.height), 0),
                    skin, cv::FILLED, cv::LINE_AA);
        cv::line(a, eye[0], eye[3], cv::Scalar(40, 40, 50), std::max(1, box.height / 6),
                 cv::LINE_AA);
    }
}

inline detect::DetectParams paramsFor(const Fixture& f) {
    detect::DetectParams p;
    p.profileSide = *detect::profileSideFromString(f.meta["profile_side"].get<std::string>());
    return p;
}

}  // namespace detect_test
