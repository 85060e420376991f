#pragma once
// Boundary compensation of Lempitsky et al. §3.4 ("Compensating visual difference") and its
// alternatives.
//
// For a connected set T of texels taken from one source with boundary ∂T = {(s_k, t_k)} and
// visual differences d_k (§3.2) at the boundary, every interior texel i gets
//     c_i += (Σ_k 1/r_ik)⁻¹ · Σ_k d_k / r_ik,     r_ik = (s_i − s_k)² + (t_i − t_k)²   (texels²)
// and every boundary texel c_k += d_k. Texels outside T are never changed.
//
// The naive sum costs O(N·K). inverseSquareFast() computes the same two sums (numerator and
// denominator) with a hierarchical scheme: texels are grouped in square tiles (16, 32, 64, ...
// texels); the field of the boundary texels that are well separated from a tile (at least one
// tile of the same size between them) is smooth there, so it is summed directly at 6×6 Chebyshev
// nodes of the tile and carried down to child tiles by Chebyshev interpolation; only boundary
// texels in the 3×3 neighbour tiles at the finest level are summed per texel. The interpolation
// error of 1/r² over a separation of one tile width is ~1e-5 relative, so the results equal the
// naive formula to well below 1e-4 (measured: ≤ 6e-6 for |d| ≤ 0.3)
// (tests/texture/compensation_test.cpp checks it).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "headbooth/pipeline/texture/texture_maps.h"
#include "headbooth/result.h"

namespace headbooth::pipeline::texture {

struct TexelPoint {
    int x = 0;
    int y = 0;
};

/// A boundary texel with its colour difference d_k (RGB, 0..1 units).
struct BoundarySample {
    int x = 0;
    int y = 0;
    std::array<float, 3> d{0.f, 0.f, 0.f};
};

using Rgb = std::array<float, 3>;

/// Reference: the paper's formula summed naively in double precision. Targets must not coincide
/// with a source; with no sources every correction is 0.
std::vector<Rgb> inverseSquareBruteForce(const std::vector<TexelPoint>& targets,
                                         const std::vector<BoundarySample>& sources);

struct FastInterpolationOptions {
    int leafTile = 16;  ///< finest tile size in texels
    int threads = 0;    ///< 0: hardware concurrency
};

/// Same values as inverseSquareBruteForce (to ~1e-6 of the range of d), O((N + K)·log) time.
std::vector<Rgb> inverseSquareFast(const std::vector<TexelPoint>& targets,
                                   const std::vector<BoundarySample>& sources,
                                   const FastInterpolationOptions& options = {});

/// The same field evaluated on a grid of factor×factor texel cells and interpolated bilinearly
/// to the targets: each cell holding boundary texels becomes one source with their mean d_k;
/// the cells holding targets are evaluated with inverseSquareFast at the cell centres. The field
/// is smooth away from the boundary, so this is close to the exact formula there (within a few
/// texels of the boundary it is the cell-level average); about factor² fewer evaluations and
/// factor (lines) to factor² (areas) fewer sources. factor 1 = inverseSquareFast.
std::vector<Rgb> coarseInverseSquare(const std::vector<TexelPoint>& targets,
                                     const std::vector<BoundarySample>& sources, int factor,
                                     int threads = 0);

/// How the visual difference along region boundaries is removed.
enum class CompensationMethod {
    Compensate,  ///< Lempitsky et al. §3.4 inverse-square propagation into the profile regions
                 ///< (default)
    BruteForce,  ///< the same formula summed naively (reference; slow)
    Poisson,     ///< membrane (Laplace) interpolation of the boundary differences
    None,        ///< no compensation
};

const char* toString(CompensationMethod method);
Result<CompensationMethod> compensationMethodFromString(const std::string& name);

/// What a compensation pass did.
struct CompensationStats {
    int regions = 0;                 ///< connected regions processed
    std::size_t regionTexels = 0;    ///< texels changed
    std::size_t boundaryTexels = 0;  ///< boundary samples used
    double meanAbsBoundaryDiff = 0;  ///< mean |d_k| before compensation (0..1 units)
};

/// Robust boundary differences (docs/texture.md "Robust boundary differences"). With the plain
/// §3.2 differences (all fields 0) d_k is the 3×3 visual filter of the reference minus that of
/// the region at the boundary texel. Where the views disagree along the boundary because the
/// surface slid under the photographs (misregistration, not lighting), that d_k carries image
/// detail — a hairline, an eyebrow, a shadow edge seen at two places — and the propagation
/// spreads it over the whole region. Each stage below removes part of it; 0 switches it off.
struct RobustBoundary {
    /// > 0: d_k is the per-channel mean of (reference − region colour) over the texels of the
    /// (2·footprint+1)² box around the boundary texel that are region texels with valid
    /// reference data — both views compared on the same texels (the low-passed difference).
    int footprint = 0;
    /// > 0: each d_k is then replaced by the per-channel median of the d within Chebyshev
    /// distance `medianRadius` texels of it on the component's boundary (medianAlongBoundary).
    int medianRadius = 0;
    /// > 0: each d_k is finally clamped to m ± madClamp·1.4826·MAD per channel, m and MAD the
    /// median and median absolute deviation of the component's d (clampToMad).
    float madClamp = 0.f;
    bool enabled() const { return footprint > 0 || medianRadius > 0 || madClamp > 0.f; }
};

/// Replaces each d_k by the per-channel median of the d of the samples within Chebyshev
/// distance `radius` texels of it (itself included); radius ≤ 0 leaves them unchanged.
void medianAlongBoundary(std::vector<BoundarySample>& samples, int radius);

/// Clamps each channel of every d_k to median ± k·1.4826·MAD of that channel over `samples`
/// (1.4826·MAD estimates the standard deviation of normally distributed d); k ≤ 0 leaves them
/// unchanged.
void clampToMad(std::vector<BoundarySample>& samples, float k);

/// Input of one compensation pass over a label map.
struct CompensationPass {
    Label region = Label::Profile;  ///< texels to change (each 4-connected component is one T)
    /// Colours the region must match at its boundary (the front texture for the merge, the known
    /// texels for blank filling) and where they are valid (> 0). ĉ_ref at a boundary texel is
    /// their visual filter over the valid 3×3 neighbours.
    const ImageF* reference = nullptr;
    const Plane* referenceMask = nullptr;
    /// If not empty, the reference is valid where the texel's label is one of these, instead of
    /// referenceMask (blank filling: the known Front and Profile texels, no mask to build).
    std::vector<Label> referenceLabels;
    /// A region texel is a boundary texel when a 4-neighbour carries one of these labels.
    std::vector<Label> adjacent = {Label::Front};
    std::array<float, 9> visualFilter{};  ///< v_ij of §3.2, row-major 3×3
    CompensationMethod method = CompensationMethod::Compensate;
    /// Compensate only: evaluate the propagated field on factor×factor cells
    /// (coarseInverseSquare) for components of at least kCoarseMinTexels interior texels;
    /// 1 = the exact formula everywhere. Boundary texels always get their own c + d_k.
    int coarse = 1;
    /// How d_k is measured (off by default; the profile pass of the texture stage sets
    /// TextureParams::robustBoundary).
    RobustBoundary robust;
    int threads = 0;
};

/// Components smaller than this are compensated exactly even when CompensationPass::coarse > 1.
inline constexpr std::size_t kCoarseMinTexels = 4096;

/// Applies one pass in place: `texture` holds the merged colours; at each boundary texel
/// d_k = ĉ_ref − ĉ_src, with ĉ_src the visual filter of the region's own colours (over region
/// texels only); the region is then corrected by the selected method.
CompensationStats compensateRegions(ImageF& texture, const LabelMap& labels,
                                    const CompensationPass& pass);

/// Membrane interpolation: the harmonic function over `targets` ∪ sources that equals d_k at the
/// sources (Neumann elsewhere), per channel. Solved on the texel grid by coarse-to-fine
/// Gauss–Seidel; used by CompensationMethod::Poisson.
std::vector<Rgb> membraneInterpolate(const std::vector<TexelPoint>& targets,
                                     const std::vector<BoundarySample>& sources, int sweeps = 60);

}  // namespace headbooth::pipeline::texture
