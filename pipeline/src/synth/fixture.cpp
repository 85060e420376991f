#include "headbooth/pipeline/synth/fixture.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "headbooth/parallel.h"
#include "headbooth/pipeline/core/rasterizer.h"
#include "headbooth/pipeline/core/view_json.h"
#include "headbooth/pipeline/export/gltf.h"
#include "headbooth/pipeline/synth/painter.h"
#include "headbooth/pipeline/synth/random.h"
#include "headbooth/pipeline/synth/render.h"

namespace headbooth::pipeline::synth {

namespace fs = std::filesystem;

namespace {

constexpr double kHeadFill = 0.62;  // vertex–menton share of the image height
constexpr double kPinholeDistanceMm = 1000.0;
constexpr int kFlashOffsetInFrameUs = 5000;  // flash fires 5 ms after the front flash frame opens
// Camera clocks are not started together: each camera's frames are offset on the shared clock.
constexpr int kCameraOffsetUs[3] = {0, 2100, 4700};

Eigen::Vector3d pointOf(const core::Mesh& mesh, std::int32_t v) {
    return mesh.positions[static_cast<std::size_t>(v)].cast<double>();
}
Eigen::Vector3d named(const TemplateSource& src, const core::Mesh& mesh, const std::string& n) {
    return pointOf(mesh, src.named.at(n));
}

nlohmann::json xyJson(const Eigen::Vector2d& p) {
    return {p.x(), p.y()};
}
nlohmann::json rgbJson(const Rgb& c) {
    return {c.x(), c.y(), c.z()};
}

Result<void> writeText(const fs::path& path, const std::string& text) {
    const fs::path tmp = path.parent_path() / ("." + path.filename().string() + ".tmp");
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) return makeError(Errc::WriteFailed, tmp.string() + ": cannot open for writing");
        out << text;
        out.flush();
        if (!out)
            return makeError(Errc::WriteFailed, path.string() + ": write failed (disk full?)");
    }
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec)
        return makeError(Errc::WriteFailed,
                         path.string() + ": cannot rename into place: " + ec.message());
    return {};
}

}  // namespace

Result<void> validate(const FixtureOptions& o) {
    if (o.width < kMinImageSize || o.height < kMinImageSize)
        return makeError(Errc::BadSize, "image size " + std::to_string(o.width) + "x" +
                                            std::to_string(o.height) +
                                            " is too small: width and height must be at least " +
                                            std::to_string(kMinImageSize) + " px");
    if (o.width > 8192 || o.height > 8192)
        return makeError(Errc::BadSize, "image size " + std::to_string(o.width) + "x" +
                                            std::to_string(o.height) +
                                            " is too large: at most 8192 px per side");
    if (o.jpegQuality < 0 || o.jpegQuality > 100)
        return makeError(Errc::BadQuality, "JPEG quality " + std::to_string(o.jpegQuality) +
                                               " is out of range: give 1..100");
    if (o.textureSize < 256 || o.textureSize > 8192)
        return makeError(Errc::BadSize,
                         "texture size " + std::to_string(o.textureSize) + " must be 256..8192");
    if (!(std::abs(o.cameraPitchDeg) <= 30.0))
        return makeError(Errc::BadOption, "camera pitch " + std::to_string(o.cameraPitchDeg) +
                                              " degrees is out of range: give -30..30");
    if (o.supersample < 1 || o.supersample > 4)
        return makeError(Errc::BadSize,
                         "supersampling " + std::to_string(o.supersample) + " must be 1..4");
    return {};
}

std::vector<core::View> fixtureViews(const TemplateSource& src, const core::Mesh& mesh,
                                     const FixtureOptions& o) {
    Rng rng(hash64(o.seed, 0xCA3E7A));
    const Eigen::Vector3d top = named(src, mesh, "vertex"), chin = named(src, mesh, "menton");
    const Eigen::Vector3d nose = named(src, mesh, "pronasale"),
                          back = named(src, mesh, "opisthocranion");
    const double headHeight = top.y() - chin.y();
    const double baseScale = kHeadFill * o.height / headHeight;
    const double centreY = 0.5 * (top.y() + chin.y());

    struct Spec {
        const char* name;
        Eigen::Matrix3d R;
        Eigen::Vector3d lookAt;
    };
    std::vector<Spec> specs;
    specs.push_back({"front", core::View::frontRotation(), {0.0, centreY, 0.0}});
    const Eigen::Vector3d side(0.0, centreY, 0.5 * (nose.z() + back.z()));
    specs.push_back({"profile", core::View::profileRotation(o.profileSide), side});
    if (o.bothProfiles) {
        const auto other = o.profileSide == core::ProfileSide::Left ? core::ProfileSide::Right
                                                                    : core::ProfileSide::Left;
        specs.push_back({"profile_alt", core::View::profileRotation(other), side});
    }
    std::vector<core::View> views;
    for (const Spec& s : specs) {
        // A real rig is never perfectly aligned: a little roll, offset and zoom per camera.
        const double roll = rng.uniform(-1.5, 1.5) * M_PI / 180.0;
        const double zoom = rng.uniform(0.96, 1.04);
        const double offX = rng.uniform(-0.03, 0.03) * o.width;
        const double offY = rng.uniform(-0.03, 0.03) * o.height;
        // Pitch about the camera's horizontal axis (image x): a camera above eye level looks
        // down at the head.
        const double pitch = o.cameraPitchDeg * M_PI / 180.0;
        const Eigen::Matrix3d R =
            Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
            Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitX()).toRotationMatrix() * s.R;
        const double scale = baseScale * zoom;
        if (o.camera == core::Projection::Orthographic) {
            views.push_back(core::View::orthographic(s.name, o.width, o.height, R, scale, s.lookAt,
                                                     0.5 * o.width + offX, 0.5 * o.height + offY));
        } else {
            // Shift the look-at point in the camera's image plane so the head lands off-centre
            // by the same offset as in the orthographic case.
            const Eigen::Vector3d shift =
                R.transpose() * Eigen::Vector3d(-offX / scale, -offY / scale, 0);
            views.push_back(core::View::pinhole(s.name, o.width, o.height, R,
                                                scale * kPinholeDistanceMm, s.lookAt + shift,
                                                kPinholeDistanceMm));
        }
    }
    return views;
}

std::vector<Eigen::Vector2d> frontLandmarks(const TemplateSource& src, const core::Mesh& mesh,
                                            const core::View& view) {
    std::vector<Eigen::Vector2d> lm(68, Eigen::Vector2d::Zero());
    for (int i = 0; i < 68; ++i) {
        const std::int32_t v = src.front[static_cast<std::size_t>(i)];
        if (v >= 0) lm[static_cast<std::size_t>(i)] = view.project(pointOf(mesh, v));
    }
    // Jaw line 0–16: a contour, not fixed vertices. Resample the projected jaw contour at 17
    // equal arc-length steps from the subject's right end to the left end.
    if (src.front[0] < 0 && src.jawContour.size() >= 2) {
        std::vector<Eigen::Vector2d> c;
        for (std::int32_t v : src.jawContour) c.push_back(view.project(pointOf(mesh, v)));
        std::vector<double> arc(c.size(), 0.0);
        for (std::size_t i = 1; i < c.size(); ++i) arc[i] = arc[i - 1] + (c[i] - c[i - 1]).norm();
        std::size_t seg = 0;
        for (int k = 0; k <= 16; ++k) {
            const double target = arc.back() * k / 16.0;
            while (seg + 2 < c.size() && arc[seg + 1] < target) ++seg;
            const double len = std::max(arc[seg + 1] - arc[seg], 1e-12);
            const double t = std::clamp((target - arc[seg]) / len, 0.0, 1.0);
            lm[static_cast<std::size_t>(k)] = c[seg] + t * (c[seg + 1] - c[seg]);
        }
    }
    return lm;
}

// The looks of real booth photographs (FixtureOptions::darkHair ...): near-black hair, a dark
// navy curtain (blue ≥ red > green, as the backdrops of the real photographs), its folds, and a
// flash whose share on the backdrop peaks off-centre and falls off steeply.
// Drawn from their own stream, so the plain parts of a seed's scene stay as they are. The hair
// colour is set in makeScene before the texture is painted.
void applyRealLooks(const FixtureOptions& o, Scene& sc) {
    Rng rng(hash64(o.seed, 0x1005C));
    if (o.darkBackdrop) {
        const float v = static_cast<float>(rng.uniform(0.13, 0.19));
        sc.backdrop.colour = Rgb(0.95f * v, 0.8f * v, v);
    }
    if (o.curtainFolds) {
        sc.backdrop.folds = static_cast<float>(rng.uniform(0.35, 0.55));
        sc.backdrop.foldPeriod = static_cast<float>(rng.uniform(0.08, 0.14));
    }
    if (o.flashFalloff) {
        sc.backdrop.spotX = static_cast<float>(rng.uniform(0.25, 0.75));
        sc.backdrop.spotY = static_cast<float>(rng.uniform(0.2, 0.45));
        sc.backdrop.spotWidth = static_cast<float>(rng.uniform(0.25, 0.4));
        sc.backdrop.flashShare = 0.6f;
    }
}

Scene makeScene(const TemplateSource& src, const FixtureOptions& o) {
    Scene sc;
    sc.options = o;
    sc.person = samplePerson(o.seed);
    if (o.darkHair) sc.person.look.hair = Rgb(0.04f, 0.032f, 0.028f);
    sc.mesh = deformTemplate(src, sc.person);
    PainterOptions po;
    po.size = o.textureSize;
    po.threads = o.threads;
    sc.texture = paintTexture(src, sc.person, po);

    // Lighting: the flash/ambient balance differs per view, so lighting correction and boundary
    // compensation have real work; the ambient light is warmer than the flash.
    Rng lrng(hash64(o.seed, 0x11647));
    const Rgb ambientTint(1.0f, static_cast<float>(lrng.uniform(0.93, 0.98)),
                          static_cast<float>(lrng.uniform(0.84, 0.92)));
    sc.backdrop.seed = hash64(o.seed, 0xBAC6);
    const float grey = static_cast<float>(lrng.uniform(0.5, 0.7));
    sc.backdrop.colour = Rgb(grey * static_cast<float>(lrng.uniform(0.92, 1.0)), grey,
                             grey * static_cast<float>(lrng.uniform(1.0, 1.1)));
    sc.backdrop.gradient = static_cast<float>(lrng.uniform(0.08, 0.18));
    applyRealLooks(o, sc);
    sc.flashTimeUs = kFlashFrame * kFrameIntervalUs + kFlashOffsetInFrameUs;

    const std::vector<core::View> views = fixtureViews(src, sc.mesh, o);
    for (std::size_t vi = 0; vi < views.size(); ++vi) {
        SceneView v;
        v.view = views[vi];
        // The head turned by yaw about its vertical axis: every camera turned the other way.
        if (o.yawDeg != 0.0)
            v.view.R =
                v.view.R * Eigen::AngleAxisd(o.yawDeg * M_PI / 180.0, Eigen::Vector3d::UnitY())
                               .toRotationMatrix();
        const double flash = vi == 0 ? lrng.uniform(0.55, 0.75) : lrng.uniform(0.42, 0.68);
        const double ambient = vi == 0 ? lrng.uniform(0.22, 0.34) : lrng.uniform(0.26, 0.42);
        v.ambient.ambient = ambientTint * static_cast<float>(ambient);
        v.ambient.flash = Rgb::Zero();
        v.flash.ambient = v.ambient.ambient;
        v.flash.flash = Rgb::Constant(static_cast<float>(flash));
        v.clockOffsetUs = kCameraOffsetUs[std::min<std::size_t>(vi, 2)];
        sc.views.push_back(v);
    }
    return sc;
}

RenderedView renderView(const Scene& sc, std::size_t vi) {
    RenderOptions ro;
    ro.supersample = sc.options.supersample;
    ro.threads = sc.options.threads;
    const core::View& view = sc.views[vi].view;
    RenderedView rv{renderLayers(sc.mesh, sc.texture, view, kPinholeDistanceMm, ro),
                    backdropAlbedo(view.width, view.height, sc.backdrop)};
    if (vi > 0 && (sc.options.profilePanel || sc.options.collar)) {
        const auto side = sc.options.profileSide;
        const auto other =
            side == core::ProfileSide::Left ? core::ProfileSide::Right : core::ProfileSide::Left;
        const auto seen = vi == 1 ? side : other;
        if (sc.options.profilePanel) hangProfilePanel(rv.wall, sc.mesh, view, seen);
        if (sc.options.collar) dressCollar(rv.wall, sc.mesh, view, seen);
    }
    return rv;
}

core::Image8 exposeFrame(const Scene& sc, std::size_t vi, const RenderedView& rv, int frame) {
    const SceneView& v = sc.views[vi];
    const LightSetup& light = frame == kFlashFrame ? v.flash : v.ambient;
    return expose(compose(rv.layers, rv.wall, sc.backdrop, light), sc.noise,
                  hash64(sc.options.seed, vi * 64 + static_cast<std::size_t>(frame), 0xF0));
}

Result<FixtureSummary> writeFixture(const TemplateSource& src, const FixtureOptions& o,
                                    const std::string& dirName) {
    if (auto ok = validate(o); !ok) return ok.error();
    for (const char* need : {"vertex", "menton", "pronasale", "opisthocranion"})
        if (!src.named.count(need))
            return makeError(Errc::BadTemplate, std::string("template: the profile landmark '") +
                                                    need + "' is missing");
    const fs::path dir(dirName);
    std::error_code ec;
    if (fs::exists(dir, ec)) {
        if (!fs::is_directory(dir, ec))
            return makeError(Errc::OutputNotDirectory, dirName + ": exists and is not a directory");
        if (!fs::is_empty(dir, ec) && !o.force)
            return makeError(Errc::OutputNotEmpty,
                             dirName +
                                 ": the output directory is not empty; choose an empty or new "
                                 "directory, or pass --force to overwrite");
    }
    for (const char* sub : {"", "gt", "sequence"}) {
        fs::create_directories(dir / sub, ec);
        if (ec)
            return makeError(Errc::WriteFailed,
                             (dir / sub).string() + ": cannot create: " + ec.message());
    }

    FixtureSummary summary;
    summary.dir = dirName;
    const Scene sc = makeScene(src, o);
    const std::string ext = o.jpegQuality > 0 ? ".jpg" : ".png";
    const int quality = o.jpegQuality > 0 ? o.jpegQuality : 92;

    // Image encoding dominates the run time; encode the images of a view on parallel threads.
    struct Job {
        std::string rel;
        const core::Image8* image;
        int quality;
    };
    auto writeAll = [&](const std::vector<Job>& jobs) -> Result<void> {
        std::vector<Result<void>> results(jobs.size());
        parallelForEach(
            static_cast<int>(jobs.size()), o.threads,
            [&](int i) {
                const Job& j = jobs[static_cast<std::size_t>(i)];
                results[static_cast<std::size_t>(i)] =
                    core::writeImage((dir / j.rel).string(), *j.image, j.quality);
            },
            1);
        for (std::size_t i = 0; i < jobs.size(); ++i) {
            if (!results[i]) return results[i].error();
            summary.files.push_back(jobs[i].rel);
        }
        return {};
    };

    nlohmann::json images, viewsJson, lighting, groundTruth, landmarks;
    lighting["model"] =
        "pixel_c = 255 * albedo_c * (ambient_c + flash_c * max(0, n.l) * falloff), linear values "
        "(no gamma), then sensor noise; l towards the camera (flash at the lens); falloff 1 "
        "(orthographic) or (flash_distance_mm / distance)^2 (pinhole)";
    lighting["flash_time_us"] = sc.flashTimeUs;
    lighting["noise"] = {{"read_sigma", sc.noise.readSigma}, {"shot_gain", sc.noise.shotGain}};
    groundTruth["mesh"] = "gt/mesh.glb";
    groundTruth["texture"] = "gt/texture.png";

    for (std::size_t vi = 0; vi < sc.views.size(); ++vi) {
        const SceneView& sv = sc.views[vi];
        const core::View& view = sv.view;
        const std::string& name = view.name;
        const RenderedView rv = renderView(sc, vi);

        // The recorded sequence: ambient frames, the flash frame, one more ambient frame; each
        // exposure has its own sensor noise. The stills are the flash frame and the last ambient
        // frame before it (what the capture rig keeps).
        const fs::path seqDir = dir / "sequence" / name;
        fs::create_directories(seqDir / "frames", ec);
        if (ec)
            return makeError(Errc::WriteFailed, (seqDir / "frames").string() + ": cannot create");
        std::vector<core::Image8> frameImages;
        nlohmann::json frames = nlohmann::json::array();
        std::vector<Job> jobs;
        frameImages.reserve(kFramesPerCamera);
        for (int f = 0; f < kFramesPerCamera; ++f)
            frameImages.push_back(exposeFrame(sc, vi, rv, f));
        for (int f = 0; f < kFramesPerCamera; ++f) {
            char file[32];
            std::snprintf(file, sizeof file, "frames/%03d.png", f);
            jobs.push_back(
                {"sequence/" + name + "/" + file, &frameImages[static_cast<std::size_t>(f)], 92});
            frames.push_back({{"file", file},
                              {"timestamp_us", f * kFrameIntervalUs + sv.clockOffsetUs},
                              {"exposure_us", kExposureUs},
                              {"flash", f == kFlashFrame}});
        }
        jobs.push_back({name + ext, &frameImages[kFlashFrame], quality});
        images[name] = name + ext;
        if (name != "profile_alt") {
            jobs.push_back({name + "_ambient" + ext, &frameImages[kFlashFrame - 1], quality});
            images[name + "_ambient"] = name + "_ambient" + ext;
        }
        const core::Image8 sil = core::silhouette(core::rasterizeView(sc.mesh, view));
        const std::string silRel = "gt/silhouette_" + name + ".png";
        jobs.push_back({silRel, &sil, 92});
        groundTruth["silhouette_" + name] = silRel;
        if (auto r = writeAll(jobs); !r) return r.error();

        const nlohmann::json manifest = {{"format", "headbooth-sequence/1"},
                                         {"camera", name},
                                         {"width", view.width},
                                         {"height", view.height},
                                         {"frame_interval_us", kFrameIntervalUs},
                                         {"frames", frames}};
        if (auto r = writeText(seqDir / "manifest.json", manifest.dump(2) + "\n"); !r)
            return r.error();
        summary.files.push_back("sequence/" + name + "/manifest.json");

        viewsJson[name] = core::toJson(view);
        lighting[name] = {{"flash", rgbJson(sv.flash.flash)},
                          {"ambient", rgbJson(sv.ambient.ambient)},
                          {"flash_ambient_ratio", sv.flash.flash.x() / sv.ambient.ambient.x()},
                          {"flash_distance_mm", view.projection == core::Projection::Pinhole
                                                    ? nlohmann::json(kPinholeDistanceMm)
                                                    : nlohmann::json(nullptr)},
                          {"backdrop_albedo", rgbJson(sc.backdrop.colour)},
                          {"profile_panel", o.profilePanel && name != "front"},
                          {"camera_pitch_deg", o.cameraPitchDeg},
                          {"backdrop_flash_share", sc.backdrop.flashShare}};

        if (name == "front") {
            const auto lm = frontLandmarks(src, sc.mesh, view);
            nlohmann::json arr = nlohmann::json::array();
            for (const auto& p : lm) arr.push_back(xyJson(p));
            landmarks["front"] = arr;
        } else {
            const bool seesLeft = (name == "profile") == (o.profileSide == core::ProfileSide::Left);
            nlohmann::json pts;
            for (const char* n :
                 {"vertex", "glabella", "nasion", "pronasale", "subnasale", "labrale_superius",
                  "stomion", "labrale_inferius", "pogonion", "menton", "opisthocranion"})
                if (src.named.count(n)) pts[n] = xyJson(view.project(named(src, sc.mesh, n)));
            const char* tragus = seesLeft ? "tragus_left" : "tragus_right";
            if (src.named.count(tragus))
                pts[tragus] = xyJson(view.project(named(src, sc.mesh, tragus)));
            landmarks[name] = pts;
        }
    }

    if (auto r = writeAll({{"gt/texture.png", &sc.texture, 92}}); !r) return r.error();
    if (auto r = exporter::writeGlb((dir / "gt/mesh.glb").string(), sc.mesh, sc.texture, {}, {},
                                    "ground_truth");
        !r)
        return r.error();
    summary.files.push_back("gt/mesh.glb");
    const Person& person = sc.person;
    const auto& lmFront = landmarks["front"];
    const Eigen::Vector2d l27(lmFront[27][0].get<double>(), lmFront[27][1].get<double>());
    const Eigen::Vector2d l8(lmFront[8][0].get<double>(), lmFront[8][1].get<double>());
    const auto& prof = landmarks["profile"];
    const Eigen::Vector2d pv(prof["vertex"][0].get<double>(), prof["vertex"][1].get<double>());
    const Eigen::Vector2d pm(prof["menton"][0].get<double>(), prof["menton"][1].get<double>());

    nlohmann::json fx;
    fx["format"] = "headbooth-fixture/1";
    fx["seed"] = o.seed;
    fx["width"] = o.width;
    fx["height"] = o.height;
    fx["camera"] = o.camera == core::Projection::Orthographic ? "ortho" : "pinhole";
    fx["profile_side"] = core::toString(o.profileSide);
    fx["looks"] = {{"dark_hair", o.darkHair},
                   {"dark_backdrop", o.darkBackdrop},
                   {"curtain_folds", o.curtainFolds},
                   {"flash_falloff", o.flashFalloff},
                   {"collar", o.collar},
                   {"yaw_deg", o.yawDeg}};
    fx["images"] = images;
    fx["views"] = viewsJson;
    fx["landmarks"] = landmarks;
    fx["face_height_px"] = (l27 - l8).norm();
    fx["head_height_px"] = (pv - pm).norm();
    fx["ground_truth"] = groundTruth;
    fx["lighting"] = lighting;
    nlohmann::json deforms = nlohmann::json::array();
    for (const auto& d : person.deforms)
        if (src.feature(d.feature))
            deforms.push_back(
                {{"feature", d.feature},
                 {"scale", {d.scale.x(), d.scale.y(), d.scale.z()}},
                 {"translate_mm", {d.translate.x(), d.translate.y(), d.translate.z()}}});
    fx["person"] = {{"deforms", deforms},
                    {"skin_albedo", rgbJson(person.look.skin)},
                    {"hair_albedo", rgbJson(person.look.hair)},
                    {"iris_albedo", rgbJson(person.look.iris)}};
    if (auto r = writeText(dir / "fixture.json", fx.dump(2) + "\n"); !r) return r.error();
    summary.files.push_back("fixture.json");
    summary.fixture = std::move(fx);
    return summary;
}

}  // namespace headbooth::pipeline::synth
