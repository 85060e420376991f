#pragma once
// The individual steps of texture generation (Lempitsky et al. §3, Kán §3.3), each a function with
// typed inputs and outputs. texture.h chains them into the stage.

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/mesh.h"
#include "headbooth/pipeline/core/normal_map.h"
#include "headbooth/pipeline/core/rasterizer.h"
#include "headbooth/pipeline/core/view.h"
#include "headbooth/pipeline/texture/texture_maps.h"
#include "headbooth/result.h"

namespace headbooth::pipeline::texture {

// ---------------------------------------------------------------- 1. inverse texture mapping
// (§3.1)

/// The atlas' surface samples: for every covered texel the triangle of the UV layout that covers
/// it and its barycentrics, from which `point` (head frame, mm) and `normal` (unit, interpolated
/// vertex normals, or the face normal if the mesh has none) are evaluated for a mesh with the
/// layout's triangles and UVs. `covered` is 1 where a triangle of the UV layout covers the texel.
/// The UV rasterisation depends only on the layout (UVs, triangles, size), not on the vertex
/// positions, so it is shared between runs on meshes of the same template.
struct TexelSurface {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> covered;
    std::shared_ptr<const core::UvBuffer> uv;
    std::size_t coveredCount = 0;

    core::Vec3f point(const core::Mesh& mesh, std::size_t i) const;
    core::Vec3f normal(const core::Mesh& mesh, std::size_t i) const;
};

inline core::Vec3f TexelSurface::point(const core::Mesh& mesh, std::size_t i) const {
    const core::Triangle& tri = mesh.triangles[uv->triangle[i]];
    const Eigen::Vector2f b = uv->bary[i];
    return (1.f - b.x() - b.y()) * mesh.positions[tri[0]] + b.x() * mesh.positions[tri[1]] +
           b.y() * mesh.positions[tri[2]];
}

inline core::Vec3f TexelSurface::normal(const core::Mesh& mesh, std::size_t i) const {
    const core::Triangle& tri = mesh.triangles[uv->triangle[i]];
    const Eigen::Vector2f b = uv->bary[i];
    core::Vec3f n;
    if (mesh.normals.size() == mesh.positions.size()) {
        n = (1.f - b.x() - b.y()) * mesh.normals[tri[0]] + b.x() * mesh.normals[tri[1]] +
            b.y() * mesh.normals[tri[2]];
    } else {
        const core::Vec3f& pa = mesh.positions[tri[0]];
        n = (mesh.positions[tri[1]] - pa).cross(mesh.positions[tri[2]] - pa);
    }
    const float len = n.norm();
    return len > 0 ? core::Vec3f(n / len) : n;
}

/// Rasterises the mesh in UV space (core::rasterizeUv), or reuses the rasterisation of the
/// previous call with the same UVs, triangles and size. Errors: mesh without UVs, bad size.
Result<TexelSurface> texelSurface(const core::Mesh& mesh, int width, int height, int threads = 0);

struct InverseMappingOptions {
    /// A texel is visible when its depth is at most the depth buffer (nearest surface, min over
    /// the 2×2 pixels around its projection) plus this tolerance plus `slopeTolerance` pixel
    /// footprints divided by n·v (grazing surfaces change depth quickly within a pixel).
    double depthToleranceMm = 0.5;
    double slopeTolerance = 1.5;
    /// Silhouette and occlusion edges: a texel is kept only when every pixel within
    /// `edgeMarginPx` pixels of its bilinear 2×2 footprint shows the same surface (finite depth
    /// within the visibility tolerance, widened for the extra distance). Pixels on the head
    /// outline mix head and backdrop (pixel area, anti-aliasing, blur) and pixels on a depth
    /// edge mix two surfaces; such texels are left unseen in this view (weight 0), so that the
    /// other view, the mirror or blank filling supplies them. 0: only the 2×2 footprint is
    /// checked; < 0: no check.
    int edgeMarginPx = 1;
    /// A view's foreground mask (ViewImages::foreground) is eroded by this many pixels (a disc)
    /// before use, and every pixel of a texel's bilinear 2×2 footprint must lie on the eroded
    /// mask: the photograph is never sampled within this distance of the silhouette's outline
    /// (the outline's pixels mix head and backdrop, and a detected outline is a few pixels off).
    int foregroundErodePx = 2;
    /// Record, per view, which photo pixels the accepted samples read (MappedView::footprint):
    /// for tests and debug images.
    bool recordFootprint = false;
    /// Sample only texels with (x + y) % stride == 0 (others get weight 0). Used for the
    /// ambient frames, which only feed the two-number lighting estimate.
    int stride = 1;
    /// The images after the first (e.g. the ambient frame) are sampled only at texels with
    /// (x + y) % extraStride == 0 (weight 0 elsewhere); one projection and depth test serve all.
    int extraStride = 1;
    /// inverseMapViews: the index of the view whose texture is mirror-filled (mirrorFill with
    /// `direct`, row by row right after the row is mapped, while it is in cache); -1: none.
    int mirrorView = -1;
    int threads = 0;
};

/// Samples `images` (the flash photograph first, then e.g. its ambient frame, all of the view's
/// size) at every covered texel's projection (bilinear) and computes w = n·v (Lempitsky et al.
/// §3.1), 0 where back-facing, occluded (per-view depth buffer from core::rasterizeView), outside
/// the image or outside the layout. One ViewTexture per image, sharing the weights.
Result<std::vector<ViewTexture>> inverseMap(const core::Mesh& mesh, const TexelSurface& surface,
                                            const core::View& view,
                                            const std::vector<const Image8*>& images,
                                            const InverseMappingOptions& options = {});

/// One view's photographs for inverseMapViews: the flash photograph first, then extra frames
/// of the same camera (e.g. its ambient frame), all of the view's size.
/// A view's 2-D correction in the image (px → offset in px), e.g. the fit's
/// registration::CorrectionWarp::offset: the photo is sampled at projection + offset.
using PixelOffset = std::function<Eigen::Vector2d(const Eigen::Vector2d&)>;

struct ViewImages {
    const core::View* view = nullptr;
    std::vector<const Image8*> images;
    /// Optional correction warp of this view (null or empty: none). Visibility (depth buffer,
    /// edge check) uses the mesh's own projection; only the photo lookup moves.
    const PixelOffset* pixelOffset = nullptr;
    /// Optional foreground mask (1 channel, the view's size, 0 = background), eroded by
    /// InverseMappingOptions::foregroundErodePx: texels whose photo sample's bilinear 2×2
    /// footprint (at projection + offset) touches a 0 pixel get weight 0.
    const core::Image8* foreground = nullptr;
};

/// A sample of an extra frame (e.g. the ambient frame) at one texel, with the flash
/// photograph's sample and the weight w = n·v at the same texel (same projection and
/// visibility).
struct ExtraSample {
    std::uint32_t texel = 0;  ///< row-major texel index
    float weight = 0;
    std::array<float, 3> flash{};  ///< flash photograph, 0..1
    std::array<float, 3> extra{};  ///< extra frame, 0..1
};

/// One byte per texel, row-major; the mapping's workers zero each row before they map it.
using TexelFlags = std::vector<std::uint8_t, core::DefaultInitAllocator<std::uint8_t>>;

struct MappedView {
    ViewTexture texture;  ///< flash photograph's texture and weights
    /// Per extra frame, its samples at the seen texels with (x + y) % extraStride == 0, in
    /// row-major order. Sparse lists instead of full-size textures: the extra frames only feed
    /// the lighting estimate.
    std::vector<std::vector<ExtraSample>> extra;
    /// For InverseMappingOptions::mirrorView: mirrorFill's `direct` flags (empty otherwise).
    std::vector<std::uint8_t> direct;
    /// With InverseMappingOptions::recordFootprint: the photo's size, 1 channel, 255 on every
    /// pixel of an accepted sample's bilinear 2×2 footprint, 0 elsewhere (empty otherwise).
    Image8 footprint;
    /// Per texel, 1 where its surface point faces the view (n·v > 0, in front of the camera)
    /// but projects outside the photograph: the camera's frame cropped it, a wider frame could
    /// have seen it. Unchanged by mirroring (row-major, the surface's size).
    TexelFlags beyondFrame;
};

/// inverseMap for several views in one pass over the texels: the texel's surface point and
/// normal are evaluated once and projected into every view.
Result<std::vector<MappedView>> inverseMapViews(const core::Mesh& mesh, const TexelSurface& surface,
                                                const std::vector<ViewImages>& views,
                                                const InverseMappingOptions& options = {});

/// Fills the texels a single profile camera cannot see from the mirrored texel (the layout is
/// mirror-symmetric: (−X, Y, Z) ↔ column W−1−i, docs/architecture.md §3): each texel keeps
/// whichever of its own sample and its mirror's has the larger weight. Applies the same choice to
/// `extra` (e.g. the ambient texture).
void mirrorFill(ViewTexture& profile, std::vector<ViewTexture*> extra = {});

/// mirrorFill with rows in parallel; `direct` (if given) is set to 1 where the texel kept its
/// own sample with weight > 0 (seen directly), 0 where it took the mirror's or has none.
void mirrorFill(ViewTexture& profile, std::vector<std::uint8_t>* direct, int threads);

/// Combines two profile cameras (left and right) per texel by the larger weight.
ViewTexture combineByWeight(const ViewTexture& a, const ViewTexture& b);

// ---------------------------------------------------------------- 2. lighting correction (§3.5)

struct LightingOptions {
    bool enabled = true;
    bool keepFront = false;      ///< leave the front unchanged, relight the profile like it
    float minWeight = 0.35f;     ///< texels "well represented" in both views: w_f, w_p ≥ this
    float minIntensity = 0.04f;  ///< ignore near-black texels (noise, shadows)
    int threads = 0;             ///< 0: hardware concurrency
};

struct LightingEstimate {
    bool applied = false;
    bool fromAmbient = false;  ///< Id/Ia from flash/ambient frames (per view) or from the overlap
    double ratioFront = 0;     ///< Id/Ia used for the front view (mean of the channels)
    double ratioProfile = 0;   ///< Id/Ia used for the profile view (mean of the channels)
    double profileGain = 1;    ///< relative scale applied to the profile after relighting
    double scale = 1;          ///< common scale keeping the intensity range
    std::size_t samples = 0;   ///< texels used for the estimate
};

/// Lempitsky et al. §3.5: Lambertian flash-at-camera + ambient, c = c_v / ((n·v) I_d + I_a).
/// Without ambient frames, I_d/I_a is the least-squares solution over texels well seen in both
/// views (shared by both images, as in the paper). With ambient textures (same sampling), each
/// view's I_d/I_a is fitted per colour channel (flash and ambient light differ in colour) from
/// flash/ambient = (I_d/I_a)(n·v) + 1, and the profile's remaining scale
/// is matched to the front over the overlap. The ambient textures are read where their weight is
/// > 0 (they may be sparse, see InverseMappingOptions::stride, and need not be mirrored); colours
/// of `front` and `profile` are changed in place.
LightingEstimate correctLighting(ViewTexture& front, ViewTexture& profile,
                                 const ViewTexture* frontAmbient, const ViewTexture* profileAmbient,
                                 const LightingOptions& options);

/// The same with the ambient frames as sparse samples (inverseMapViews' extra samples of each
/// view: flash and ambient colour and w at the same texel, before mirroring).
LightingEstimate correctLighting(ViewTexture& front, ViewTexture& profile,
                                 const std::vector<ExtraSample>* frontAmbient,
                                 const std::vector<ExtraSample>* profileAmbient,
                                 const LightingOptions& options);

// ---------------------------------------------------------------- 3. optimal merging lines (§3.2)

struct MergingLineOptions {
    std::array<float, 9> visualFilter{};  ///< v_ij; filled with kDefaultVisualFilter by default
    float lambda = 0.05f;                 ///< λ of the penalty
    float blankPenalty = 10.f;            ///< K of the penalty
    /// Stripe derivation: a column belongs to the overlap when, over the rows where it is covered,
    /// at least `stripeRowFraction` of texels have both w_f and w_p ≥ `stripeMinWeight`.
    float stripeMinWeight = 0.05f;
    float stripeRowFraction = 0.25f;
    /// The front covers the face up to the cheeks' outline: per row, the front core is the run
    /// of columns out from the atlas centre (u = 0.5) that the front sees at least as well as
    /// the profile (w_f ≥ w_p, w_f > 0) or at least at `frontCoreMinWeight`, ended by
    /// `frontCoreRun` consecutive columns where neither holds (as a fraction of the width:
    /// longer than the sides of the nose, which the level-of-detail regions give to the
    /// profile). A merging line inside the core costs K per core texel it hands to the
    /// profile. 0: no core.
    float frontCoreRun = 1.f / 20;
    /// A texel the front sees at least this well (w_f = n·v) belongs to the front core even
    /// where the profile sees it better. 0: the core is w_f ≥ w_p only.
    float frontCoreMinWeight = 0.5f;
    int threads = 0;
    MergingLineOptions();
};

/// A column range [sl, sr] of the texture in which one merging line runs.
struct Stripe {
    int sl = 0;
    int sr = 0;
};

/// The two stripes (left: u < 0.5, right: u ≥ 0.5) from the weights, or an error naming the
/// side where front and profile do not overlap.
Result<std::array<Stripe, 2>> findStripes(const Plane& wf, const Plane& wp,
                                          const MergingLineOptions& options);

/// Penalty p_st of §3.2 for one stripe. `profileOnLeft`: the profile lies left of the line (left
/// stripe) or right of it (right stripe). |d| is the mean absolute RGB difference of the filtered
/// colours in 1/255 units. The filtered images are of the texture's width or of the stripe's
/// (column sl at 0, visualFilterColumns). Result: (sr − sl + 1) × height, row-major.
/// `core` (optional, one entry per row): the front core's outermost column on this side (-1:
/// no core in the row); a line position that hands core texels to the profile adds K per
/// such texel (MergingLineOptions::frontCoreRun).
Plane mergingPenalty(const ImageF& frontFiltered, const ImageF& profileFiltered, const Plane& wf,
                     const Plane& wp, const Stripe& stripe, bool profileOnLeft,
                     const MergingLineOptions& options, const std::vector<int>* core = nullptr);

/// The front core's outermost column per row on each side (left: u < 0.5, right), -1 where the
/// row has none (MergingLineOptions::frontCoreRun, frontCoreMinWeight).
std::array<std::vector<int>, 2> frontCore(const Plane& wf, const Plane& wp, float run,
                                          float minWeight = 0.f);

/// Minimum-penalty 8-connected path from the top to the bottom row (dynamic programming):
/// column of the path per row, in stripe coordinates (0 .. width-1).
std::vector<int> minimumPath(const Plane& penalty);

struct MergingLines {
    std::array<Stripe, 2> stripes{};
    std::vector<int> left;   ///< per row, texture column of the left line (profile at ≤ it)
    std::vector<int> right;  ///< per row, texture column of the right line (profile at ≥ it)
    double leftPenalty = 0;
    double rightPenalty = 0;
    /// The front core's outermost column per row (left side, right side), -1: none.
    std::array<std::vector<int>, 2> core;
    /// The same for the core of w_f ≥ w_p alone, and MergingLineOptions::frontCoreMinWeight:
    /// beyond that core, texels the front sees at least that well are not level-of-detail
    /// candidates (mergeTextures). Empty / 0: every w_f < w_p texel between the lines is one.
    std::array<std::vector<int>, 2> lodCore;
    float lodKeepWeight = 0.f;
};

Result<MergingLines> findMergingLines(const ViewTexture& front, const ViewTexture& profile,
                                      const TexelSurface& surface,
                                      const MergingLineOptions& options);

// ---------------------------------------------------------------- 4. merge + level of detail
// (§3.3)

struct MergeOptions {
    /// Take T_p = {w_f < w_p} inside the front part from the profile, less the band that
    /// frontCoreMinWeight adds to the front core (MergingLines::lodCore, lodKeepWeight).
    bool levelOfDetail = true;
    /// Drop T_p components smaller than this many texels (speckle where w_f ≈ w_p).
    int minLodRegion = 64;
    int threads = 0;  ///< row-parallel passes (0: hardware concurrency); same result for any
};

struct MergeResult {
    ImageF colour;    ///< merged colours (blank texels 0)
    LabelMap labels;  ///< Front / Profile / Blank / Outside
    std::size_t lodTexels = 0;
    int lodRegions = 0;
};

/// Front between the merging lines, profile outside; then the T_p regions inside the front part;
/// texels whose chosen source has no data take the other one; texels neither view sees are Blank.
MergeResult mergeTextures(const ViewTexture& front, const ViewTexture& profile,
                          const TexelSurface& surface, const MergingLines& lines,
                          const MergeOptions& options);

// ---------------------------------------------------------------- 5b. multiband alternative (§3.4)

/// Burt–Adelson multiresolution spline, Lempitsky et al. §3.4 last paragraph: Laplacian pyramids of
/// the two textures blended level by level with the Gaussian pyramid of the texel weights' front
/// share w_f / (w_f + w_p) ("using our weights rather than" a region mask). `merge` supplies the
/// blank and outside texels, which keep the merged values. Texels a source does not see take the
/// other source's data before decomposition so that missing data does not bleed in.
ImageF multibandBlend(const ViewTexture& front, const ViewTexture& profile,
                      const MergeResult& merge, int levels = 6);

// ---------------------------------------------------------------- 6. blank filling (§3.6)

struct BlankFillOptions {
    std::array<float, 3> defaultColour{0.5f, 0.42f, 0.36f};  ///< 0..1 RGB initial guess
    bool compensate = true;  ///< then propagate the boundary difference (§3.4 formula)
    /// Cell size (texels) of the propagated field in blank regions (CompensationPass::coarse):
    /// blank texels carry no photograph detail, only the smooth fill.
    int coarse = 4;
    /// Fill the texels outside the UV layout too (push–pull), so that mip-maps and bilinear
    /// lookups at island edges do not pull in black. 0: leave them black.
    int bleed = 1;
    /// Width of the band on each side of the back seam (fraction of the atlas width) over which
    /// closeBackSeam evens the two sides out; 0: off.
    float backSeamBand = 1.f / 16;
    int threads = 0;
};

struct BlankFillStats {
    std::size_t blankTexels = 0;  ///< covered texels seen by no camera
    int regions = 0;
};

BlankFillStats fillBlanks(ImageF& colour, LabelMap& labels, const BlankFillOptions& options,
                          const std::array<float, 9>& visualFilter);

/// The layout is cut at the back (u = 0 / 1, docs/architecture.md §3.4): columns 0 and W−1 are
/// the same line of the head, but the regions beside it are compensated and blank-filled each
/// from its own side of the atlas (the left and right merging lines, which a front photo lit
/// from one side makes differ), so the two sides meet there with a step. Per row, the step
/// d = c(W−1) − c(0) (means of the three edge columns, smoothed over ±`band`/4 rows) is split
/// between the sides: covered texels at distance x < `band` from the edge move by ±d/2 · f(x/band),
/// f = 1 − smoothstep, so that both edges take the mean and nothing beyond the band changes.
void closeBackSeam(ImageF& colour, const LabelMap& labels, int band, int threads = 0);

/// Push–pull hole filling: texels with valid ≤ 0 get a smooth fill from the valid ones
/// (mask-weighted pyramid down, then coarse-to-fine fill). Valid texels are unchanged. The
/// full-size passes run on `threads` threads (0: hardware concurrency); same result for any.
void pushPullFill(ImageF& colour, const Plane& valid, int threads = 0);

// ---------------------------------------------------------------- 7. normal map (Kán §3.3)

/// Grey copy (Rec. 601 luma, 0..255) as height; x/y differences with the next texel times
/// `heightScale`; normal = normalise((1,0,dx) × (0,1,dy)) = normalise(−dx, −dy, 1), with the
/// tangent frame u right, v up (OpenGL convention, y difference taken towards +v); stored as
/// RGB (n + 1) / 2 · 255. The rows come from core::normalMapRow (core/normal_map.h), which the
/// renderer's map for models without one uses as well.
Image8 normalMap(const ImageF& colour, float heightScale = core::kNormalMapHeightScale,
                 int threads = 0);

/// The stage's last pass: clamps `colour` to 0..1 in place and returns its 8-bit copy and the
/// normal map of the clamped colours (= normalMap of the clamped image), in one row-parallel
/// pass over the colours.
std::pair<Image8, Image8> clampedTextureAndNormals(ImageF& colour,
                                                   float heightScale = core::kNormalMapHeightScale,
                                                   int threads = 0);

// ---------------------------------------------------------------- 8. baselines

/// Kán §3.3: front "rectangle" between two fixed joint columns (the eyes' outer corners),
/// profile (and its mirror) outside, linear blend over `blendTexels` centred on each joint.
ImageF seed2Baseline(const ViewTexture& front, const ViewTexture& profile, int jointLeft,
                     int jointRight, int blendTexels, LabelMap* labels = nullptr);

/// Lempitsky et al. §1.1: weighted sum of all views, weights n·v.
ImageF weightedBaseline(const std::vector<const ViewTexture*>& views, LabelMap* labels = nullptr);

}  // namespace headbooth::pipeline::texture
