#pragma once
// Typed errors of the capture layer. They travel inside headbooth::Error (code = the name
// below) so every caller can switch on them without string compares of messages.

#include <string>
#include <string_view>

#include "headbooth/result.h"

namespace headbooth::capture {

enum class Errc {
    NoDevice,         ///< device node / camera / GPIO chip absent
    Busy,             ///< device exists but another process holds it
    Timeout,          ///< no frame (or no event) within the wait
    Disconnected,     ///< device vanished while in use (ENODEV); the backend keeps reopening
    BadFrame,         ///< frame arrived but is unusable (corrupt MJPEG, short buffer)
    Unsupported,      ///< format, size or control the device does not offer
    NoFlash,          ///< rig: a camera's frames show no flash after the retry
    InvalidArgument,  ///< bad option or input (names the option)
    IoError,          ///< anything else the kernel or a library reported
};

constexpr std::string_view errcName(Errc e) {
    switch (e) {
        case Errc::NoDevice:
            return "NoDevice";
        case Errc::Busy:
            return "Busy";
        case Errc::Timeout:
            return "Timeout";
        case Errc::Disconnected:
            return "Disconnected";
        case Errc::BadFrame:
            return "BadFrame";
        case Errc::Unsupported:
            return "Unsupported";
        case Errc::NoFlash:
            return "NoFlash";
        case Errc::InvalidArgument:
            return "InvalidArgument";
        case Errc::IoError:
            return "IoError";
    }
    return "IoError";
}

inline Error captureError(Errc e, std::string message) {
    return makeError(std::string(errcName(e)), std::move(message));
}

/// True when `error` carries the typed code `e`.
inline bool is(const Error& error, Errc e) {
    return error.code == errcName(e);
}

/// Maps an errno from open()/ioctl() onto the typed code an operator understands.
Errc errcFromErrno(int err);

}  // namespace headbooth::capture
