#pragma once
// The texture stage (docs/architecture.md §5.4): from a mesh with UVs, the calibrated views and
// their photographs to a seamless, full-detail RGB atlas and a normal map (Lempitsky et al. §3,
// Kán §3.3).
//
//   1 inverse texture mapping (§3.1) → 2 lighting correction (§3.5) → 3 optimal merging lines
//   (§3.2) → 4 merge + level-of-detail regions (§3.3) → 5 compensation (§3.4) or an alternative →
//   6 blank filling (§3.6) → 7 normal map (Kán §3.3); metrics on the way.
//
// Usage:
//   TextureInput in{&mesh, {frontView, &frontImage, &frontAmbient}, {{profileView,
//   &profileImage}}}; auto prepared = prepareTexture(in, params);            // steps 1–4, shared
//   by all methods auto result = finishTexture(*prepared, TextureMethod::Compensate, params);  //
//   steps 5–7

#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "headbooth/config/pipeline_texture.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/mesh.h"
#include "headbooth/pipeline/core/normal_map.h"
#include "headbooth/pipeline/core/view.h"
#include "headbooth/pipeline/texture/compensation.h"
#include "headbooth/pipeline/texture/metrics.h"
#include "headbooth/pipeline/texture/steps.h"
#include "headbooth/result.h"

namespace headbooth::pipeline::texture {

/// How the front and profile textures become one atlas.
enum class TextureMethod {
    Compensate,  ///< merging lines + LOD regions + Lempitsky et al. §3.4 compensation (default)
    Multiband,   ///< merging lines + LOD regions + Burt–Adelson multiband blending
    Poisson,     ///< merging lines + LOD regions + membrane interpolation of the differences
    None,        ///< merging lines + LOD regions, no compensation
    Seed2,       ///< baseline: Kán's fixed-joint rectangles with linear blend
    Weighted,    ///< baseline: Lempitsky et al. §1.1's weighted sum of the views (weights n·v)
};
const char* toString(TextureMethod m);
Result<TextureMethod> textureMethodFromString(const std::string& name);

/// Parameters of the stage, with the defaults used when the config says nothing.
struct TextureParams {
    int width = 2048;  ///< atlas size in texels (docs/architecture.md §3)
    int height = 2048;
    TextureMethod method = TextureMethod::Compensate;
    InverseMappingOptions mapping;
    LightingOptions lighting;
    MergingLineOptions lines;  ///< λ = 0.05, K = 10, v_ij binomial 3×3
    MergeOptions merge;
    BlankFillOptions blank;
    /// Cell size (texels) on which the compensation field of the profile regions is evaluated
    /// and then interpolated (CompensationPass::coarse); 1 = exact formula per texel.
    int compensationCoarse = 1;
    /// How the profile regions' boundary differences d_k are measured (RobustBoundary): by
    /// default §3.2's 3×3 differences clamped to the component's median ± 3·(1.4826·MAD), so
    /// that a misregistered feature on the merging line does not shift a whole region's colour
    /// (docs/texture.md "Robust boundary differences").
    RobustBoundary robustBoundary{0, 0, 3.0f};
    int multibandLevels = 6;
    int poissonSweeps = 60;
    float normalHeightScale = core::kNormalMapHeightScale;  ///< Kán's height scale constant
    int seed2BlendTexels = 32;  ///< width of the Kán baseline's linear blend
    bool debugImages = true;    ///< produce the debug images (weights, lines, regions)
    int threads = 0;            ///< 0: hardware concurrency
};

/// The stage parameters from the `[pipeline.texture]` config section (size, method, λ, K,
/// lighting and LOD switches, blank colour, normal-map strength); everything else keeps the
/// TextureParams defaults.
TextureParams paramsFromConfig(const config::PipelineTextureConfig& c);

/// The smallest square atlas edge, a power of two from `minSize` up to `maxSize`, that gives the
/// face at least `texelsPerPixel` texels per photograph pixel along each axis: over the
/// triangles that face `view` well (n·v ≥ 0.7), the photo pixels they cover per unit of UV area,
/// √(Σ projected area / Σ UV area), times `texelsPerPixel`. A finer atlas than that only
/// resamples the same photo pixels. `maxSize` when no triangle qualifies.
constexpr int kMinAtlasSize = 512;  ///< atlasSizeForView's default smallest edge
int atlasSizeForView(const core::Mesh& mesh, const core::View& view, int maxSize,
                     int minSize = kMinAtlasSize, double texelsPerPixel = 1.4142135623730951);

/// The edges atlasSizeForView may return for `maxSize` and `minSize`, largest first: `maxSize`,
/// then halved while at least `minSize`.
std::vector<int> atlasSizeCandidates(int maxSize, int minSize = kMinAtlasSize);

/// `p` for a `size`-texel square atlas: the size-dependent parameters follow the edge, so the
/// result looks the same at any size — the normal map's height scale (per-texel differences
/// grow as texels get larger) and the smallest level-of-detail region (an area in texels).
void setAtlasSize(TextureParams& p, int size);

/// One camera's input. `ambient` is its no-flash frame, if the capture kept one.
struct TextureViewInput {
    TextureViewInput() = default;
    // A constructor rather than aggregate initialisation: `{view, &image, &ambient}` stays valid
    // without naming the optional warp.
    TextureViewInput(core::View v, const core::Image8* im, const core::Image8* amb = nullptr,
                     PixelOffset offset = {}, const core::Image8* fg = nullptr)
        : view(std::move(v)),
          image(im),
          ambient(amb),
          pixelOffset(std::move(offset)),
          foreground(fg) {}
    core::View view;
    const core::Image8* image = nullptr;
    const core::Image8* ambient = nullptr;
    /// The view's 2-D correction warp (Lempitsky et al. §2.1: each view keeps its own correction
    /// after the fit), px → offset px; empty: none. The photo is sampled at projection + offset.
    PixelOffset pixelOffset;
    /// Optional foreground mask of the photograph (1 channel, the photo's size; 255 = head,
    /// 0 = background, e.g. the detector's head silhouette). A texel whose photo sample point
    /// (projection + offset, nearest pixel) falls on a 0 pixel gets weight 0 in this view: the
    /// photo shows background there, not the head, so the texel is supplied by the other view,
    /// the mirror or blank filling. Null: no mask.
    const core::Image8* foreground = nullptr;
};

struct TextureInput {
    const core::Mesh* mesh = nullptr;  ///< head frame, UVs in the headbooth layout, normals
    TextureViewInput front;
    /// One profile camera (the other side is filled from the mirror), or two (left and right,
    /// used directly).
    std::vector<TextureViewInput> profiles;
    /// Front-image pixels of the eyes' outer corners (landmarks 36 and 45); needed only by the
    /// Kán baseline, whose fixed joints sit there.
    std::optional<std::array<Eigen::Vector2d, 2>> frontEyeCorners;
};

/// Wall-clock milliseconds per step; `cpu` is the process CPU time (all threads) of the stage
/// (steps 1–7, metrics excluded), which stays meaningful on a shared, loaded machine.
struct TextureTimings {
    double surface = 0, mapping = 0, lighting = 0, lines = 0, merge = 0, compensation = 0,
           blank = 0, normal = 0, metrics = 0, total = 0, cpu = 0;
    /// Process CPU milliseconds (all threads) per step.
    struct Steps {
        double surface = 0, mapping = 0, lighting = 0, lines = 0, merge = 0, compensation = 0,
               blank = 0, normal = 0;
    } cpuSteps;
};

/// Steps 1–4, shared by every method of one run.
struct PreparedTexture {
    TexelSurface surface;
    ViewTexture front;    ///< after lighting correction
    ViewTexture profile;  ///< all profile data (mirrored or two cameras), after lighting
    /// 1 where the profile texture's value was seen by a profile camera directly (0 where it
    /// came from the mirror or nothing saw it). The ground-truth comparison counts a texel when
    /// its chosen source saw it: front texels, and profile texels with profileDirect.
    std::vector<std::uint8_t> profileDirect;
    /// 1 where some camera faced the texel's surface but its photograph's frame cropped it
    /// (MappedView::beyondFrame of the front, the profiles and, for one profile camera, the
    /// mirror texel's): the part of a blank that a wider frame could have seen.
    TexelFlags beyondFrame;
    LightingEstimate lighting;
    MergingLines lines;
    MergeResult merge;
    std::optional<std::array<int, 2>> seed2Joints;  ///< texture columns of the eye corners
    /// With TextureParams::debugImages: per view (front, then the profiles) the photo pixels
    /// the accepted samples read (MappedView::footprint).
    std::vector<Image8> footprints;
    TextureTimings timings;
};

struct TextureDebug {
    std::vector<std::pair<std::string, Image8>> images;  ///< (file stem, image)
};

struct TextureResult {
    TextureMethod method = TextureMethod::Compensate;
    Image8 texture;    ///< RGB atlas, row 0 = v 1
    Image8 normalMap;  ///< RGB tangent-space normal map
    ImageF colour;     ///< float atlas (for metrics / further processing)
    LabelMap labels;   ///< source of each texel in this result
    TextureMetrics metrics;
    CompensationStats compensation;
    TextureTimings timings;
    TextureDebug debug;
};

Result<PreparedTexture> prepareTexture(const TextureInput& input, const TextureParams& params);

/// Steps 5–7 plus metrics. `groundTruth` (same layout, any size) adds PSNR/SSIM.
Result<TextureResult> finishTexture(const PreparedTexture& prepared, TextureMethod method,
                                    const TextureParams& params,
                                    const core::Image8* groundTruth = nullptr);

/// The labels of `result` restricted to texels whose chosen source saw them (front texels and
/// profile texels seen directly, not through the mirror); others become Blank. This is the mask
/// of the ground-truth comparison.
LabelMap groundTruthLabels(const PreparedTexture& prepared, const LabelMap& labels);

/// prepareTexture + finishTexture(params.method).
Result<TextureResult> generateTexture(const TextureInput& input, const TextureParams& params,
                                      const core::Image8* groundTruth = nullptr);

/// Debug images of the prepared steps (Lempitsky et al. Figs. 6–8): per-view weight maps (black =
/// max weight, white = 0), the merging lines and their stripes over the uncompensated merge, the
/// front/profile regions (profile tinted, boundaries black) and, per view, the photo pixels the
/// samples read (`sampled_front`, `sampled_profile`[, `sampled_profile_alt`]: 255 = read).
TextureDebug preparedDebugImages(const PreparedTexture& prepared);

}  // namespace headbooth::pipeline::texture
