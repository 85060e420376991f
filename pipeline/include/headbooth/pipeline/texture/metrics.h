#pragma once
// Texture quality metrics. All over the texels of the atlas' layout.

#include <array>
#include <optional>

#include "headbooth/pipeline/texture/texture_maps.h"

namespace headbooth::pipeline::texture {

/// Seam colour step, in 1/255: for every pair of 4-adjacent seen texels with different labels
/// (Front | Profile), the signed difference of the one-sided 7×7 means (each side over its own
/// label, Front minus Profile). The signed differences are averaged per 32×32 tile so that the
/// photographs' fine detail (zero-mean) cancels and a systematic step remains; the result is
/// the pair-weighted mean over tiles of |tile mean| (mean of the three channels). Rows of tiles
/// in parallel (`threads`, 0: hardware concurrency); the value does not depend on the split.
struct SeamStep {
    double step255 = 0;
    std::size_t pairs = 0;
};
SeamStep seamStep(const ImageF& colour, const LabelMap& labels, int threads = 0);

/// Detail retention: Σ h(result)·h(best) / Σ h(best)² with h = c − mean3×3(c) (high pass), where
/// the best view is the one with the larger weight per texel; over texels whose 3×3 window is
/// seen (labels Front/Profile) and lies where the best view has data. The projection onto the
/// best view's detail (rather than an energy ratio) counts only detail that belongs there: blur
/// lowers it, while seams or another view's noise do not raise it. 1 = all detail kept.
double detailRetention(const ImageF& result, const LabelMap& labels, const ViewTexture& front,
                       const ViewTexture& profile, int threads = 0);

/// Comparison with a ground-truth texture (same layout, resized beforehand) over the texels
/// labelled Front/Profile (the stage passes only texels a camera saw, not mirrored ones), after a
/// least-squares gain per colour channel (lighting is recovered only up to scale).
struct GroundTruthScores {
    double psnr = 0;  ///< dB, peak 1
    double ssim = 0;  ///< mean of the per-channel SSIM maps (Gaussian σ 1.5) over the seen texels
    std::array<double, 3> gain{1, 1, 1};
    std::size_t texels = 0;
};
GroundTruthScores compareToGroundTruth(const ImageF& result, const ImageF& truth,
                                       const LabelMap& labels);

struct TextureMetrics {
    SeamStep seam;
    double detailRetention = 0;
    std::size_t coveredTexels = 0;
    std::size_t blankTexels = 0;  ///< covered texels seen by no camera
    double blankFraction = 0;     ///< blankTexels / coveredTexels
    /// Blank texels that a camera faced but whose photograph's frame cropped them
    /// (PreparedTexture::beyondFrame): the framing's share of the blank, not the pipeline's.
    std::size_t blankBeyondFrameTexels = 0;
    double blankBeyondFrameFraction = 0;  ///< blankBeyondFrameTexels / coveredTexels
    std::optional<GroundTruthScores> groundTruth;
};

}  // namespace headbooth::pipeline::texture
