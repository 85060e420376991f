#pragma once
// libcamera backend (Raspberry Pi CSI cameras, anything with a libcamera pipeline handler).
// Written against Debian 12's libcamera 0.0.3. Built when HEADBOOTH_WITH_LIBCAMERA is ON and
// libcamera-dev is found; otherwise libcameraAvailable() is false and the calls below return
// Unsupported.

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "headbooth/capture/camera.h"

namespace headbooth::capture {

struct LibcameraOptions {
    std::string camera = "0";  ///< libcamera camera id, or its index in the manager's list
    int width = 1600;
    int height = 1200;
    std::string format = "bgr";  ///< "bgr" (libcamera RGB888: B,G,R bytes) or "yuyv"
    int buffers = 4;
    /// No completed request within this time: the camera is stopped and restarted (rpicam-apps).
    std::chrono::milliseconds requestTimeout{2000};
};

struct LibcameraCameraInfo {
    std::string id;
    std::string model;
    std::string location;  ///< front / back / external, when the pipeline reports it
    /// StillCapture formats: pixel format name and sizes on offer.
    std::vector<std::pair<std::string, std::vector<std::pair<int, int>>>> formats;
};

/// True when this build has the libcamera backend.
bool libcameraAvailable();
/// Starts the (process-wide) camera manager and lists its cameras; an empty list when there are
/// none. Unsupported when built without libcamera.
Result<std::vector<LibcameraCameraInfo>> listLibcameraCameras();
/// A libcamera camera; Unsupported when built without libcamera.
Result<std::unique_ptr<Camera>> makeLibcameraCamera(LibcameraOptions options);

}  // namespace headbooth::capture
