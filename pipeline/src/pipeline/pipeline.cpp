// The Pipeline facade (pipeline.h): stage sequencing, timing, cancellation and report.json.
#include "headbooth/pipeline/pipeline.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <iterator>
#include <tuple>

#include "headbooth/config/config.h"
#include "headbooth/config/log.h"
#include "headbooth/config/version.h"
#include "headbooth/pipeline/core/view_json.h"
#include "headbooth/pipeline/detect/background_plate.h"
#include "headbooth/pipeline/detect/detect.h"
#include "headbooth/pipeline/export/export.h"
#include "headbooth/pipeline/fit/fit.h"
#include "headbooth/pipeline/model/head_template.h"
#include "headbooth/pipeline/register/registration.h"
#include "headbooth/pipeline/texture/texture.h"
#include "headbooth/utc_time.h"
#include "pipeline_internal.h"

namespace headbooth::pipeline {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;
using detail::detectionJson;
using detail::inputJson;
using detail::viewJson;

namespace {

double msSince(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

core::ProfileSide toSide(config::ProfileSide s) {
    return s == config::ProfileSide::Right ? core::ProfileSide::Right : core::ProfileSide::Left;
}

texture::TextureParams textureParams(const config::PipelineTextureConfig& c, bool debug = false) {
    texture::TextureParams p = texture::paramsFromConfig(c);
    p.debugImages = debug;  // RunOptions::textureDebug only: not every run
    return p;
}

registration::Observations observationsFrom(const detect::DetectionResult& d,
                                            const core::Image8& front,
                                            const core::Image8& profile) {
    registration::Observations o;
    o.frontWidth = front.width;
    o.frontHeight = front.height;
    o.profileWidth = profile.width;
    o.profileHeight = profile.height;
    for (int i = 0; i < 68; ++i) o.front[i] = d.front.landmarks[i].position;
    for (const auto& [name, l] : d.profile.landmarks)
        if (l.found()) o.profile[name] = l.position;
    o.frontMask = d.frontSilhouette.mask;
    o.profileMask = d.profileSilhouette.mask;
    o.side = d.profile.side;
    return o;
}

bool samePixels(const core::Image8& a, const core::Image8& b) {
    return a.width == b.width && a.height == b.height && a.channels == b.channels &&
           a.data.size() == b.data.size() &&
           std::memcmp(a.data.data(), b.data.data(), a.data.size()) == 0;
}

}  // namespace

bool isInputError(Errc code) {
    static constexpr Errc codes[] = {
        Errc::NotFound,  Errc::CorruptImage,  Errc::TooLarge,      Errc::Unreadable,
        Errc::NoFace,    Errc::AmbiguousFace, Errc::FaceCut,       Errc::WrongProfileSide,
        Errc::NoHead,    Errc::UniformImage,  Errc::ImageTooSmall, Errc::PlateMismatch,
        Errc::SameImage, Errc::BadInput,      Errc::MissingMidline};
    return std::find(std::begin(codes), std::end(codes), code) != std::end(codes);
}

struct Pipeline::Impl {
    config::PipelineConfig cfg;
    std::string hash;
    double loadMs = 0;
    std::shared_ptr<const model::HeadTemplate> tmplPtr;  ///< model::selectTemplate's
    const model::HeadTemplate& tmpl() const { return *tmplPtr; }
};

Pipeline::Pipeline(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Pipeline::~Pipeline() = default;
const config::PipelineConfig& Pipeline::config() const {
    return impl_->cfg;
}
const std::string& Pipeline::pipelineConfigHash() const {
    return impl_->hash;
}
double Pipeline::modelLoadMs() const {
    return impl_->loadMs;
}

Result<std::unique_ptr<Pipeline>> Pipeline::create(const config::PipelineConfig& cfg) {
    auto impl = std::make_unique<Impl>();
    impl->cfg = cfg;
    impl->hash = pipeline::pipelineConfigHash(cfg);
    const auto t0 = Clock::now();
    // The detector models and the template are independent: load them on two threads.
    auto models = std::async(std::launch::async,
                             [&] { return detect::preloadModels(detect::paramsFromConfig(cfg)); });
    Result<void> tmplOk;
    // pipeline.template, or the built-in head (generated once per process).
    if (auto t = model::selectTemplate(cfg.templatePath))
        impl->tmplPtr = std::move(*t);
    else
        tmplOk = t.error();
    if (tmplOk) {
        // The template's UV layout at every atlas size a capture may use (the configured
        // size, and with size_from_photos the smaller ones down to 512), rasterised now (beside
        // the detector models' loading) into the texture stage's cache: the first capture then
        // costs what every later one does. Fitted meshes keep the template's UVs and
        // triangles, so they hit the cache.
        const auto tp = textureParams(cfg.texture);
        const std::vector<int> sizes = cfg.texture.sizeFromPhotos
                                           ? texture::atlasSizeCandidates(tp.width)
                                           : std::vector<int>{tp.width};
        for (const int size : sizes)
            (void)texture::texelSurface(impl->tmpl().mesh, size, size, tp.threads);
    }
    auto m = models.get();
    if (!m) return m.error();
    if (!tmplOk) return tmplOk.error();
    impl->loadMs = msSince(t0);
    log::get(log::Category::Pipeline)
        ->info("models loaded in {:.0f} ms (config {})", impl->loadMs, impl->hash);
    return std::unique_ptr<Pipeline>(new Pipeline(std::move(impl)));
}

RunOutput Pipeline::run(const PipelineInputs& in, const RunOptions& opt,
                        const std::string& outputDir) const {
    const auto& cfg = impl_->cfg;
    const auto tStart = Clock::now();
    RunOutput out;
    json& report = out.report;
    const core::ProfileSide side = in.profileSide.value_or(toSide(cfg.profileSide));
    report = {{"format", "headbooth-report/1"},
              {"pipeline_version", pipelineVersion()},
              {"config_hash", impl_->hash},
              {"session_id", opt.sessionId.empty() ? json(nullptr) : json(opt.sessionId)},
              {"started", utcTimestamp()},
              {"inputs", json::object()},
              {"timings_ms", json::object()},
              {"model_load_ms", impl_->loadMs},
              {"warnings", json::array()},
              {"error", nullptr}};
    json& timings = report["timings_ms"];
    json& warnings = report["warnings"];
    std::string stage;
    Clock::time_point tStage;
    // What the overlays show (RunOptions::overlays): the photos and, once detection ran, its
    // result (partial when it failed).
    const core::Image8 *shownFront = nullptr, *shownProfile = nullptr;
    const detect::DetectionResult* shownDetection = nullptr;

    auto begin = [&](const char* name) -> bool {
        if (opt.cancelled && opt.cancelled()) {
            out.error = makeError(Errc::Cancelled, std::string("cancelled before ") + name);
            out.errorStage = name;
            return false;
        }
        stage = name;
        tStage = Clock::now();
        if (opt.progress) opt.progress(name, 0.0);
        return true;
    };
    auto end = [&] {
        timings[stage] = msSince(tStage);
        if (opt.progress) opt.progress(stage, 1.0);
    };
    auto finish = [&]() -> RunOutput {
        timings["total"] = msSince(tStart);
        if (out.error) {
            if (out.errorStage.empty()) out.errorStage = stage;
            out.ok = false;
            out.inputError = isInputError(out.error->code);
            report["error"] = {{"code", out.error->code},
                               {"message", out.error->message},
                               {"stage", out.errorStage}};
            out.model = {};
        } else {
            out.ok = true;
        }
        if (opt.overlays && shownDetection) {
            std::vector<detect::Warning> all;
            for (const auto& w : warnings)
                all.push_back({w["code"].get<Errc>(), w["message"].get<std::string>()});
            auto o = detect::drawOverlays(*shownFront, *shownProfile, *shownDetection,
                                          out.error ? &*out.error : nullptr, all);
            out.overlayFront = std::move(o.front);
            out.overlayProfile = std::move(o.profile);
        }
        return std::move(out);
    };
    auto fail = [&](const Error& e) {
        out.error = e;
        out.errorStage = stage;
        return finish();
    };

    // --- decode ---
    if (!begin("decode")) return finish();
    report["inputs"]["profile_side"] = core::toString(side);
    core::Image8 frontOwned, profileOwned, frontAmb, profileAmb, altImg;
    const core::Image8* front = in.frontImage;
    const core::Image8* profile = in.profileImage;
    auto readOne = [&](const std::string& role, const std::string& path,
                       core::Image8& dst) -> std::optional<Error> {
        if (path.empty()) return makeError(Errc::BadInput, role + " photograph: no file given");
        auto r = core::readImage(path, false, cfg.maxInputPixels);
        if (!r) {
            std::string msg = r.error().message;
            if (msg.find(path) == std::string::npos) msg = path + ": " + msg;
            return makeError(r.error().code, role + " photograph " + msg);
        }
        dst = std::move(*r);
        return std::nullopt;
    };
    {
        // Decoding dominates this stage; the two photographs decode on two threads.
        std::optional<Error> e1, e2;
        auto fut = std::async(std::launch::async, [&] {
            if (!profile) e2 = readOne("profile", in.profile, profileOwned);
        });
        if (!front) e1 = readOne("front", in.front, frontOwned);
        fut.get();
        if (!front) front = &frontOwned;
        if (!profile) profile = &profileOwned;
        report["inputs"]["front"] = inputJson(in.front, e1 ? nullptr : front);
        report["inputs"]["profile"] = inputJson(in.profile, e2 ? nullptr : profile);
        if (e1) return fail(*e1);
        if (e2) return fail(*e2);
    }
    if (samePixels(*front, *profile))
        return fail(
            makeError(Errc::SameImage, "front photograph " + in.front + " and profile photograph " +
                                           in.profile +
                                           " are the same picture: give the front camera's "
                                           "photo as --front and the side camera's as --profile"));
    if (!in.profileAlt.empty()) {
        if (auto e = readOne("second profile", in.profileAlt, altImg)) return fail(*e);
        report["inputs"]["profile_alt"] = inputJson(in.profileAlt, &altImg);
    }
    // The no-flash frames are needed only by the texture stage: their headers are checked here
    // (a missing, truncated or wrongly sized file still fails the decode stage before any work),
    // and the decoding runs on a second thread while the photographs are detected and fitted.
    const struct {
        const char* role;
        const char* key;
        const std::string& path;
        core::Image8& img;
        const core::Image8& still;
    } ambient[] = {{"front ambient", "front_ambient", in.frontAmbient, frontAmb, *front},
                   {"profile ambient", "profile_ambient", in.profileAmbient, profileAmb, *profile}};
    for (const auto& a : ambient) {
        if (a.path.empty()) continue;
        auto header = core::probeImage(a.path, cfg.maxInputPixels);
        if (!header) {
            std::string msg = header.error().message;
            if (msg.find(a.path) == std::string::npos) msg = a.path + ": " + msg;
            return fail(makeError(header.error().code, std::string(a.role) + " photograph " + msg));
        }
        if (header->width != a.still.width || header->height != a.still.height)
            return fail(makeError(
                Errc::BadInput,
                std::string(a.role) + " frame " + a.path + " is " + std::to_string(header->width) +
                    "x" + std::to_string(header->height) + ", its photograph " +
                    std::to_string(a.still.width) + "x" + std::to_string(a.still.height)));
        report["inputs"][a.key] = {
            {"path", a.path}, {"width", header->width}, {"height", header->height}};
    }
    // Joined before the texture stage, or on any early return (a std::async future blocks in
    // its destructor, and it is destroyed before the images it writes into).
    std::optional<Error> ambientError;
    std::future<void> ambientJob;
    if (!in.frontAmbient.empty() || !in.profileAmbient.empty())
        ambientJob = std::async(std::launch::async, [&] {
            // Background work: needed only when the texture stage starts. At the lowest
            // priority (nice 19, this thread only) it takes the cores' idle time — the profile
            // thread finishes detection well before the front one, the fit uses ≈ 1.3 cores —
            // instead of a third of the detection threads' time.
            setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 19);
            for (const auto& a : ambient)
                if (!a.path.empty() && !ambientError) ambientError = readOne(a.role, a.path, a.img);
        });
    end();

    // --- detect ---
    if (!begin("detect")) return finish();
    detect::DetectParams dp = detect::paramsFromConfig(cfg);
    dp.profileSide = side;
    detect::DetectInput di;
    di.front = front;
    di.profile = profile;
    // Background plates stored by `headbooth calibrate background` (pipeline.detect.
    // background_dir). A plate that cannot be used is a warning, not a failed session: the
    // silhouette then comes from GrabCut as without a plate.
    core::Image8 frontPlate, profilePlate;
    for (auto [camera, photo, plate, slot] :
         {std::tuple{"front", front, &frontPlate, &di.frontPlate},
          std::tuple{"profile", profile, &profilePlate, &di.profilePlate}}) {
        auto loaded = detect::loadPlateFor(cfg.detect.backgroundDir, camera, *photo);
        if (!loaded) {
            warnings.push_back({{"code", loaded.error().code},
                                {"message", loaded.error().message},
                                {"stage", "detect"}});
        } else if (*loaded) {
            *plate = std::move(**loaded);
            *slot = plate;
        }
    }
    // The second profile's analysis is independent of the pair's: run it alongside.
    std::optional<Result<std::pair<detect::Silhouette, detect::ProfileDetection>>> alt;
    std::vector<detect::Warning> altWarnings;
    std::future<void> altFut;
    if (altImg.width > 0) {
        altFut = std::async(std::launch::async, [&] {
            detect::DetectParams ap = dp;
            ap.profileSide = side == core::ProfileSide::Left ? core::ProfileSide::Right
                                                             : core::ProfileSide::Left;
            detect::SegmentHints hints;
            hints.viewName = "second profile";
            auto sil = detect::segmentHead(altImg, hints, ap, altWarnings);
            if (!sil) {
                alt = sil.error();
                return;
            }
            auto pd = detect::analyseProfile(altImg, *sil, ap, altWarnings);
            if (!pd) {
                alt = pd.error();
                return;
            }
            alt = std::make_pair(std::move(*sil), std::move(*pd));
        });
    }
    detect::DetectionResult partial;
    auto det = detect::detect(di, dp, &partial);
    if (altFut.valid()) altFut.get();
    shownFront = front;
    shownProfile = profile;
    shownDetection = det ? &*det : &partial;
    for (const auto& w : shownDetection->warnings)
        warnings.push_back({{"code", w.code}, {"message", w.message}, {"stage", "detect"}});
    if (!det) return fail(det.error());
    for (const auto& w : altWarnings)
        warnings.push_back(
            {{"code", w.code}, {"message", "second profile: " + w.message}, {"stage", "detect"}});
    report["detection"] = detectionJson(*det);
    if (alt && !*alt) {
        const Error& e = alt->error();
        return fail(
            makeError(e.code, "second profile photograph " + in.profileAlt + ": " + e.message));
    }
    end();
    if (opt.detectOnly) return finish();

    // --- fit (register + fit) ---
    if (!begin("fit")) return finish();
    const auto obs = observationsFrom(*det, *front, *profile);
    // A calibrated rig (headbooth calibrate rig) switches registration to its pinhole cameras.
    auto rig = registration::rigFromConfig(cfg.fit);
    if (!rig) return fail(rig.error());
    registration::RegistrationParams regParams;
    regParams.rig = *rig;
    auto fitted = fit::fitHead(obs, impl_->tmpl(), fit::paramsFromConfig(cfg.fit), regParams);
    if (!fitted) return fail(fitted.error());
    std::optional<core::View> altView;
    if (alt) {
        // The second profile registers against the same front (Lempitsky et al. §2.1): same X/Y,
        // its own Y synchronisation and depth origin at its pronasale.
        registration::Observations altObs = obs;
        altObs.profileWidth = altImg.width;
        altObs.profileHeight = altImg.height;
        altObs.profile.clear();
        for (const auto& [name, l] : (**alt).second.landmarks)
            if (l.found()) altObs.profile[name] = l.position;
        altObs.profileMask = (**alt).first.mask;
        altObs.side = (**alt).second.side;
        auto reg = registration::registerViews(altObs, impl_->tmpl());
        if (!reg)
            return fail(makeError(reg.error().code, "second profile photograph " + in.profileAlt +
                                                        ": " + reg.error().message));
        altView = reg->profile;
        altView->name = "profile_alt";
    }
    {
        json steps = json::array();
        for (const auto& s : fitted->steps) steps.push_back(fit::toJson(s));
        const auto& f = fitted->final();
        report["metrics"] = {
            {"landmark_rms_px", {{"front", f.frontRmsPx}, {"profile", f.profileRmsPx}}},
            {"silhouette_iou", {{"front", f.frontIoU}, {"profile", f.profileIoU}}},
            {"head_iou", {{"front", f.frontHeadIoU}, {"profile", f.profileHeadIoU}}},
            {"front_overlap",
             {{"above_eyes_iou", f.frontUpperIoU},
              {"below_eyes_inside", f.frontLowerInside},
              {"face_covered", f.frontFaceCovered}}},
            {"flipped_triangles", f.flippedTriangles},
            {"fit_steps", steps},
            {"registration_residual_mm", fitted->views.residualRmsMm},
            {"front_height_only_mm", fitted->views.frontHeightOnly}};
        report["views"] = {
            {"front", viewJson(fitted->views.front, &fitted->views.frontWarp)},
            {"profile", viewJson(fitted->views.profile, &fitted->views.profileWarp)}};
        if (altView) report["views"]["profile_alt"] = viewJson(*altView);
    }
    end();

    // --- texture ---
    if (!begin("texture")) return finish();
    if (ambientJob.valid()) ambientJob.get();
    if (ambientError) {
        // Its header was sound but the data is not: still an input error of the decode stage.
        out.error = *ambientError;
        out.errorStage = "decode";
        return finish();
    }
    texture::TextureInput ti;
    ti.mesh = &fitted->mesh;
    ti.front = {fitted->views.front, front, frontAmb.width > 0 ? &frontAmb : nullptr};
    ti.profiles.push_back(
        {fitted->views.profile, profile, profileAmb.width > 0 ? &profileAmb : nullptr});
    // Each view keeps its own 2-D correction after the fit (Lempitsky et al. §2.1): the texture
    // samples the photo at projection + warp offset.
    auto warpOffset = [](const registration::CorrectionWarp& w) -> texture::PixelOffset {
        if (w.size() == 0) return {};
        return [w](const Eigen::Vector2d& px) { return w.offset(px); };
    };
    ti.front.pixelOffset = warpOffset(fitted->views.frontWarp);
    ti.profiles[0].pixelOffset = warpOffset(fitted->views.profileWarp);
    // The detector's head silhouettes as foreground masks: where the fitted surface projects
    // onto backdrop (a little outside the true outline) the photo does not show the head, so
    // that view gives the texel no colour (the other view, the mirror or blank filling does).
    ti.front.foreground = &det->frontSilhouette.mask;
    ti.profiles[0].foreground = &det->profileSilhouette.mask;
    if (altView) {
        ti.profiles.push_back({*altView, &altImg, nullptr});
        ti.profiles.back().foreground = &(**alt).first.mask;
    }
    ti.frontEyeCorners = std::array<Eigen::Vector2d, 2>{det->front.landmarks[36].position,
                                                        det->front.landmarks[45].position};
    json debugOutputs = json::object();
    auto tp = textureParams(cfg.texture, opt.textureDebug);
    // An atlas finer than the photographs only resamples their pixels (and costs time with the
    // square of its edge): match it to the front photograph's detail on the face.
    if (cfg.texture.sizeFromPhotos)
        texture::setAtlasSize(
            tp, texture::atlasSizeForView(fitted->mesh, fitted->views.front, cfg.texture.size));
    auto tex = texture::generateTexture(ti, tp, opt.groundTruthTexture);
    if (!tex) return fail(tex.error());
    if (std::error_code ec; tp.debugImages && !outputDir.empty()) {
        fs::create_directories(fs::path(outputDir) / "debug", ec);  // the stage's, not export's
        for (const auto& [stem, image] : tex->debug.images) {
            if (auto w = core::writeImage(outputDir + "/debug/" + stem + ".png", image); !w)
                return fail(w.error());
            debugOutputs["texture_" + stem] = "debug/" + stem + ".png";
        }
    }
    if (tp.debugImages) out.textureDebug = std::move(tex->debug.images);
    detail::addTextureMetrics(*tex, report["metrics"], warnings);
    out.model.name = opt.sessionId.empty() ? "head" : opt.sessionId;
    out.model.mesh = std::move(fitted->mesh);
    out.model.texture = std::move(tex->texture);
    out.model.normalMap = std::move(tex->normalMap);
    end();

    // --- export ---
    if (!outputDir.empty()) {
        if (!begin("export")) return finish();
        // The exporter's own mapping of [pipeline.export]: `texture_format` is the dae/obj side
        // file's format; the .glb's base colour stays JPEG (a 2048² PNG costs ~200 ms more).
        config::PipelineExportConfig exportCfg = cfg.exportFiles;
        if (opt.formats) exportCfg.formats = *opt.formats;
        exporter::ExportOptions eo = exporter::exportOptionsFromConfig(exportCfg);
        eo.sessionId = opt.sessionId;
        const exporter::TextureEncoding side = eo.sideTexture.value_or(eo.texture);
        json outputs = debugOutputs;
        // Collada/OBJ carry the albedo as a side file; when that is texture.png it is the same
        // image the pipeline writes anyway, so only one writer touches that name.
        bool exporterWritesPng = false;
        for (auto f : eo.formats)
            exporterWritesPng |=
                f != exporter::Format::Glb && side.format == exporter::TextureFormat::Png;
        // The model files and the two PNGs are independent: each PNG on its own thread, beside
        // the exporter (which encodes its two JPEGs on two threads).
        auto writePng = [&](const char* name, const core::Image8& image) {
            return std::async(std::launch::async, [&, name]() -> Result<void> {
                return core::writeImage(outputDir + "/" + name, image);
            });
        };
        std::future<Result<void>> texturePng, normalPng;
        if (opt.writeTexturePngs) {
            if (!exporterWritesPng) texturePng = writePng("texture.png", out.model.texture);
            normalPng = writePng("normal.png", out.model.normalMap);
        }
        Result<exporter::ExportResult> ex = exporter::ExportResult{};
        if (!eo.formats.empty()) ex = exporter::exportHead(out.model, outputDir, eo);
        Result<void> pr;
        for (auto* f : {&texturePng, &normalPng})
            if (f->valid())
                if (auto r = f->get(); !r && pr) pr = r;
        if (!ex) return fail(ex.error());
        if (!pr) return fail(pr.error());
        for (const auto& f : ex->files) {
            const fs::path name = fs::path(f).filename();
            if (name.stem() == eo.textureBaseName) continue;  // listed as "texture" below
            outputs[name.extension().string().substr(1)] = name.string();
        }
        if (opt.writeTexturePngs || exporterWritesPng) outputs["texture"] = "texture.png";
        for (const auto& f : ex->files)
            if (fs::path(f).stem() == eo.textureBaseName && fs::path(f).extension() == ".jpg")
                outputs["model_texture"] = fs::path(f).filename().string();
        if (opt.writeTexturePngs) outputs["normal_map"] = "normal.png";
        report["outputs"] = outputs;
        end();
    }
    return finish();
}

}  // namespace headbooth::pipeline
