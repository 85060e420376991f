#pragma once
// Errors of the capture layer. They are headbooth::Errc codes like every other layer's
// (headbooth/errc.h); the ones capture returns:
//   NoDevice      device node / camera / GPIO chip absent
//   Busy          device exists but another process holds it
//   Timeout       no frame (or no event) within the wait
//   Disconnected  device vanished while in use (ENODEV); the backend keeps reopening
//   BadFrame      frame arrived but is unusable (corrupt MJPEG, short buffer)
//   Unsupported   format, size or control the device does not offer
//   NoFlash       rig: a camera's frames show no flash after the retry
//   BadInput      bad option or input (names the option)
//   IoError       anything else the kernel or a library reported

#include "headbooth/result.h"

namespace headbooth::capture {

/// Maps an errno from open()/ioctl() onto the code an operator understands.
Errc errcFromErrno(int err);

}  // namespace headbooth::capture
