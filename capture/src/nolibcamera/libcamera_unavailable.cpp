// Built only without the libcamera backend (HEADBOOTH_WITH_LIBCAMERA=OFF or libcamera-dev absent).
#include "headbooth/capture/libcamera_camera.h"

namespace headbooth::capture {

bool libcameraAvailable() {
    return false;
}

Result<std::vector<LibcameraCameraInfo>> listLibcameraCameras() {
    return makeError(Errc::Unsupported, "this headbooth was built without libcamera");
}

Result<std::unique_ptr<Camera>> makeLibcameraCamera(LibcameraOptions) {
    return makeError(Errc::Unsupported,
                     "this headbooth was built without libcamera "
                     "(install libcamera-dev and rebuild)");
}

}  // namespace headbooth::capture
