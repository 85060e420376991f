#include "headbooth/pipeline/texture/texture.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <limits>
#include <mutex>
#include <tuple>

#include <malloc.h>

#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/core/image_cv.h"
#include "headbooth/pipeline/core/normal_map.h"
#include "headbooth/pipeline/texture/filters.h"

namespace headbooth::pipeline::texture {

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}
double processCpuMs() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

/// Wall-clock and process CPU time of one step, from construction to stop().
struct StepClock {
    Clock::time_point wall = Clock::now();
    double cpu = processCpuMs();
    void stop(double& wallMs, double& cpuMs) const {
        wallMs = msSince(wall);
        cpuMs = processCpuMs() - cpu;
    }
};

// For each of the two pixels, the texture column whose front projection is nearest to it
// (searched on every 4th texel, then refined around the best one; -1 if the front sees
// nothing). One projection per texel serves both pixels.
std::array<int, 2> columnsOfFrontPixels(const TexelSurface& s, const core::Mesh& mesh,
                                        const ViewTexture& front, const core::View& view,
                                        const std::array<Eigen::Vector2d, 2>& pixels, int threads) {
    struct Best {
        std::array<double, 2> d{std::numeric_limits<double>::infinity(),
                                std::numeric_limits<double>::infinity()};
        std::array<int, 2> x{-1, -1}, y{-1, -1};
    };
    auto visit = [&](Best& b, int x, int y, int first, int last) {
        const std::size_t i = static_cast<std::size_t>(y) * s.width + x;
        if (!s.covered[i] || front.weight.data[i] <= 0) return;
        const Eigen::Vector2d p = view.project(s.point(mesh, i).cast<double>());
        for (int k = first; k <= last; ++k) {
            const double d = (p - pixels[k]).squaredNorm();
            if (d < b.d[k]) b.d[k] = d, b.x[k] = x, b.y[k] = y;
        }
    };
    // The coarse search in row chunks on the threads; the chunks' bests are then combined in
    // row order, a later chunk winning only when strictly nearer: the serial scan's choice.
    constexpr int kChunks = 16;
    const int gridRows = (s.height + 3) / 4;
    std::array<Best, kChunks> chunkBest;
    parallelFor(kChunks, threads, [&](int c0, int c1) {
        for (int c = c0; c < c1; ++c)
            for (int r = gridRows * c / kChunks; r < gridRows * (c + 1) / kChunks; ++r)
                for (int x = 0; x < s.width; x += 4) visit(chunkBest[c], x, 4 * r, 0, 1);
    });
    Best best;
    for (const Best& b : chunkBest)
        for (int k = 0; k < 2; ++k)
            if (b.d[k] < best.d[k]) best.d[k] = b.d[k], best.x[k] = b.x[k], best.y[k] = b.y[k];
    std::array<int, 2>& bx = best.x;
    std::array<int, 2>& by = best.y;
    for (int k = 0; k < 2; ++k) {
        if (bx[k] < 0) continue;
        const int cx = bx[k], cy = by[k];
        for (int y = std::max(0, cy - 4); y <= std::min(s.height - 1, cy + 4); ++y)
            for (int x = std::max(0, cx - 4); x <= std::min(s.width - 1, cx + 4); ++x)
                visit(best, x, y, k, k);
    }
    return bx;
}

// The stage allocates a dozen 2048² float maps per run (12–48 MB each). glibc serves blocks that
// large with mmap and unmaps them on free, so every run page-faults and zeroes ~0.5 GB again
// (≈ 13 % of the stage's CPU). Disabling mmap-backed blocks and heap trimming once per process
// lets later runs reuse the freed heap: a process-wide workspace, paid for by keeping the peak
// heap (≈ 0.55 GB at 2048²) resident — the appliance textures one capture after another.
void keepFreedBuffersInHeap() {
    static std::once_flag once;
    std::call_once(once, [] {
        mallopt(M_MMAP_MAX, 0);
        mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max());
    });
}

}  // namespace

const char* toString(TextureMethod m) {
    switch (m) {
        case TextureMethod::Compensate:
            return "compensate";
        case TextureMethod::Multiband:
            return "multiband";
        case TextureMethod::Poisson:
            return "poisson";
        case TextureMethod::None:
            return "none";
        case TextureMethod::Seed2:
            return "seed2";
        case TextureMethod::Weighted:
            return "weighted";
    }
    return "?";
}

Result<TextureMethod> textureMethodFromString(const std::string& name) {
    for (TextureMethod m :
         {TextureMethod::Compensate, TextureMethod::Multiband, TextureMethod::Poisson,
          TextureMethod::None, TextureMethod::Seed2, TextureMethod::Weighted})
        if (name == toString(m)) return m;
    return makeError(Errc::BadInput,
                     "texture method '" + name +
                         "' is unknown (compensate, multiband, poisson, none, seed2, weighted)");
}

int atlasSizeForView(const core::Mesh& mesh, const core::View& view, int maxSize, int minSize,
                     double texelsPerPixel) {
    if (mesh.uvs.size() != mesh.positions.size() || maxSize <= minSize) return maxSize;
    // Unit vector towards the camera per point (orthographic: one direction).
    const bool ortho = view.projection == core::Projection::Orthographic;
    const Eigen::Vector3d dirOrtho = -view.R.transpose().col(2);
    const Eigen::Vector3d centre = view.centre();
    double pixels = 0, uvArea = 0;
    for (const core::Triangle& t : mesh.triangles) {
        const Eigen::Vector3d a = mesh.positions[t[0]].cast<double>(),
                              b = mesh.positions[t[1]].cast<double>(),
                              c = mesh.positions[t[2]].cast<double>();
        const Eigen::Vector3d n = (b - a).cross(c - a);
        const double len = n.norm();
        if (len <= 0) continue;
        const Eigen::Vector3d toCamera =
            ortho ? dirOrtho : (centre - (a + b + c) / 3.0).normalized();
        if (n.dot(toCamera) < 0.7 * len) continue;
        const Eigen::Vector2d pa = view.project(a), pb = view.project(b), pc = view.project(c);
        const Eigen::Vector2f ua = mesh.uvs[t[0]], ub = mesh.uvs[t[1]], uc = mesh.uvs[t[2]];
        pixels += 0.5 * std::abs((pb - pa).x() * (pc - pa).y() - (pc - pa).x() * (pb - pa).y());
        uvArea += 0.5 * std::abs(double(ub.x() - ua.x()) * (uc.y() - ua.y()) -
                                 double(uc.x() - ua.x()) * (ub.y() - ua.y()));
    }
    if (pixels <= 0 || uvArea <= 0) return maxSize;
    const double need = texelsPerPixel * std::sqrt(pixels / uvArea);
    const std::vector<int> sizes = atlasSizeCandidates(maxSize, minSize);
    for (auto it = sizes.rbegin(); it != sizes.rend(); ++it)
        if (*it >= need) return *it;
    return maxSize;
}

std::vector<int> atlasSizeCandidates(int maxSize, int minSize) {
    std::vector<int> sizes{maxSize};
    for (int s = maxSize / 2; s >= minSize; s /= 2) sizes.push_back(s);
    return sizes;
}

void setAtlasSize(TextureParams& p, int size) {
    const double ratio = double(size) / p.width;
    p.normalHeightScale = static_cast<float>(p.normalHeightScale * ratio);
    p.merge.minLodRegion =
        std::max(16, static_cast<int>(std::lround(p.merge.minLodRegion * ratio * ratio)));
    p.width = p.height = size;
}

TextureParams paramsFromConfig(const config::PipelineTextureConfig& c) {
    TextureParams p;
    // The strength (and the LOD region's default) are given for the reference edge.
    p.width = p.height = core::kNormalMapReferenceEdge;
    p.normalHeightScale = static_cast<float>(c.normalMapStrength);
    setAtlasSize(p, c.size);
    switch (c.method) {
        case config::TextureMethod::Compensate:
            p.method = TextureMethod::Compensate;
            break;
        case config::TextureMethod::Multiband:
            p.method = TextureMethod::Multiband;
            break;
        case config::TextureMethod::Poisson:
            p.method = TextureMethod::Poisson;
            break;
        case config::TextureMethod::None:
            p.method = TextureMethod::None;
            break;
    }
    p.lines.lambda = static_cast<float>(c.lambda);
    p.lines.blankPenalty = static_cast<float>(c.k);
    p.lighting.enabled = c.lightingCorrection;
    p.merge.levelOfDetail = c.lodRegions;
    p.blank.defaultColour = {c.blankColor.r / 255.f, c.blankColor.g / 255.f,
                             c.blankColor.b / 255.f};
    return p;
}

Result<PreparedTexture> prepareTexture(const TextureInput& in, const TextureParams& p) {
    const auto t0 = Clock::now();
    const double cpu0 = processCpuMs();
    keepFreedBuffersInHeap();
    if (!in.mesh) return makeError(Errc::BadInput, "texture: no mesh given");
    if (!in.front.image) return makeError(Errc::BadInput, "texture: no front image given");
    if (in.profiles.empty() || in.profiles.size() > 2)
        return makeError(Errc::BadInput, "texture: need one or two profile views, got " +
                                             std::to_string(in.profiles.size()));
    for (const auto& v : in.profiles)
        if (!v.image)
            return makeError(Errc::BadInput,
                             "texture: profile view '" + v.view.name + "' has no image");
    const bool ambient =
        in.front.ambient && std::all_of(in.profiles.begin(), in.profiles.end(),
                                        [](const TextureViewInput& v) { return v.ambient; });
    // Normals are needed for w = n·v; compute them if the mesh has none.
    core::Mesh withNormals;
    const core::Mesh* mesh = in.mesh;
    if (mesh->normals.size() != mesh->positions.size()) {
        withNormals = *mesh;
        withNormals.recomputeNormals();
        mesh = &withNormals;
    }
    PreparedTexture out;
    StepClock step;
    auto surface = texelSurface(*mesh, p.width, p.height, p.threads);
    if (!surface) return surface.error();
    out.surface = std::move(*surface);
    step.stop(out.timings.surface, out.timings.cpuSteps.surface);

    step = {};
    InverseMappingOptions mo = p.mapping;
    mo.threads = p.threads;
    // All views in one pass over the texels (one surface evaluation per texel). Ambient frames
    // only feed the lighting estimate: sparse samples on every 6th texel, sharing the flash
    // frame's projection and visibility, no mirroring.
    mo.extraStride = 6;
    // A single profile camera: its texture is mirror-filled row by row inside the pass.
    if (in.profiles.size() == 1) mo.mirrorView = 1;
    mo.recordFootprint = p.debugImages;
    std::vector<ViewImages> views;
    auto imagesOf = [&](const TextureViewInput& v) {
        ViewImages vi{&v.view, {v.image}, v.pixelOffset ? &v.pixelOffset : nullptr, v.foreground};
        if (ambient) vi.images.push_back(v.ambient);
        return vi;
    };
    views.push_back(imagesOf(in.front));
    for (const auto& v : in.profiles) views.push_back(imagesOf(v));
    auto mapped = inverseMapViews(*mesh, out.surface, views, mo);
    if (!mapped) return mapped.error();
    for (MappedView& m : *mapped)
        if (!m.footprint.empty()) out.footprints.push_back(std::move(m.footprint));
    out.front = std::move((*mapped)[0].texture);
    std::vector<ExtraSample> frontAmb, profAmb;
    if (ambient) {
        frontAmb = std::move((*mapped)[0].extra[0]);
        profAmb = std::move((*mapped)[1].extra[0]);
        for (std::size_t v = 2; v < mapped->size(); ++v)
            profAmb.insert(profAmb.end(), (*mapped)[v].extra[0].begin(),
                           (*mapped)[v].extra[0].end());
    }
    if (in.profiles.size() == 1) {
        out.profile = std::move((*mapped)[1].texture);
        out.profileDirect = std::move((*mapped)[1].direct);
    } else {
        out.profile = combineByWeight((*mapped)[1].texture, (*mapped)[2].texture);
        out.profileDirect.assign(out.profile.weight.size(), 0);
        for (std::size_t i = 0; i < out.profile.weight.size(); ++i)
            out.profileDirect[i] = out.profile.weight.data[i] > 0;
    }
    // Cropped by a frame: the front's flags, the profiles', and a single profile camera's
    // mirror texel (the mirror would have supplied the texel had its frame shown it).
    {
        const int W = out.surface.width;
        out.beyondFrame = std::move((*mapped)[0].beyondFrame);
        std::uint8_t* b = out.beyondFrame.data();
        for (std::size_t v = 1; v < mapped->size(); ++v) {
            const std::uint8_t* p = (*mapped)[v].beyondFrame.data();
            const bool mirrored = in.profiles.size() == 1;
            for (int y = 0; y < out.surface.height; ++y) {
                const std::size_t row = static_cast<std::size_t>(y) * W;
                for (int x = 0; x < W; ++x)
                    b[row + x] |= p[row + x] | (mirrored ? p[row + W - 1 - x] : 0);
            }
        }
    }
    std::vector<MappedView>().swap(*mapped);
    step.stop(out.timings.mapping, out.timings.cpuSteps.mapping);

    step = {};
    LightingOptions lightOptions = p.lighting;
    lightOptions.threads = p.threads;
    out.lighting = correctLighting(out.front, out.profile, ambient ? &frontAmb : nullptr,
                                   ambient ? &profAmb : nullptr, lightOptions);
    frontAmb = {};
    profAmb = {};
    step.stop(out.timings.lighting, out.timings.cpuSteps.lighting);

    step = {};
    MergingLineOptions lo = p.lines;
    lo.threads = p.threads;
    auto lines = findMergingLines(out.front, out.profile, out.surface, lo);
    if (!lines) return lines.error();
    out.lines = std::move(*lines);
    step.stop(out.timings.lines, out.timings.cpuSteps.lines);

    step = {};
    MergeOptions mergeOptions = p.merge;
    mergeOptions.threads = p.threads;
    out.merge = mergeTextures(out.front, out.profile, out.surface, out.lines, mergeOptions);
    step.stop(out.timings.merge, out.timings.cpuSteps.merge);

    if (in.frontEyeCorners) {
        const auto [a, b] = columnsOfFrontPixels(out.surface, *mesh, out.front, in.front.view,
                                                 *in.frontEyeCorners, p.threads);
        if (a >= 0 && b >= 0) out.seed2Joints = std::array<int, 2>{std::min(a, b), std::max(a, b)};
    }
    out.timings.total = msSince(t0);
    out.timings.cpu = processCpuMs() - cpu0;
    return out;
}

namespace {

// finishTexture; with `take` (the prepared data is not used afterwards) the merge's colours and
// labels are moved into the result instead of copied (48 + 4 MB at 2048²).
Result<TextureResult> finishTextureImpl(const PreparedTexture& pr, TextureMethod method,
                                        const TextureParams& p, const core::Image8* groundTruth,
                                        PreparedTexture* take) {
    const auto t0 = Clock::now();
    const double cpu0 = processCpuMs();
    TextureResult r;
    r.method = method;
    r.timings = pr.timings;
    const int W = pr.surface.width, H = pr.surface.height;

    StepClock step;
    switch (method) {
        case TextureMethod::Compensate:
        case TextureMethod::Poisson:
        case TextureMethod::None: {
            if (take) {
                r.colour = std::move(take->merge.colour);
                r.labels = std::move(take->merge.labels);
            } else {
                r.colour = pr.merge.colour;
                r.labels = pr.merge.labels;
            }
            if (method == TextureMethod::None) break;
            CompensationPass pass;
            pass.region = Label::Profile;
            pass.adjacent = {Label::Front};
            pass.reference = &pr.front.colour;
            pass.referenceMask = &pr.front.weight;
            pass.visualFilter = p.lines.visualFilter;
            pass.method = method == TextureMethod::Compensate ? CompensationMethod::Compensate
                                                              : CompensationMethod::Poisson;
            pass.threads = p.threads;
            pass.coarse = p.compensationCoarse;
            pass.robust = p.robustBoundary;
            r.compensation = compensateRegions(r.colour, r.labels, pass);
            break;
        }
        case TextureMethod::Multiband:
            r.colour = multibandBlend(pr.front, pr.profile, pr.merge, p.multibandLevels);
            r.labels = pr.merge.labels;
            break;
        case TextureMethod::Seed2: {
            if (!pr.seed2Joints)
                return makeError(Errc::BadInput,
                                 "the seed2 baseline needs the front eye corners (landmarks 36 "
                                 "and 45) to place its joints");
            r.colour = seed2Baseline(pr.front, pr.profile, (*pr.seed2Joints)[0],
                                     (*pr.seed2Joints)[1], p.seed2BlendTexels, &r.labels);
            break;
        }
        case TextureMethod::Weighted:
            r.colour = weightedBaseline({&pr.front, &pr.profile}, &r.labels);
            break;
    }
    // Baselines label unseen covered texels as Outside; mark them Blank like the merge does
    // (the merge's labels already are: Outside only off the layout).
    if (method == TextureMethod::Seed2 || method == TextureMethod::Weighted)
        for (std::size_t i = 0; i < r.labels.data.size(); ++i)
            if (r.labels.data[i] == Label::Outside && pr.surface.covered[i])
                r.labels.data[i] = Label::Blank;
    step.stop(r.timings.compensation, r.timings.cpuSteps.compensation);

    // Metrics that need the colours before blank filling changes nothing seen: compute after.
    step = {};
    BlankFillOptions bo = p.blank;
    bo.threads = p.threads;
    const BlankFillStats bs = fillBlanks(r.colour, r.labels, bo, p.lines.visualFilter);
    step.stop(r.timings.blank, r.timings.cpuSteps.blank);

    step = {};
    // Clamp, 8-bit conversion and normal map in one pass over the colours, rows in parallel.
    std::tie(r.texture, r.normalMap) =
        clampedTextureAndNormals(r.colour, p.normalHeightScale, p.threads);
    step.stop(r.timings.normal, r.timings.cpuSteps.normal);
    r.timings.total = pr.timings.total + msSince(t0);
    r.timings.cpu = pr.timings.cpu + processCpuMs() - cpu0;

    step = {};
    r.metrics.coveredTexels = pr.surface.coveredCount;
    r.metrics.blankTexels = bs.blankTexels;
    r.metrics.blankFraction =
        pr.surface.coveredCount ? double(bs.blankTexels) / pr.surface.coveredCount : 0.0;
    for (std::size_t i = 0; i < r.labels.data.size(); ++i)
        r.metrics.blankBeyondFrameTexels +=
            r.labels.data[i] == Label::Blank && pr.beyondFrame[i] ? 1 : 0;
    r.metrics.blankBeyondFrameFraction =
        pr.surface.coveredCount ? double(r.metrics.blankBeyondFrameTexels) / pr.surface.coveredCount
                                : 0.0;
    r.metrics.seam = seamStep(r.colour, r.labels, p.threads);
    r.metrics.detailRetention =
        detailRetention(r.colour, r.labels, pr.front, pr.profile, p.threads);
    if (groundTruth && !groundTruth->empty()) {
        core::Image8 gt = *groundTruth;
        if (gt.channels != 3) return makeError(Errc::BadInput, "ground-truth texture is not RGB");
        if (gt.width != W || gt.height != H) {
            cv::Mat m = core::wrap(gt), rs;
            cv::resize(m, rs, cv::Size(W, H), 0, 0, cv::INTER_AREA);
            core::Image8 tmp(W, H, 3);
            std::memcpy(tmp.data.data(), rs.ptr<std::uint8_t>(), tmp.data.size());
            gt = std::move(tmp);
        }
        r.metrics.groundTruth =
            compareToGroundTruth(r.colour, toImageF(gt), groundTruthLabels(pr, r.labels));
    }
    r.timings.metrics = msSince(step.wall);
    return r;
}

}  // namespace

Result<TextureResult> finishTexture(const PreparedTexture& prepared, TextureMethod method,
                                    const TextureParams& params, const core::Image8* groundTruth) {
    return finishTextureImpl(prepared, method, params, groundTruth, nullptr);
}

LabelMap groundTruthLabels(const PreparedTexture& pr, const LabelMap& labels) {
    LabelMap out = labels;
    for (std::size_t i = 0; i < out.data.size(); ++i) {
        Label& l = out.data[i];
        const bool seen = (l == Label::Front && pr.front.weight.data[i] > 0) ||
                          (l == Label::Profile && pr.profileDirect[i]);
        if (!seen) l = Label::Blank;
    }
    return out;
}

Result<TextureResult> generateTexture(const TextureInput& input, const TextureParams& params,
                                      const core::Image8* groundTruth) {
    auto pr = prepareTexture(input, params);
    if (!pr) return pr.error();
    // Without debug images nothing reads the prepared merge afterwards: move it.
    auto r = finishTextureImpl(*pr, params.method, params, groundTruth,
                               params.debugImages ? nullptr : &*pr);
    if (!r) return r.error();
    if (params.debugImages) r->debug = preparedDebugImages(*pr);
    return r;
}

TextureDebug preparedDebugImages(const PreparedTexture& pr) {
    TextureDebug d;
    const int W = pr.surface.width, H = pr.surface.height;
    auto weightImage = [&](const Plane& w) {
        core::Image8 im(W, H, 1, 255);
        for (std::size_t i = 0; i < w.size(); ++i)
            im.data[i] = static_cast<std::uint8_t>(
                std::lround(255.f * (1.f - std::clamp(w.data[i], 0.f, 1.f))));
        return im;
    };
    d.images.emplace_back("weights_front", weightImage(pr.front.weight));
    d.images.emplace_back("weights_profile", weightImage(pr.profile.weight));

    // Merging lines (Fig. 7) over the uncompensated merge, stripes dashed blue.
    core::Image8 lines = toImage8(pr.merge.colour);
    auto put = [&](core::Image8& im, int x, int y, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
        if (x < 0 || y < 0 || x >= W || y >= H) return;
        std::uint8_t* q = &im.at(x, y, 0);
        q[0] = r, q[1] = g, q[2] = b;
    };
    const int thick = std::max(1, W / 512);
    for (int y = 0; y < H; ++y) {
        if ((y / 8) % 2 == 0)
            for (const Stripe& s : pr.lines.stripes)
                for (int k = 0; k < thick; ++k) {
                    put(lines, s.sl + k, y, 40, 80, 255);
                    put(lines, s.sr - k, y, 40, 80, 255);
                }
        for (int k = -thick; k <= thick; ++k) {
            put(lines, pr.lines.left[y] + k, y, 255, 0, 0);
            put(lines, pr.lines.right[y] + k, y, 255, 0, 0);
        }
    }
    d.images.emplace_back("merging_lines", std::move(lines));

    // Regions (Fig. 8): profile regions tinted blue, LOD regions (profile inside the lines)
    // tinted green, blank magenta, region boundaries black.
    core::Image8 reg = toImage8(pr.merge.colour);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const Label l = pr.merge.labels.at(x, y);
            std::uint8_t* q = &reg.at(x, y, 0);
            const bool central = x > pr.lines.left[y] && x < pr.lines.right[y];
            auto tint = [&](int r, int g, int b) {
                q[0] = static_cast<std::uint8_t>((q[0] * 3 + r) / 4);
                q[1] = static_cast<std::uint8_t>((q[1] * 3 + g) / 4);
                q[2] = static_cast<std::uint8_t>((q[2] * 3 + b) / 4);
            };
            if (l == Label::Profile) central ? tint(0, 255, 0) : tint(0, 0, 255);
            if (l == Label::Blank) q[0] = 255, q[1] = 0, q[2] = 255;
            bool edge = false;
            if (l == Label::Front || l == Label::Profile)
                for (int k = 0; k < 2 && !edge; ++k) {
                    const int xx = x + (k == 0), yy = y + (k == 1);
                    if (xx < W && yy < H) {
                        const Label m = pr.merge.labels.at(xx, yy);
                        edge = (m == Label::Front || m == Label::Profile) && m != l;
                    }
                }
            if (edge) q[0] = q[1] = q[2] = 0;
        }
    d.images.emplace_back("regions", std::move(reg));
    const char* sampled[] = {"sampled_front", "sampled_profile", "sampled_profile_alt"};
    for (std::size_t v = 0; v < pr.footprints.size() && v < 3; ++v)
        d.images.emplace_back(sampled[v], pr.footprints[v]);
    return d;
}

}  // namespace headbooth::pipeline::texture
