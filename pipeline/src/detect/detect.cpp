// The detect stage for a front + profile pair.
#include "headbooth/pipeline/detect/detect.h"

#include <future>

#include "internal.h"

namespace headbooth::pipeline::detect {

Result<DetectionResult> detect(const DetectInput& input, const DetectParams& params) {
    if (!input.front || !input.profile)
        return makeError(Errc::UniformImage, std::string(!input.front ? "front" : "profile") +
                                                 " camera: no image was given");
    DetectionResult r;
    // Check both images before the expensive work, so that a blank profile frame is reported
    // even when the front would also fail later.
    if (auto ok = internal::checkImage(*input.front, "front", params); !ok) return ok.error();
    if (auto ok = internal::checkImage(*input.profile, "profile", params); !ok) return ok.error();

    // The two views are independent until the result is assembled: the profile runs on a
    // second thread (the booth has two cores), the front on this one.
    struct ProfileOut {
        Result<Silhouette> silhouette = makeError(Errc::NoHead, "");
        Result<ProfileDetection> analysis = makeError(Errc::NoHead, "");
        std::vector<Warning> warnings;
    };
    auto profileJob = std::async(std::launch::async, [&input, &params] {
        ProfileOut out;
        SegmentHints ph{"profile", input.profilePlate, nullptr};
        out.silhouette = segmentHead(*input.profile, ph, params, out.warnings);
        if (out.silhouette)
            out.analysis = analyseProfile(*input.profile, *out.silhouette, params, out.warnings);
        return out;
    });

    auto front = detectFront(*input.front, params, r.warnings);
    Result<Silhouette> fs = makeError(Errc::NoFace, "");
    if (front) {
        r.front = std::move(*front);
        SegmentHints fh{"front", input.frontPlate, &r.front};
        fs = segmentHead(*input.front, fh, params, r.warnings);
    }
    ProfileOut prof = profileJob.get();
    // Front errors first: the operator fixes the front camera's problem first.
    if (!front) return front.error();
    if (!fs) return fs.error();
    r.frontSilhouette = std::move(*fs);
    if (!prof.silhouette) return prof.silhouette.error();
    if (!prof.analysis) return prof.analysis.error();
    r.profileSilhouette = std::move(*prof.silhouette);
    r.profile = std::move(*prof.analysis);
    r.warnings.insert(r.warnings.end(), prof.warnings.begin(), prof.warnings.end());
    return r;
}

}  // namespace headbooth::pipeline::detect
