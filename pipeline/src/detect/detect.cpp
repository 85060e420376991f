// The detect stage for a front + profile pair.
#include "headbooth/pipeline/detect/detect.h"

#include "internal.h"

namespace headbooth::pipeline::detect {

Result<DetectionResult> detect(const DetectInput& input, const DetectParams& params) {
    if (!input.front || !input.profile)
        return makeError("UniformImage", std::string(!input.front ? "front" : "profile") +
                                             " camera: no image was given");
    DetectionResult r;
    // Check both images before the expensive work, so that a blank profile frame is reported
    // even when the front would also fail later.
    if (auto ok = internal::checkImage(*input.front, "front", params); !ok) return ok.error();
    if (auto ok = internal::checkImage(*input.profile, "profile", params); !ok) return ok.error();

    auto front = detectFront(*input.front, params, r.warnings);
    if (!front) return front.error();
    r.front = std::move(*front);

    SegmentHints fh{"front", input.frontPlate, &r.front};
    auto fs = segmentHead(*input.front, fh, params, r.warnings);
    if (!fs) return fs.error();
    r.frontSilhouette = std::move(*fs);

    SegmentHints ph{"profile", input.profilePlate, nullptr};
    auto ps = segmentHead(*input.profile, ph, params, r.warnings);
    if (!ps) return ps.error();
    r.profileSilhouette = std::move(*ps);

    auto prof = analyseProfile(*input.profile, r.profileSilhouette, params, r.warnings);
    if (!prof) return prof.error();
    r.profile = std::move(*prof);
    return r;
}

}  // namespace headbooth::pipeline::detect
