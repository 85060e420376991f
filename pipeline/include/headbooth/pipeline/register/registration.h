#pragma once
// Image registration, Lempitsky et al. §2.1 (orthographic cameras): the front image's symmetry line
// gives the head's Y axis and X ⟂ Y; the profile image's Y direction and scale are synchronised
// with the front by least squares over mid-line points seen in both views; Z ⟂ Y in the profile.
//
// Head frame (docs/architecture.md §3): mm, +Y up, +Z out of the face, +X to the subject's left.
// The registered frame puts X = 0 on the symmetry plane, Y = 0 at the pupils and Z = 0 at the
// pronasale minus the template's pronasale depth (so the template's origin convention holds:
// z = 0 roughly at the tragi).
//
// (The folder is named after the DESIGN stage "register"; the namespace is `registration` since
// `register` is a C++ keyword.)

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "headbooth/pipeline/core/view.h"
#include "headbooth/pipeline/model/head_template.h"
#include "headbooth/pipeline/register/observations.h"
#include "headbooth/pipeline/register/rig.h"
#include "headbooth/result.h"

namespace headbooth::pipeline::registration {

/// Mid-line points seen in both views: front landmark index ↔ profile name.
struct MidlinePair {
    int front;
    const char* profile;
};
const std::vector<MidlinePair>& midlinePairs();

/// A view's 2-D correction warp (Lempitsky et al. §2.1: each view keeps its own y;
/// docs/architecture.md §3): an image-plane offset field fitted to the residuals of corresponding
/// points (observed landmark − projected fitted landmark, px), so that looking a mesh point up in a
/// photo through `apply(view.project(X))` lands on the photographed feature even where the two
/// views disagree by more than one 3-D head can reconcile. Kernel: Wendland C2 φ(r) = (1 −
/// r/R)⁴(4r/R + 1) with support R px (positive definite in 2-D), no affine part (the registration
/// owns the global transform), so the warp is 0 farther than R from every centre.
struct CorrectionWarp {
    std::vector<Eigen::Vector2d> centres;  ///< px, the projected fitted landmarks
    std::vector<Eigen::Vector2d> weights;  ///< px, one per centre
    double radiusPx = 0;
    int size() const { return static_cast<int>(centres.size()); }
    /// Offset (px) at image point `px`.
    Eigen::Vector2d offset(const Eigen::Vector2d& px) const;
    Eigen::Vector2d apply(const Eigen::Vector2d& px) const { return px + offset(px); }
    /// Largest offset at the centres (px): how much the views disagree after the fit.
    double maxOffsetPx() const;
};

/// Fits a correction warp taking `from[i]` onto `to[i]` (px). `smoothing` (≥ 0, px² per unit
/// weight, added to the kernel matrix diagonal) trades exactness for smoothness; centres closer
/// than 1 px merge (their residuals averaged). Fewer than one centre → the empty warp.
CorrectionWarp fitCorrectionWarp(const std::vector<Eigen::Vector2d>& from,
                                 const std::vector<Eigen::Vector2d>& to, double radiusPx,
                                 double smoothing = 0.0);

struct Registration {
    core::View front;
    core::View profile;
    /// Y (mm) of each mid-line pair as seen by the front and by the profile after
    /// synchronisation; their difference is the registration residual (Lempitsky et al. keep both).
    std::map<std::string, std::pair<double, double>> midlineY;
    double residualRmsMm = 0;  ///< RMS of the Y differences above
    /// Mid-line points whose heights in midlineY differ by more than
    /// fit::FitParams::maxHeightDisagreementMm, with the difference (front − profile, mm); set by
    /// fit::fitHead, which takes their height from the front alone (empty before).
    std::map<std::string, double> frontHeightOnly;
    double frontRollDeg = 0;  ///< image-plane rotation of the front symmetry line
    double profileRollDeg = 0;
    /// Per-view correction warps, fitted by fit::fitHead after the last step (empty before).
    CorrectionWarp frontWarp, profileWarp;
};

struct RegistrationParams {
    /// Refuse registrations whose mid-line Y residual exceeds this (mm).
    double maxResidualMm = 12.0;
    /// Minimum number of mid-line pairs (of midlinePairs()) the profile must provide.
    int minMidlinePairs = 4;
    /// The profile points must lie on a head of human shape: its height (vertex to menton, across
    /// the glabella → opisthocranion axis) at least this times its length (glabella to
    /// opisthocranion). Adults measure 1.1–1.35 (head height ≈ 230 mm, length ≈ 190 mm); hair at
    /// the back and a camera above or below eye level lower it, and 0.83 is the least of the real
    /// development set's profiles that found their points on the face. Points found higher on the
    /// outline (the brow taken for the nose, so the "chin" is the nose or the mouth) give less.
    double minProfileHeightToLength = 0.8;
    /// A calibrated rig (rig.h): when set, registration uses its pinhole cameras
    /// (registerViews' pinhole path) instead of the orthographic model.
    std::optional<Rig> rig;
};

/// Registers both views. Orthographic (no params.rig): as in the header comment. With a
/// calibrated rig (pinhole) the cameras are the rig's and only the head frame is placed in the rig
/// frame: Z towards the front camera along its optical axis, Y the front symmetry line's direction
/// in the front image plane (the orthographic convention: X, Y in the front image plane), X = Y ×
/// Z; the symmetry plane X = 0 through the mid-line points triangulated from both views (front
/// landmark ray ↔ profile point ray, closest approach);
/// Z = 0 the template's pronasale depth below the profile pronasale (profile ray onto the
/// symmetry plane); Y = 0 at the pupils (front ray at the template's pupil depth — front rays
/// run almost inside the symmetry plane, so front pixels are always taken at a depth). Output:
/// one pinhole View per camera, head frame → camera.
/// Errors: "MissingMidline" (too few mid-line points in the profile, or points on a head too low
/// for its length: params.minProfileHeightToLength), "RegistrationFailed"
/// (degenerate geometry or residual over the bound), "RigMismatch" (the photographs' sizes or
/// profile side differ from the rig's); messages say which points are missing or how large the
/// residual was.
Result<Registration> registerViews(const Observations& obs, const model::HeadTemplate& tmpl,
                                   const RegistrationParams& params = {});

/// Head-frame X and Y (mm) of a front-image pixel, and Y and Z of a profile-image pixel: the
/// inverse of View::project restricted to the image plane (orthographic; `z` / `x` unused), or
/// for a pinhole view the viewing ray's intersection with the plane Z = z (front) / X = x
/// (profile), head frame mm.
Eigen::Vector2d frontPixelToXY(const core::View& front, const Eigen::Vector2d& px, double z = 0);
Eigen::Vector2d profilePixelToYZ(const core::View& profile, const Eigen::Vector2d& px,
                                 double x = 0);

}  // namespace headbooth::pipeline::registration
