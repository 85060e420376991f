#include "headbooth/capture/camera_factory.h"

namespace headbooth::capture {

Result<std::unique_ptr<Camera>> makeCamera(const CameraOptions& options,
                                           std::shared_ptr<FlashTimeline> timeline) {
    if (options.backend == "v4l2")
        return std::unique_ptr<Camera>(std::make_unique<V4l2Camera>(options.v4l2));
    if (options.backend == "libcamera") return makeLibcameraCamera(options.libcamera);
    if (options.backend == "fixture") {
        return std::unique_ptr<Camera>(
            std::make_unique<FixtureCamera>(options.fixture, std::move(timeline)));
    }
    return captureError(Errc::InvalidArgument, "camera backend '" + options.backend +
                                                   "' unknown for camera '" + options.role +
                                                   "' (v4l2, libcamera or fixture)");
}

}  // namespace headbooth::capture
