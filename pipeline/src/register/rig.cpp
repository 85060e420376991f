#include "headbooth/pipeline/register/rig.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/core/image_cv.h"
#include "headbooth/pipeline/core/view_json.h"
#include "headbooth/utc_time.h"

namespace headbooth::pipeline::registration {

namespace fs = std::filesystem;

namespace {

cv::Mat grey(const core::Image8& img) {
    cv::Mat m = core::toMat(img);
    if (m.channels() == 3) {
        cv::Mat g;
        cv::cvtColor(m, g, cv::COLOR_BGR2GRAY);
        return g;
    }
    return m;
}

double meanIn(const cv::Mat& g, const std::vector<cv::Point2f>& quad) {
    std::vector<cv::Point> poly;
    for (const auto& p : quad) poly.emplace_back(cvRound(p.x), cvRound(p.y));
    cv::Mat mask = cv::Mat::zeros(g.size(), CV_8U);
    cv::fillConvexPoly(mask, poly, cv::Scalar(255));
    cv::erode(mask, mask, cv::Mat(), cv::Point(-1, -1), 1);
    return cv::mean(g, mask)[0];
}

}  // namespace

std::optional<std::vector<Eigen::Vector2d>> findBoard(const core::Image8& image,
                                                      const BoardSpec& b) {
    if (image.empty() || b.cornersX < 2 || b.cornersY < 2) return std::nullopt;
    const cv::Mat g = grey(image);
    const cv::Size size(b.cornersX, b.cornersY);
    std::vector<cv::Point2f> c;
    // Fast path: the classic detector on a half-size copy (a booth photo of a board is large
    // and sharp), corners refined at full resolution. Half-size pixel i covers full-size pixels
    // 2i and 2i + 1, so its centre is at 2i + 0.5. Slow path: the sector-based detector
    // (findChessboardCornersSB) at full size, which copes with blur and uneven light.
    cv::Mat half;
    cv::resize(g, half, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
    bool found = cv::findChessboardCorners(
        half, size, c,
        cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
    if (found) {
        for (auto& p : c) p = 2.f * p + cv::Point2f(0.5f, 0.5f);
        cv::cornerSubPix(
            g, c, cv::Size(7, 7), cv::Size(-1, -1),
            cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 60, 0.001));
    } else {
        found = cv::findChessboardCornersSB(
            g, size, c,
            cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY);
    }
    if (!found || static_cast<int>(c.size()) != b.cornersX * b.cornersY) return std::nullopt;
    const int nx = b.cornersX, ny = b.cornersY;
    auto at = [&](int i, int j) -> cv::Point2f& { return c[static_cast<std::size_t>(j * nx + i)]; };
    // Board seen from its printed side: with x along a row and y down the columns, the image
    // turn from x to y is clockwise (z away from the camera). OpenCV may start at any corner;
    // normalise the handedness first (reverse the rows), then the 180° ambiguity by colour.
    const cv::Point2f dx = at(1, 0) - at(0, 0), dy = at(0, 1) - at(0, 0);
    if (dx.x * dy.y - dx.y * dy.x < 0) {
        std::vector<cv::Point2f> r(c.size());
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) r[j * nx + i] = c[(ny - 1 - j) * nx + i];
        c = r;
    }
    // The square between corners (0,0)–(1,1) is dark (the same colour as the board's corner
    // square next to corner (0,0)); the one beside it is light.
    const double a = meanIn(g, {at(0, 0), at(1, 0), at(1, 1), at(0, 1)});
    const double s = meanIn(g, {at(1, 0), at(2, 0), at(2, 1), at(1, 1)});
    if (a > s) std::reverse(c.begin(), c.end());
    std::vector<Eigen::Vector2d> out;
    out.reserve(c.size());
    for (const auto& p : c) out.emplace_back(p.x, p.y);
    return out;
}

Result<Rig> calibrateRig(const std::vector<BoardPair>& pairs, const CalibrateParams& params) {
    const BoardSpec& b = params.board;
    if (pairs.empty()) return makeError(Errc::BadInput, "rig calibration: no image pairs given");
    if (b.cornersX < 2 || b.cornersY < 2 || !(b.squareMm > 0))
        return makeError(Errc::BadInput,
                         "rig calibration: the board needs at least 2×2 inner corners "
                         "and a positive square size");
    const cv::Size frontSize(pairs[0].front.width, pairs[0].front.height),
        profileSize(pairs[0].profile.width, pairs[0].profile.height);
    std::vector<cv::Point3f> board;
    for (int j = 0; j < b.cornersY; ++j)
        for (int i = 0; i < b.cornersX; ++i) {
            const Eigen::Vector3d p = b.corner(i, j);
            board.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), 0.f);
        }
    std::vector<std::vector<cv::Point3f>> obj;
    std::vector<std::vector<cv::Point2f>> imgF, imgP;
    std::vector<std::string> notFound;
    Rig rig;
    for (const BoardPair& p : pairs) {
        if (p.front.width != frontSize.width || p.front.height != frontSize.height)
            return makeError(
                Errc::BadInput,
                "rig calibration: " + p.frontName + " is " + std::to_string(p.front.width) + "x" +
                    std::to_string(p.front.height) + ", the other front " + "images are " +
                    std::to_string(frontSize.width) + "x" + std::to_string(frontSize.height));
        if (p.profile.width != profileSize.width || p.profile.height != profileSize.height)
            return makeError(
                Errc::BadInput,
                "rig calibration: " + p.profileName + " is " + std::to_string(p.profile.width) +
                    "x" + std::to_string(p.profile.height) + ", the other profile images are " +
                    std::to_string(profileSize.width) + "x" + std::to_string(profileSize.height));
        const auto f = findBoard(p.front, b);
        const auto q = findBoard(p.profile, b);
        if (!f) notFound.push_back(p.frontName);
        if (!q) notFound.push_back(p.profileName);
        if (!f || !q) continue;
        std::vector<cv::Point2f> a, c;
        for (const auto& v : *f)
            a.emplace_back(static_cast<float>(v.x()), static_cast<float>(v.y()));
        for (const auto& v : *q)
            c.emplace_back(static_cast<float>(v.x()), static_cast<float>(v.y()));
        obj.push_back(board);
        imgF.push_back(std::move(a));
        imgP.push_back(std::move(c));
        rig.files.emplace_back(p.frontName, p.profileName);
    }
    const std::string boardName = std::to_string(b.cornersX) + "x" + std::to_string(b.cornersY) +
                                  " chessboard (inner corners)";
    if (static_cast<int>(obj.size()) < params.minPairs) {
        std::string list;
        for (std::size_t i = 0; i < notFound.size(); ++i) list += (i ? ", " : "") + notFound[i];
        return makeError(Errc::BoardNotFound,
                         "rig calibration: the " + boardName + " was found in both images of " +
                             std::to_string(obj.size()) + " of " + std::to_string(pairs.size()) +
                             " pairs, need at least " + std::to_string(params.minPairs) +
                             (list.empty() ? std::string() : "; not found in: " + list));
    }
    const int flags =
        cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_K1 | cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3;
    cv::Mat Kf, Df, Kp, Dp, R, T, E, F;
    std::vector<cv::Mat> rv, tv;
    try {
        rig.frontRmsPx = cv::calibrateCamera(obj, imgF, frontSize, Kf, Df, rv, tv, flags);
        rig.profileRmsPx = cv::calibrateCamera(obj, imgP, profileSize, Kp, Dp, rv, tv, flags);
        rig.stereoRmsPx = cv::stereoCalibrate(obj, imgF, imgP, Kf, Df, Kp, Dp, frontSize, R, T, E,
                                              F, cv::CALIB_FIX_INTRINSIC);
    } catch (const cv::Exception& e) {
        return makeError(Errc::CalibrationFailed,
                         std::string("rig calibration: OpenCV: ") + e.what());
    }
    auto view = [](const char* name, const cv::Size& s, const cv::Mat& K) {
        core::View v;
        v.name = name;
        v.width = s.width;
        v.height = s.height;
        v.projection = core::Projection::Pinhole;
        v.fx = K.at<double>(0, 0);
        v.fy = K.at<double>(1, 1);
        v.cx = K.at<double>(0, 2);
        v.cy = K.at<double>(1, 2);
        return v;
    };
    rig.front = view("front", frontSize, Kf);
    rig.profile = view("profile", profileSize, Kp);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) rig.profile.R(r, c) = R.at<double>(r, c);
        rig.profile.t(r) = T.at<double>(r, 0);
    }
    for (const core::View* v : {&rig.front, &rig.profile})
        if (!(v->fx > 0 && v->fy > 0) || !std::isfinite(v->fx) || !std::isfinite(v->cx) ||
            !v->t.allFinite())
            return makeError(Errc::CalibrationFailed,
                             std::string("rig calibration: degenerate ") + v->name + " camera");
    if (rig.profile.t.norm() < 1.0)
        return makeError(Errc::CalibrationFailed,
                         "rig calibration: the two cameras come out at the same place; were the "
                         "front and profile images swapped or taken by one camera?");
    rig.side = params.side;
    rig.board = b;
    rig.pairsUsed = static_cast<int>(obj.size());
    rig.created = utcTimestamp();
    return rig;
}

nlohmann::json toJson(const Rig& rig) {
    nlohmann::json files = nlohmann::json::array();
    for (const auto& [f, p] : rig.files) files.push_back({f, p});
    return {
        {"format", "headbooth-rig/1"},
        {"created", rig.created},
        {"board",
         {{"type", "chessboard"},
          {"inner_corners", {rig.board.cornersX, rig.board.cornersY}},
          {"square_mm", rig.board.squareMm}}},
        {"cameras", {{"front", core::toJson(rig.front)}, {"profile", core::toJson(rig.profile)}}},
        {"profile_side", core::toString(rig.side)},
        {"reprojection_rms_px",
         {{"front", rig.frontRmsPx}, {"profile", rig.profileRmsPx}, {"stereo", rig.stereoRmsPx}}},
        {"pairs", {{"used", rig.pairsUsed}, {"files", files}}}};
}

Result<Rig> rigFromJson(const nlohmann::json& j) {
    auto bad = [](const std::string& what) { return makeError(Errc::BadRig, what); };
    if (!j.is_object() || j.value("format", "") != "headbooth-rig/1")
        return bad("not a headbooth-rig/1 file (\"format\" missing or different)");
    Rig rig;
    try {
        if (!j.contains("cameras") || !j["cameras"].contains("front") ||
            !j["cameras"].contains("profile"))
            return bad("\"cameras.front\" / \"cameras.profile\" missing");
        for (const char* name : {"front", "profile"}) {
            auto v = core::viewFromJson(j["cameras"][name]);
            if (!v) return bad(std::string("cameras.") + name + ": " + v.error().message);
            if (v->projection != core::Projection::Pinhole || !(v->fx > 0) || !(v->fy > 0) ||
                v->width <= 0 || v->height <= 0)
                return bad(std::string("cameras.") + name +
                           ": must be a pinhole camera with positive size and focal lengths");
            (std::string(name) == "front" ? rig.front : rig.profile) = *v;
        }
        const std::string side = j.value("profile_side", "left");
        if (side != "left" && side != "right")
            return bad("\"profile_side\" must be \"left\" or \"right\", not \"" + side + "\"");
        rig.side = side == "right" ? core::ProfileSide::Right : core::ProfileSide::Left;
        if (j.contains("board")) {
            rig.board.cornersX = j["board"]["inner_corners"].at(0).get<int>();
            rig.board.cornersY = j["board"]["inner_corners"].at(1).get<int>();
            rig.board.squareMm = j["board"]["square_mm"].get<double>();
        }
        if (j.contains("reprojection_rms_px")) {
            rig.frontRmsPx = j["reprojection_rms_px"].value("front", 0.0);
            rig.profileRmsPx = j["reprojection_rms_px"].value("profile", 0.0);
            rig.stereoRmsPx = j["reprojection_rms_px"].value("stereo", 0.0);
        }
        if (j.contains("pairs")) {
            rig.pairsUsed = j["pairs"].value("used", 0);
            for (const auto& p : j["pairs"].value("files", nlohmann::json::array()))
                rig.files.emplace_back(p.at(0).get<std::string>(), p.at(1).get<std::string>());
        }
        rig.created = j.value("created", "");
    } catch (const nlohmann::json::exception& e) {
        return bad(std::string("malformed field: ") + e.what());
    }
    return rig;
}

std::string rigFilePath(const config::Config& c) {
    if (!c.pipeline.fit.rigFile.empty()) return c.pipeline.fit.rigFile;
    return config::derivedRigFile(c.storage);
}

Result<std::optional<Rig>> rigFromConfig(const config::PipelineFitConfig& c) {
    if (!c.useRig) return std::optional<Rig>();
    const std::string& path = c.rigFile;
    std::error_code ec;
    if (path.empty() || !fs::exists(path, ec)) return std::optional<Rig>();
    auto r = loadRig(path);
    if (!r) return r.error();
    return std::optional<Rig>(std::move(*r));
}

Result<void> storeRig(const std::string& path, const Rig& rig) {
    if (path.empty())
        return makeError(Errc::NotWritable,
                         "rig file: no path configured (pipeline.fit.rig_file and "
                         "storage.state_dir are empty)");
    const fs::path p = path;
    std::error_code ec;
    if (p.has_parent_path()) fs::create_directories(p.parent_path(), ec);
    const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
    if (ec || !fs::is_directory(dir) || ::access(dir.c_str(), W_OK) != 0)
        return makeError(Errc::NotWritable,
                         "rig file directory " + dir.string() +
                             " cannot be created or is not writable" +
                             (ec ? " (" + ec.message() + ")" : std::string()) +
                             "; check storage.state_dir / pipeline.fit.rig_file");
    const fs::path tmp = dir / ("." + p.filename().string() + ".tmp-" + std::to_string(::getpid()));
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        out << toJson(rig).dump(2) << "\n";
        out.flush();
        if (!out) {
            fs::remove(tmp, ec);
            return makeError(Errc::NotWritable, "rig file " + path + ": write failed (disk full?)");
        }
    }
    fs::rename(tmp, p, ec);
    if (ec) {
        fs::remove(tmp, ec);
        return makeError(Errc::NotWritable, "rig file " + path + ": cannot rename into place");
    }
    return {};
}

Result<Rig> loadRig(const std::string& path) {
    std::ifstream in(path);
    if (!in)
        return makeError(Errc::NotFound, "rig file " + path + " does not exist or is unreadable");
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
        return makeError(Errc::BadRig, "rig file " + path + ": not JSON (" + e.what() + ")");
    }
    auto r = rigFromJson(j);
    if (!r) return makeError(Errc::BadRig, "rig file " + path + ": " + r.error().message);
    return r;
}

}  // namespace headbooth::pipeline::registration
