#include "headbooth/pipeline/synth/calibration_target.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "headbooth/pipeline/core/view_json.h"
#include "headbooth/pipeline/synth/fixture.h"
#include "headbooth/pipeline/synth/random.h"
#include "headbooth/pipeline/synth/render.h"
#include "headbooth/parallel.h"

namespace headbooth::pipeline::synth {

namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// One photograph of the board through `view` (pinhole): per sample, the viewing ray meets the
/// board plane; dark/light squares, a white margin of one square around the pattern, the booth
/// wall elsewhere. Shading: ambient + a flash term ∝ cos(angle to the camera). Linear 0..255.
core::ImageF renderBoard(const core::View& view, const Eigen::Isometry3d& pose,
                         const registration::BoardSpec& b, int ss, int threads,
                         const Backdrop& backdrop) {
    core::ImageF img(view.width, view.height, 3, 0.f);
    const core::ImageF wall = backdropAlbedo(view.width, view.height, backdrop);
    const Eigen::Matrix3d Rt = view.R.transpose();
    const Eigen::Vector3d C = view.centre();
    const Eigen::Vector3d origin = pose.translation();
    const Eigen::Vector3d bx = pose.linear().col(0), by = pose.linear().col(1),
                          bz = pose.linear().col(2);
    const double s = b.squareMm;
    const double cosView = std::abs(bz.dot((C - origin).normalized()));
    const float shade = static_cast<float>(0.35 + 0.55 * cosView);
    parallelForEach(view.height, threads, [&](int y) {
        for (int x = 0; x < view.width; ++x) {
            double sum = 0;
            int onBoard = 0;
            for (int sy = 0; sy < ss; ++sy)
                for (int sx = 0; sx < ss; ++sx) {
                    const double u = x + (sx + 0.5) / ss - 0.5, v = y + (sy + 0.5) / ss - 0.5;
                    const Eigen::Vector3d d =
                        Rt * Eigen::Vector3d((u - view.cx) / view.fx, (v - view.cy) / view.fy, 1);
                    const double den = d.dot(bz);
                    if (std::abs(den) < 1e-12) continue;
                    const double lambda = (origin - C).dot(bz) / den;
                    if (lambda <= 0) continue;
                    const Eigen::Vector3d P = C + lambda * d - origin;
                    const double qx = P.dot(bx) / s, qy = P.dot(by) / s;
                    // Full-board squares 0..cornersX (x) and 0..cornersY (y); margin one square.
                    const double fx = std::floor(qx) + 1, fy = std::floor(qy) + 1;
                    if (fx < -1 || fy < -1 || fx > b.cornersX + 1 || fy > b.cornersY + 1) continue;
                    ++onBoard;
                    const bool pattern = fx >= 0 && fy >= 0 && fx <= b.cornersX && fy <= b.cornersY;
                    const bool dark =
                        pattern && (static_cast<long>(fx) + static_cast<long>(fy)) % 2 == 0;
                    sum += dark ? 0.08 : 0.85;
                }
            const float cover = static_cast<float>(onBoard) / (ss * ss);
            const float albedo = onBoard ? static_cast<float>(sum / onBoard) : 0.f;
            for (int c = 0; c < 3; ++c) {
                const float w = wall.at(x, y, c) * 255.f * 0.55f;
                img.at(x, y, c) = cover * 255.f * albedo * shade + (1 - cover) * w;
            }
        }
    }, 1);
    return img;
}

}  // namespace

Result<CalibrationTarget> renderCalibrationTarget(const TemplateSource& src,
                                                  const CalibrationTargetOptions& o) {
    FixtureOptions fo;
    fo.seed = o.seed;
    fo.width = o.width;
    fo.height = o.height;
    fo.camera = core::Projection::Pinhole;
    fo.profileSide = o.profileSide;
    if (auto v = validate(fo); !v) return v.error();
    if (o.poses < 1 || o.poses > 50)
        return makeError(Errc::BadInput, "calibration target: " + std::to_string(o.poses) +
                                             " poses requested, give 1..50");
    if (o.board.cornersX < 3 || o.board.cornersY < 3 || !(o.board.squareMm > 0))
        return makeError(Errc::BadInput,
                         "calibration target: the board needs at least 3×3 inner corners and a "
                         "positive square size");
    // The cameras of that seed's pinhole fixture (they depend on the person's head size).
    const core::Mesh person = deformTemplate(src, samplePerson(o.seed));
    const std::vector<core::View> views = fixtureViews(src, person, fo);
    CalibrationTarget t;
    t.front = views[0];
    t.profile = views[1];

    // Where the head is: both cameras look at it.
    const Eigen::Vector3d head =
        0.5 * (t.front.centre() + t.front.R.transpose() * Eigen::Vector3d(0, 0, 1000.0) +
               t.profile.centre() + t.profile.R.transpose() * Eigen::Vector3d(0, 0, 1000.0));
    const Eigen::Vector3d toFront = (t.front.centre() - head).normalized();
    const Eigen::Vector3d toProfile = (t.profile.centre() - head).normalized();
    Rng rng(hash64(o.seed, 0xB0A4D));
    Backdrop backdrop;
    backdrop.seed = hash64(o.seed, 0xBAC7);
    const SensorNoise noise;
    const double w = (o.board.cornersX - 1) * o.board.squareMm,
                 h = (o.board.cornersY - 1) * o.board.squareMm;
    for (int k = 0; k < o.poses; ++k) {
        // Printed side facing between the cameras, turned towards one of them by up to ±15°,
        // tilted up/down by up to ±20°, turned in its plane by up to ±25°.
        const double mix = 0.5 + rng.uniform(-0.17, 0.17);
        Eigen::Vector3d n = ((1 - mix) * toFront + mix * toProfile).normalized();
        const Eigen::Vector3d up(0, 1, 0);
        n = (Eigen::AngleAxisd(rng.uniform(-20, 20) * kPi / 180, up.cross(n).normalized()) * n)
                .normalized();
        Eigen::Vector3d xAxis = up.cross(n).normalized();
        xAxis = Eigen::AngleAxisd(rng.uniform(-25, 25) * kPi / 180, n) * xAxis;
        const Eigen::Vector3d zAxis = -n;
        const Eigen::Vector3d yAxis = zAxis.cross(xAxis);
        Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
        pose.linear().col(0) = xAxis;
        pose.linear().col(1) = yAxis;
        pose.linear().col(2) = zAxis;
        const Eigen::Vector3d centre =
            head +
            Eigen::Vector3d(rng.uniform(-40, 40), rng.uniform(-50, 50), rng.uniform(-40, 40));
        pose.translation() = centre - 0.5 * w * xAxis - 0.5 * h * yAxis;
        t.poses.push_back(pose);
        for (int cam = 0; cam < 2; ++cam) {
            const core::View& v = cam == 0 ? t.front : t.profile;
            const core::ImageF img =
                renderBoard(v, pose, o.board, o.supersample, o.threads, backdrop);
            (cam == 0 ? t.frontImages : t.profileImages)
                .push_back(expose(img, noise, hash64(o.seed, 0xCA1, k * 2 + cam)));
        }
    }
    return t;
}

Result<nlohmann::json> writeCalibrationTarget(const TemplateSource& src,
                                              const CalibrationTargetOptions& o,
                                              const std::string& dirName, bool force) {
    const fs::path dir(dirName);
    std::error_code ec;
    if (fs::exists(dir, ec)) {
        if (!fs::is_directory(dir, ec))
            return makeError(Errc::OutputNotDirectory, dirName + ": exists and is not a directory");
        if (!fs::is_empty(dir, ec) && !force)
            return makeError(Errc::OutputNotEmpty,
                             dirName +
                                 ": the output directory is not empty; choose an empty or "
                                 "new directory, or pass --force to overwrite");
    }
    auto t = renderCalibrationTarget(src, o);
    if (!t) return t.error();
    fs::create_directories(dir, ec);
    if (ec) return makeError(Errc::WriteFailed, dirName + ": cannot create: " + ec.message());
    nlohmann::json poses = nlohmann::json::array();
    for (std::size_t k = 0; k < t->poses.size(); ++k) {
        char num[24];
        std::snprintf(num, sizeof num, "%02zu", k);
        const std::string f = std::string("front_") + num + ".png",
                          p = std::string("profile_") + num + ".png";
        for (const auto& [name, img] :
             {std::pair{f, &t->frontImages[k]}, std::pair{p, &t->profileImages[k]}})
            if (auto w = core::writeImage((dir / name).string(), *img); !w)
                return makeError(Errc::WriteFailed,
                                 (dir / name).string() + ": " + w.error().message);
        const Eigen::Matrix3d R = t->poses[k].linear();
        const Eigen::Vector3d tr = t->poses[k].translation();
        poses.push_back({{"front", f},
                         {"profile", p},
                         {"R",
                          {{R(0, 0), R(0, 1), R(0, 2)},
                           {R(1, 0), R(1, 1), R(1, 2)},
                           {R(2, 0), R(2, 1), R(2, 2)}}},
                         {"t", {tr.x(), tr.y(), tr.z()}}});
    }
    nlohmann::json j = {
        {"format", "headbooth-calibration-target/1"},
        {"seed", o.seed},
        {"width", o.width},
        {"height", o.height},
        {"profile_side", core::toString(o.profileSide)},
        {"board",
         {{"type", "chessboard"},
          {"inner_corners", {o.board.cornersX, o.board.cornersY}},
          {"square_mm", o.board.squareMm}}},
        {"views", {{"front", core::toJson(t->front)}, {"profile", core::toJson(t->profile)}}},
        {"poses", poses}};
    const fs::path tmp = dir / ".target.json.tmp";
    {
        std::ofstream out(tmp, std::ios::trunc);
        out << j.dump(2) << "\n";
        if (!out)
            return makeError(Errc::WriteFailed, (dir / "target.json").string() + ": write failed");
    }
    fs::rename(tmp, dir / "target.json", ec);
    if (ec)
        return makeError(Errc::WriteFailed, (dir / "target.json").string() + ": " + ec.message());
    return j;
}

}  // namespace headbooth::pipeline::synth
