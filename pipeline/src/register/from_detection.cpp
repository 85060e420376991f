#include "headbooth/pipeline/register/from_detection.h"

#include <string>

namespace headbooth::pipeline::registration {

Result<Observations> observationsFrom(const detect::DetectionResult& det,
                                      std::optional<double> frontPxPerMm,
                                      std::optional<double> profilePxPerMm) {
    Observations o;
    if (det.frontSilhouette.mask.empty())
        return makeError(Errc::WeakDetection, "front camera: no head silhouette was detected");
    if (det.profileSilhouette.mask.empty())
        return makeError(Errc::WeakDetection, "profile camera: no head silhouette was detected");
    std::string missing;
    for (int i = 0; i < 68; ++i) {
        const detect::Landmark& l = det.front.landmarks[i];
        if (!l.found()) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
        o.front[i] = l.position;
    }
    if (!missing.empty())
        return makeError(Errc::WeakDetection, "front camera: the " + det.front.detector +
                                                  " detector did not find landmarks " + missing +
                                                  " (the fit needs all 68)");
    for (const auto& [name, l] : det.profile.landmarks)
        if (l.found()) o.profile[name] = l.position;
    o.frontMask = det.frontSilhouette.mask;
    o.profileMask = det.profileSilhouette.mask;
    o.frontWidth = o.frontMask.width;
    o.frontHeight = o.frontMask.height;
    o.profileWidth = o.profileMask.width;
    o.profileHeight = o.profileMask.height;
    o.side = det.profile.side;
    o.frontPxPerMm = frontPxPerMm;
    o.profilePxPerMm = profilePxPerMm;
    return o;
}

}  // namespace headbooth::pipeline::registration
