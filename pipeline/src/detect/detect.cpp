// The detect stage for a front + profile pair.
#include "headbooth/pipeline/detect/detect.h"

#include <future>

#include "internal.h"

namespace headbooth::pipeline::detect {

Result<DetectionResult> detect(const DetectInput& input, const DetectParams& params,
                               DetectionResult* partial) {
    if (!input.front || !input.profile)
        return makeError(Errc::UniformImage, std::string(!input.front ? "front" : "profile") +
                                                 " camera: no image was given");
    DetectionResult r;
    // A failure hands over what was found so far (for the overlays).
    auto failed = [&](const Error& e) -> Result<DetectionResult> {
        if (partial) *partial = std::move(r);
        return e;
    };
    // Check both images before the expensive work, so that a blank profile frame is reported
    // even when the front would also fail later.
    if (auto ok = internal::checkImage(*input.front, "front", params); !ok)
        return failed(ok.error());
    if (auto ok = internal::checkImage(*input.profile, "profile", params); !ok)
        return failed(ok.error());

    // The two views are independent until the result is assembled: the profile runs on a
    // second thread (the booth has two cores), the front on this one.
    struct ProfileOut {
        Result<Silhouette> silhouette = makeError(Errc::NoHead, "");
        Result<ProfileDetection> analysis = makeError(Errc::NoHead, "");
        Silhouette rejected;  // FaceCut: the silhouette that touches the border
        std::vector<Warning> warnings;
    };
    auto profileJob = std::async(std::launch::async, [&input, &params] {
        ProfileOut out;
        SegmentHints ph{"profile", input.profilePlate, nullptr};
        ph.rejected = &out.rejected;
        out.silhouette = segmentHead(*input.profile, ph, params, out.warnings);
        if (out.silhouette)
            out.analysis = analyseProfile(*input.profile, *out.silhouette, params, out.warnings);
        return out;
    });

    auto front = detectFront(*input.front, params, r.warnings);
    Result<Silhouette> fs = makeError(Errc::NoFace, "");
    Silhouette frontRejected;
    if (front) {
        r.front = std::move(*front);
        SegmentHints fh{"front", input.frontPlate, &r.front};
        fh.rejected = &frontRejected;
        fs = segmentHead(*input.front, fh, params, r.warnings);
    }
    ProfileOut prof = profileJob.get();
    r.frontSilhouette = fs ? std::move(*fs) : std::move(frontRejected);
    r.profileSilhouette = prof.silhouette ? std::move(*prof.silhouette) : std::move(prof.rejected);
    if (prof.analysis) r.profile = std::move(*prof.analysis);
    r.warnings.insert(r.warnings.end(), prof.warnings.begin(), prof.warnings.end());
    // Front errors first: the operator fixes the front camera's problem first.
    if (!front) return failed(front.error());
    if (!fs) return failed(fs.error());
    if (!prof.silhouette) return failed(prof.silhouette.error());
    if (!prof.analysis) return failed(prof.analysis.error());
    return r;
}

}  // namespace headbooth::pipeline::detect
