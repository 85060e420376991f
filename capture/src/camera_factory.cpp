#include "headbooth/capture/camera_factory.h"

namespace headbooth::capture {

namespace {
Result<std::unique_ptr<Camera>> build(const CameraOptions& options,
                                      std::shared_ptr<FlashTimeline> timeline) {
    if (options.backend == "v4l2")
        return std::unique_ptr<Camera>(std::make_unique<V4l2Camera>(options.v4l2));
    if (options.backend == "libcamera") return makeLibcameraCamera(options.libcamera);
    if (options.backend == "fixture") {
        return std::unique_ptr<Camera>(
            std::make_unique<FixtureCamera>(options.fixture, std::move(timeline)));
    }
    return makeError(Errc::BadInput, "camera backend '" + options.backend +
                                         "' unknown for camera '" + options.role +
                                         "' (v4l2, libcamera or fixture)");
}

}  // namespace

Result<std::unique_ptr<Camera>> makeCamera(const CameraOptions& options,
                                           std::shared_ptr<FlashTimeline> timeline) {
    auto cam = build(options, std::move(timeline));
    if (!cam) return cam;
    // Not open yet: backends keep the values and apply them when the device opens.
    if (auto r = (*cam)->setControls(options.controls); !r)
        return Error{r.error().code, "camera '" + options.role + "': " + r.error().message};
    return cam;
}

}  // namespace headbooth::capture
