#pragma once
// Geometry calibration: deform the generic head so that, rendered over the registered
// photographs, it matches them (Kán §3.3, then Lempitsky et al. §2.2). Steps, each switchable:
//   a. global scale — Kán eqs. (1)–(2): per-axis scale from head sizes in the two images
//      (width from the front, height from both, depth from the profile), about the head centre,
//      then a least-squares translation onto the landmarks;
//   b. local feature transforms — Kán eq. (3): per feature of the template's tree, a scale and
//      translation fitted to that feature's landmarks, blended by the feature's vertex weights;
//   c. multi-stage RBF — Lempitsky et al. §2.2: F(P_k) = T_k with radial basis φ(r) = r plus an
//      affine part (Eigen), applied in stages of roughly regularly spread feature points;
//   d. contour adjustment — Lempitsky et al. §2.2: mesh rim vertices move onto the photo
//      silhouettes (and the jaw line onto landmarks 0–16); other vertices move by the normalised
//      inverse-distance weighted displacements of the nearest contour points, distances along mesh
//      edges (Dijkstra).
// Frame: the head frame of registration.h (mm). Metrics after every step: landmark RMS (px) per
// view, silhouette IoU per view (CPU rasterizer), flipped-triangle count.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "headbooth/config/pipeline_fit.h"
#include "headbooth/pipeline/core/mesh.h"
#include "headbooth/pipeline/model/head_template.h"
#include "headbooth/pipeline/register/observations.h"
#include "headbooth/pipeline/register/registration.h"
#include "headbooth/result.h"

namespace headbooth::pipeline::fit {

struct FitParams {
    bool globalScale = true;
    bool localFeatures = true;
    bool rbf = true;
    bool contours = true;
    int contourIterations = 3;
    /// Contour displacements fade to 0 this far (along edges) from a contour. 120 mm carries the
    /// silhouette fit over the skull and hair between the outlines: texture PSNR medians on the
    /// eval suite of 30.04 dB (seeds 1–10) and 29.97 dB (21–30), against 29.68 and 29.71 dB at 45
    /// mm, with the Gauss-Seidel relaxation (docs/performance.md).
    double contourFalloffMm = 120.0;
    double maxContourStepPx = 40.0;  ///< search range for the photo silhouette along the rim normal
    double featureScaleMin = 0.7, featureScaleMax = 1.4;
    /// Bounds of the global per-axis scale relative to the template (step a).
    double globalScaleMin = 0.6, globalScaleMax = 1.6;
    /// Smoothing added to the RBF system's diagonal (mm): 0 interpolates exactly; a little
    /// smooths noisy detections (at the cost of landmark RMS).
    double rbfRegularisation = 1e-6;
    /// Refuse a fit whose final profile IoU above the profile's line (StepMetrics::
    /// profileHeadIoU) is below this ("FitFailed").
    double minIoU = 0.8;
    /// Refuse a fit whose front IoU above the eye line (StepMetrics::frontUpperIoU) is below
    /// this; whose mesh between the eye and chin lines lies less than `minFrontLowerInside`
    /// inside the front silhouette (StepMetrics::frontLowerInside); or that covers less than
    /// `minFrontFaceCovered` of the silhouette inside the detected jaw line there
    /// (StepMetrics::frontFaceCovered). Hair hanging beside the face takes no part: no head
    /// template models it (docs/fit.md, "The overlap test").
    double minFrontUpperIoU = 0.85;
    double minFrontLowerInside = 0.85;
    double minFrontFaceCovered = 0.85;
    /// Refuse a fit whose final landmark RMS in either view exceeds this many px.
    double maxLandmarkRmsPx = 25.0;
    int threads = 0;
    /// Gauss-Seidel rounds blending neighbouring contour displacements (step d).
    int contourRelaxIterations = 12;
    /// Then rounds over every reached vertex, the contour vertices included: neighbouring rim
    /// pulls that disagree are blended (on real pair 023/front+left three rounds halve the
    /// folded vertices the contour step leaves for the un-flip pass, 1043 to 516).
    int contourSourceRelaxIterations = 3;
    /// The mesh coverage used for rim detection (step d) is rasterised at 1/maskDownscale of
    /// the photo resolution; the photo outline itself is searched at full resolution.
    int maskDownscale = 2;
    /// The IoU metric samples the mesh coverage once per metricsDownscale² photo pixels against
    /// the photo mask's exact pixel counts per cell (1..15; 1 = full resolution). At 2 it is
    /// within 0.002 of the full-resolution IoU (docs/fit.md) and the contour step reuses the
    /// coverage of the metrics before it.
    int metricsDownscale = 2;
    /// Compute the metrics after every step (otherwise only after the last, which the
    /// FitFailed bounds need).
    bool metrics = true;
    /// After the contour step, re-pin the feature points with one RBF pass.
    bool contourRepin = true;
    /// Support radius (mm) of the re-pin's compactly supported kernel (Wendland C2, no affine
    /// part): the re-pin corrects only within this distance of a feature point, so it cannot
    /// undo the silhouette fit elsewhere (a global φ(r) = r re-pin scaled the whole head when
    /// the brow ends sat near the outline). 0: the global kernel of step c.
    double repinRadiusMm = 25.0;
    /// Fit each view's 2-D correction warp (registration::CorrectionWarp) to the landmark
    /// residuals left after the last step.
    bool correctionWarp = true;
    /// Support radius of the correction warp in mm at the subject (converted with the view's
    /// scale): about a feature's size, so a residual at the lips does not shift the eyes.
    double warpRadiusMm = 15.0;
    /// Diagonal smoothing of the warp system (see fitCorrectionWarp).
    double warpSmoothing = 0.05;
    /// When a step folds triangles, first smooth the folded vertices other than the feature
    /// points (so the neighbours follow a pinned point) before pulling the fold back.
    bool unflipFollow = true;
    /// RBF and re-pin: an axis a feature point does not constrain (the depth of a front
    /// landmark) is interpolated from the points that do, instead of held (displacement 0).
    bool freeAxes = true;
    /// Where both views give a mid-line point's height, weight each view by (px/mm)² over its
    /// landmark count (minimising the sum of the views' squared RMS) instead of an even split.
    bool balanceViews = true;
    /// A mid-line point both views give (front 27, 30, 33, 51, 57, 62) whose two heights after
    /// registration differ by more than this (mm) takes its height from the front alone: one of
    /// the detectors is wrong there, and averaging would move the front's point by most of the
    /// difference (the profile's few points weigh more each, balanceViews). The depth still comes
    /// from the profile. The points are listed in Registration::frontHeightOnly and report.json.
    double maxHeightDisagreementMm = 6.0;
    /// Keep the mid-line targets' heights in the template's order (at least half the template
    /// spacing apart), so two views disagreeing on a height cannot fold the surface between
    /// neighbouring mid-line points of different views.
    bool midlineOrder = true;
    /// Landmark names left out of the re-pin after the contour step.
    std::vector<std::string> repinExclude;
};

struct StepMetrics {
    std::string step;  ///< "template", "global", "local", "rbf", "contour"
    double frontRmsPx = 0, profileRmsPx = 0;
    double frontIoU = 0, profileIoU = 0;
    /// The IoU above the chin line (front) and above a line a quarter of the head's height
    /// below it (profile; detail::headIoU), measured after the last step only (0 on the
    /// others); FitFailed's overlap test compares the profile's.
    double frontHeadIoU = 0, profileHeadIoU = 0;
    /// The front's overlap test (detail::frontOverlap), the last step only: IoU above the eye
    /// line; between the eye and chin lines the share of the mesh inside the silhouette and the
    /// share of the silhouette inside the detected jaw line that the mesh covers.
    double frontUpperIoU = 0, frontLowerInside = 0, frontFaceCovered = 0;
    int flippedTriangles = 0;
    double ms = 0;
    bool measured = false;  ///< false when FitParams::metrics was off for this step
};

struct FitResult {
    core::Mesh mesh;  ///< the fitted head (normals recomputed; UVs, triangles as the template)
    registration::Registration views;
    std::vector<StepMetrics> steps;
    /// Landmark RMS (px) of the final mesh looked up through each view's correction warp
    /// (views.frontWarp / profileWarp); equal to the final step's RMS when the warp is off.
    double frontWarpedRmsPx = 0, profileWarpedRmsPx = 0;
    const StepMetrics& final() const { return steps.back(); }
};

/// Runs registration then the enabled steps. Errors: registration's, "DegenerateFit" (RBF system
/// singular beyond repair), "FitFailed" (final IoU or landmark RMS beyond the bounds — the message
/// names the view and the figure).
Result<FitResult> fitHead(const registration::Observations& obs, const model::HeadTemplate& tmpl,
                          const FitParams& params = {},
                          const registration::RegistrationParams& regParams = {});

/// Landmark reprojection RMS (px) of a mesh in the front view (inner landmarks 17–67) and the
/// profile view (named points present in obs).
std::pair<double, double> landmarkRms(const core::Mesh& mesh, const model::HeadTemplate& tmpl,
                                      const registration::Registration& views,
                                      const registration::Observations& obs);
/// Silhouette IoU of the mesh rendered in `view` against `mask` (255 = inside).
double silhouetteIoU(const core::Mesh& mesh, const core::View& view, const core::Image8& mask);
/// Triangles whose normal turned by more than 90° relative to the reference mesh.
int flippedTriangles(const core::Mesh& mesh, const core::Mesh& reference);

nlohmann::json toJson(const StepMetrics& m);

/// [pipeline.fit] onto FitParams: the four step switches and the global scale bounds
/// (min_scale, max_scale). The RBF deformation always runs two stages; displacements are
/// bounded by the contour search range and the un-flip pass.
FitParams paramsFromConfig(const config::PipelineFitConfig& config);

}  // namespace headbooth::pipeline::fit
