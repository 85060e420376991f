#pragma once
// Internal to the fit stage (pipeline/src/fit/): the types and steps that the stage's sources
// share. The steps run in the order of fitHead (fit.cpp): targets, global scale (step a), local
// feature transforms (step b), multi-stage RBF (step c), contour adjustment (step d).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "headbooth/parallel.h"
#include "headbooth/pipeline/fit/fit.h"

namespace headbooth::pipeline::fit::detail {

using Eigen::Vector2d;
using Eigen::Vector3d;
using registration::Observations;
using registration::Registration;
using Vec3 = core::Vec3f;

/// A 3-D target for one template vertex; only the flagged axes are constrained.
struct Target {
    std::string name;
    std::int32_t vertex = -1;
    Vector3d position = Vector3d::Zero();
    Eigen::Vector3i axes = Eigen::Vector3i::Zero();  ///< 1 where constrained
    /// Weight of each constrained axis where targets on one vertex are averaged (controlPoints):
    /// (px per mm)² / (landmark count) of the view the axis comes from, so the compromise
    /// minimises the sum of the views' squared landmark RMS (see buildTargets).
    Vector3d weight = Vector3d::Zero();
};

inline Vector3d pos(const core::Mesh& m, std::int32_t v) {
    return m.positions[v].cast<double>();
}

/// Image scale (px per mm) at the head: the orthographic scale, or fx over the depth of the
/// head-frame origin for a pinhole view.
inline double pxPerMm(const core::View& v) {
    return v.projection == core::Projection::Pinhole
               ? v.fx / std::max(1.0, v.depth(Vector3d::Zero()))
               : v.scale;
}

// ---------- targets (targets.cpp) ----------

/// Whether a detected profile point is a fit target. The tragus is not: on the synthetic people
/// it lands 8.5 % of the head height below the template's tragus vertex (docs/detection.md), and
/// pulled there the ear feature folds the side of the head. It stays in the detection output; the
/// landmark RMS (metrics.cpp) leaves it out too, since it measures how well the targets are met.
bool isProfileFitTarget(const std::string& name);

/// The merged mid-line points (a profile point on the same template vertex as a front inner
/// landmark) whose two heights in reg.midlineY differ by more than
/// params.maxHeightDisagreementMm, with the difference (mm): Registration::frontHeightOnly.
std::map<std::string, double> frontHeightOnly(const Registration& reg,
                                              const model::HeadTemplate& tmpl,
                                              const FitParams& params);

/// Targets in the registered head frame from both views (Lempitsky et al. §2.1: x and z from their
/// own projections, y from both where a point is seen twice).
///
/// Where the two views constrain the same coordinate (the height of a mid-line point), the
/// target is their weighted mean with weight (px/mm)² / N per view, N = the view's landmark count
/// (front 17–67, profile named points): that compromise minimises RMS_front² + RMS_profile², the
/// landmark RMS being per view. An even split would charge the profile, with a fifth of the front's
/// landmarks, the same share of each height disagreement, and its RMS would go over 2 px on the
/// stomion / pronasale heights alone (`FitParams::balanceViews`).
///
/// Pinhole views (calibrated rig): a pixel fixes a ray, not a point on the image plane, so each
/// front landmark is taken where its ray meets the plane Z = (the landmark vertex's depth in
/// `mesh`), and each profile point where its ray meets X = 0 (every profile target is a mid-line
/// point). Orthographic views ignore the depths.
std::vector<Target> buildTargets(const Observations& obs, const model::HeadTemplate& tmpl,
                                 const Registration& reg, const core::Mesh& mesh,
                                 const FitParams& params);

// ---------- threads ----------

/// fn(i) for each vertex i of [0, n), on up to `threads` threads (FitParams::threads, 0 = the
/// hardware's) but one per 2048 vertices at most: fewer do not pay for starting a thread.
template <typename F>
void forEachVertex(int n, int threads, F&& fn) {
    parallelForEach(n, std::min(threadCount(threads), std::max(1, n / 2048)), fn);
}

/// Runs f and g, on two threads when more than one is allowed (FitParams::threads, 0 = the
/// hardware's) and the machine has two cores: the front and the profile view are independent.
template <typename F, typename G>
void bothViews(int threads, F&& f, G&& g) {
    if (threadCount(threads) <= 1) {
        f();
        g();
        return;
    }
    std::thread t(std::forward<G>(g));
    f();
    t.join();
}

// ---------- template graph (graph.cpp) ----------

/// Edge graph of the template (topology only; edge lengths are taken from the current mesh when
/// the graph is used). Welded vertices (UV seams) collapse onto their canonical vertex. Compact
/// (CSR) adjacency: the neighbours of canonical vertex v are nbr[start[v] .. start[v+1]).
struct Graph {
    std::vector<std::int32_t> welded;
    std::vector<std::int32_t> start, nbr;
    std::vector<std::int32_t> canonical;  ///< list of canonical vertices
    /// Per triangle: within kOpeningBandMm of the mesh's open boundary (the neck's cut), where a
    /// camera may see the inside of the surface through the opening (coverage rasterises these
    /// triangles whichever way they face).
    std::vector<char> nearOpening;
};

constexpr float kOpeningBandMm = 40.f;

/// The graph of a template mesh, built once per template (topology does not change while
/// fitting). Keyed by the template mesh's address and sizes.
std::shared_ptr<const Graph> templateGraph(const core::Mesh& tmplMesh);

/// Area-weighted vertex normals, as core::Mesh::recomputeNormals but with the template's welded
/// ids (which the fit keeps: every step moves coincident vertices alike) instead of hashing the
/// positions again on every call.
void recomputeNormals(core::Mesh& mesh, const Graph& g);

// ---------- masks at reduced resolution (masks.cpp) ----------

/// A binary mask sampled every `ds` pixels of a full-resolution image: cell (i, j) stands for
/// the full-resolution pixel (ds·i + (ds−1)/2, ds·j + (ds−1)/2) (pixel-centre convention).
struct Mask {
    core::Image8 img;
    int ds = 1;
    bool inside(const Vector2d& fullPx) const {
        const double o = 0.5 * (ds - 1);
        const int x = static_cast<int>(std::lround((fullPx.x() - o) / ds)),
                  y = static_cast<int>(std::lround((fullPx.y() - o) / ds));
        if (x < 0 || y < 0 || x >= img.width || y >= img.height) return false;
        return img.at(x, y) > 127;
    }
};

/// The photo mask counted per cell of a 1/ds grid: how many of the ds × ds full-resolution
/// pixels of each cell are inside (ds ≤ 15). The IoU metric compares the mesh coverage sampled at
/// the cell centres with these counts, so only the mesh is sampled; sampling the photo mask too
/// (one pixel per cell, or a majority vote) biases the figure where the outline runs along the grid
/// — up to 0.003 against the full-resolution IoU at ds = 2.
struct CellCounts {
    core::Image8 count;  ///< inside pixels per cell
    core::Image8 area;   ///< pixels per cell (smaller in the last row and column)
    int ds = 1;
    bool empty() const { return count.empty(); }
};

CellCounts cellCounts(const core::Image8& full, int ds);

/// Silhouette IoU at full resolution estimated from the mesh coverage at 1/ds (one sample per
/// cell, standing for the cell's pixels) and the photo's exact counts per cell.
double iou(const Mask& mesh, const CellCounts& photo);

/// Coverage of the mesh in `view` at 1/ds resolution: the union of the projected triangles that
/// face the camera (no depth test — a silhouette needs none). The template is a closed surface
/// but for the neck's cut, which no booth camera looks into, so the camera-facing triangles
/// cover exactly what all triangles cover (checked against the unculled union on seeds 1–10,
/// both views, orthographic and pinhole: identical masks) at half the cost. Much cheaper than
/// core::rasterizeView, which also resolves depth and barycentrics at full resolution.
Mask coverage(const core::Mesh& mesh, const core::View& view, int ds, const Graph& g);

/// Head-frame displacement (mm) of X that moves its projection by dpx pixels, parallel to the
/// image plane.
Vector3d imageToHead(const core::View& view, const Vector3d& X, const Vector2d& dpx);

// ---------- step a: global scale (global_local.cpp) ----------

void applyGlobal(core::Mesh& mesh, const model::HeadTemplate& tmpl, const Observations& obs,
                 const Registration& reg, const std::vector<Target>& targets,
                 const FitParams& params);
/// Least-squares translation onto the targets (per constrained axis).
void applyGlobalShift(core::Mesh& mesh, const std::vector<Target>& targets);

// ---------- step b: local feature transforms (global_local.cpp) ----------

void applyLocal(core::Mesh& mesh, const model::HeadTemplate& tmpl,
                const std::vector<Target>& targets, const FitParams& params);

// ---------- step c: multi-stage RBF (rbf.cpp) ----------

/// One RBF stage of Lempitsky et al. §2.2, head frame (mm): per axis a, d_a(v) = Σ_k w_ak |v −
/// P_k| + affine part, interpolating the displacements of the control points that constrain axis a.
/// A coordinate the selected points do not spread along (< 5 mm: all the depth controls lie on
/// the mid-sagittal plane X = 0) is left out of that axis's affine part, which keeps the
/// system regular and the field symmetric in it.
///
/// With `FitParams::freeAxes` (default) an axis a control point does not constrain is
/// interpolated like any other vertex: the front landmarks carry no depth, so the nostril points
/// 31–35 move forward with the profile's subnasale instead of holding their depth 2–3 mm away
/// from it (the fold at the nose base that kept the subnasale off its target on 4 seeds).
Result<void> applyRbfStage(core::Mesh& mesh, const std::vector<Target>& targets,
                           const FitParams& params);

/// Local re-pin: displacements onto the targets interpolated with the compactly supported
/// Wendland C2 kernel φ(r) = (1 − r/R)⁴(4r/R + 1) (positive definite in 3-D, Wendland 1995), no
/// affine part, so vertices farther than R (mm, head frame) from every feature point keep their
/// position. Coincident control points are merged, and axes chosen, as in applyRbfStage.
void applyLocalRepin(core::Mesh& mesh, const std::vector<Target>& targets, const FitParams& params);

/// Step c: a sparse frame of the head, then every feature point (two applyRbfStage passes).
Result<void> applyRbf(core::Mesh& mesh, const std::vector<Target>& targets,
                      const FitParams& params);

// ---------- step d: contour adjustment (contours.cpp) ----------

/// `first`: the coverage of `mesh` in the front and profile view at maskDownscale, when the
/// caller has it already (the metrics of the step before).
void applyContours(core::Mesh& mesh, const model::HeadTemplate& tmpl, const Observations& obs,
                   const Registration& reg, const FitParams& params, const Graph& graph,
                   const std::array<Mask, 2>* first);

/// Pulls the vertices of triangles that turned over back towards their position before the
/// step (halving the move each round) until no triangle is flipped relative to the template.
/// With `pinned` (feature-point vertices the step put on their targets): first let the folded
/// *other* vertices follow them (Laplacian smoothing of the folded, unpinned vertices), so a
/// feature point pulled a few mm out of the template's surface — the subnasale onto the
/// detected columella–lip junction — takes its neighbours along instead of being pulled back.
void unflip(core::Mesh& mesh, const std::vector<Vec3>& before, const core::Mesh& reference,
            const Graph& g, const std::vector<char>* pinned = nullptr);

/// Canonical vertices of the targets (welded ids), 1 = pinned.
std::vector<char> pinnedVertices(const std::vector<Target>& targets, const Graph& g);

// ---------- metrics (metrics.cpp) ----------

/// Lempitsky et al. §2.1: each view keeps its own correction of what the one 3-D head cannot
/// reconcile (mid-line heights the two photos disagree on, detector noise).
void fitWarps(FitResult& r, const model::HeadTemplate& tmpl, const Observations& obs,
              const FitParams& params);

/// The silhouette IoU above the chin line (the head-frame plane Y = chin.y, seen edge-on in
/// `view`): the skull, face and hair the head template can reach. Below the chin the photo
/// silhouette is the neck plus what hangs beside or covers it (long hair, collars, shoulders).
/// `meshMask`: the mesh coverage; `photoMask` at full resolution.
double headIoU(const Mask& meshMask, const core::Image8& photoMask, const core::View& view,
               const Vector3d& chin);

/// The front's overlap test (FitParams::minFrontUpperIoU, minFrontLowerInside), in one pass.
/// Above the eye line (the plane through `eyes`, like the chin line) the photo silhouette is
/// skull and hair on it, which the template follows: IoU. Between the eye and chin lines it also
/// holds hair hanging beside the face, which no head template models; what must hold there is
/// that the head stays inside the silhouette (the share of the mesh's pixels the photo mask
/// covers) and covers the face (the share of the silhouette's pixels inside the detected jaw
/// outline `jaw`, landmarks 0–16 in photo pixels, that the mesh covers). `headIoU`: the IoU
/// above the chin line (headIoU()).
struct FrontOverlap {
    double headIoU = 0;
    double upperIoU = 0;
    double lowerInside = 0;
    double faceCovered = 0;
};
FrontOverlap frontOverlap(const Mask& meshMask, const core::Image8& photoMask,
                          const core::View& view, const Vector3d& chin, const Vector3d& eyes,
                          const std::array<Vector2d, 17>& jaw);

}  // namespace headbooth::pipeline::fit::detail
