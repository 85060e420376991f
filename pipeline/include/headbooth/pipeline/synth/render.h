#pragma once
// Photographs of a synthetic person: deferred shading of the CPU rasterizer's output (triangle id
// + barycentrics per sample), bilinear texture lookups, supersampled anti-aliasing, a lit
// backdrop and sensor noise.
//
// Light model (Lempitsky et al. §3.5, per colour channel c, linear pixel values — no gamma curve,
// so the model holds exactly on the 8-bit values before noise):
//   pixel_c = 255 · albedo_c · (ambient_c + flash_c · max(0, n · l) · falloff)
// with l the unit vector to the camera (the flash sits at the lens) and falloff = 1 for
// orthographic views, (D / |X − C|)² for pinhole views (D: camera distance to the look-at point).

#include <cstdint>
#include <vector>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/mesh.h"
#include "headbooth/pipeline/core/view.h"
#include "headbooth/pipeline/synth/person.h"

namespace headbooth::pipeline::synth {

/// Light intensities of one exposure (per channel; 1.0 = albedo maps to full scale).
struct LightSetup {
    Rgb flash{0, 0, 0};
    Rgb ambient{0.3f, 0.3f, 0.3f};
};

/// Per-pixel shading terms of one view, averaged over the supersamples, from which any
/// exposure is composed cheaply: pixel = ambient·albedo + flash·lit + (1 − coverage)·backdrop.
struct RenderLayers {
    int width = 0;
    int height = 0;
    std::vector<Rgb> albedo;      ///< Σ albedo / S over covered samples
    std::vector<Rgb> lit;         ///< Σ albedo · max(0, n·l) · falloff / S
    std::vector<float> coverage;  ///< covered samples / S
};

struct RenderOptions {
    int supersample = 2;  ///< samples per pixel along each axis (anti-aliasing)
    int threads = 0;
};

/// Rasterises `mesh` (head frame, with normals and UVs) seen by `view` and shades it with
/// `texture` (UV layout of mesh.h). `flashDistanceMm` is D of the falloff (ignored when
/// orthographic).
RenderLayers renderLayers(const core::Mesh& mesh, const core::Image8& texture,
                          const core::View& view, double flashDistanceMm,
                          const RenderOptions& options = {});

/// A studio backdrop: a painted wall with a gentle vertical gradient and soft blotches, lit by
/// the ambient light and a fraction of the flash that falls off from the image centre.
struct Backdrop {
    Rgb colour{0.55f, 0.58f, 0.62f};
    float gradient = 0.12f;  ///< relative brightness drop from top to bottom
    float blotches = 0.05f;
    float flashShare = 0.35f;  ///< fraction of the flash that reaches the wall
    std::uint64_t seed = 0;
    /// Curtain folds: depth (0..1) of the vertical shading bands of a hanging curtain, irregularly
    /// spaced about foldPeriod (fraction of the image width) apart; 0: a flat wall.
    float folds = 0.0f;
    float foldPeriod = 0.12f;
    /// Where the flash's share on the wall peaks (fractions of the width and height) and how
    /// wide it spreads (Gaussian, × the squared half diagonal): smaller is a steeper falloff.
    float spotX = 0.5f, spotY = 0.5f;
    float spotWidth = 1.2f;
};

/// Composes an exposure (float, 0..255 scale, not clipped yet).
core::ImageF compose(const RenderLayers& layers, const Backdrop& backdrop, const LightSetup& light);

/// The backdrop's albedo per pixel (RGB float), computed once per image size.
core::ImageF backdropAlbedo(int width, int height, const Backdrop& backdrop);
/// compose() over a precomputed wall albedo (backdropAlbedo of the same size).
core::ImageF compose(const RenderLayers& layers, const core::ImageF& wallAlbedo,
                     const Backdrop& backdrop, const LightSetup& light);

/// Sensor noise: near-Gaussian with variance readSigma² + shotGain · value (8-bit units), drawn
/// from a hash of (seed, pixel, channel); then rounding and clipping to 8 bits.
struct SensorNoise {
    float readSigma = 1.2f;
    float shotGain = 0.02f;
};
core::Image8 expose(const core::ImageF& image, const SensorNoise& noise, std::uint64_t seed);

}  // namespace headbooth::pipeline::synth
