#pragma once
// Image registration, seed 1 §2.1 (orthographic cameras): the front image's symmetry line gives
// the head's Y axis and X ⟂ Y; the profile image's Y direction and scale are synchronised with the
// front by least squares over mid-line points seen in both views; Z ⟂ Y in the profile.
//
// Head frame (DESIGN.md §3): mm, +Y up, +Z out of the face, +X to the subject's left. The
// registered frame puts X = 0 on the symmetry plane, Y = 0 at the pupils and Z = 0 at the
// pronasale minus the template's pronasale depth (so the template's origin convention holds:
// z = 0 roughly at the tragi).
//
// (The folder is named after the DESIGN stage "register"; the namespace is `registration` since
// `register` is a C++ keyword.)

#include <map>
#include <string>
#include <vector>

#include "headbooth/pipeline/core/view.h"
#include "headbooth/pipeline/model/head_template.h"
#include "headbooth/pipeline/register/observations.h"
#include "headbooth/result.h"

namespace headbooth::pipeline::registration {

/// Mid-line points seen in both views: front landmark index ↔ profile name.
struct MidlinePair {
    int front;
    const char* profile;
};
const std::vector<MidlinePair>& midlinePairs();

struct Registration {
    core::View front;
    core::View profile;
    /// Y (mm) of each mid-line pair as seen by the front and by the profile after
    /// synchronisation; their difference is the registration residual (seed 1 keeps both).
    std::map<std::string, std::pair<double, double>> midlineY;
    double residualRmsMm = 0;  ///< RMS of the Y differences above
    double frontRollDeg = 0;   ///< image-plane rotation of the front symmetry line
    double profileRollDeg = 0;
};

struct RegistrationParams {
    /// Refuse registrations whose mid-line Y residual exceeds this (mm).
    double maxResidualMm = 12.0;
    /// Minimum number of mid-line pairs (of midlinePairs()) the profile must provide.
    int minMidlinePairs = 4;
};

/// Registers both views (orthographic). Errors: "MissingMidline" (too few mid-line points in the
/// profile), "RegistrationFailed" (degenerate geometry or residual over the bound); messages say
/// which points are missing or how large the residual was.
Result<Registration> registerViews(const Observations& obs, const model::HeadTemplate& tmpl,
                                   const RegistrationParams& params = {});

/// Head-frame X and Y (mm) of a front-image pixel, and Y and Z of a profile-image pixel, under
/// an orthographic view (inverse of View::project restricted to the image plane).
Eigen::Vector2d frontPixelToXY(const core::View& front, const Eigen::Vector2d& px);
Eigen::Vector2d profilePixelToYZ(const core::View& profile, const Eigen::Vector2d& px);

}  // namespace headbooth::pipeline::registration
