#include <linux/videodev2.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <vector>

#include "headbooth/capture/v4l2_camera.h"
#include "v4l2_util.h"

namespace headbooth::capture {

using detail::errnoText;

namespace {

struct CtrlName {
    std::uint32_t id;
    const char* name;
};
const char* ctrlName(std::uint32_t id) {
    static const CtrlName names[] = {
        {V4L2_CID_EXPOSURE_AUTO, "exposure_auto"},
        {V4L2_CID_EXPOSURE_ABSOLUTE, "exposure_absolute"},
        {V4L2_CID_GAIN, "gain"},
        {V4L2_CID_AUTO_WHITE_BALANCE, "white_balance_automatic"},
        {V4L2_CID_WHITE_BALANCE_TEMPERATURE, "white_balance_temperature"},
        {V4L2_CID_RED_BALANCE, "red_balance"},
        {V4L2_CID_BLUE_BALANCE, "blue_balance"},
    };
    for (const auto& n : names)
        if (n.id == id) return n.name;
    return "control";
}

}  // namespace

Result<void> V4l2Camera::applyControls(const Controls& c) {
    if (!fd_.valid()) return {};
    struct Set {
        std::uint32_t id;
        std::int32_t value;
    };
    std::vector<Set> sets;
    // Order matters: auto modes off before manual values (UVC rejects them otherwise).
    if (c.autoExposure)
        sets.push_back({V4L2_CID_EXPOSURE_AUTO,
                        *c.autoExposure ? V4L2_EXPOSURE_APERTURE_PRIORITY : V4L2_EXPOSURE_MANUAL});
    if (c.exposureUs)
        sets.push_back({V4L2_CID_EXPOSURE_ABSOLUTE,
                        static_cast<std::int32_t>(std::max<std::int64_t>(1, *c.exposureUs / 100))});
    if (c.analogueGain)
        sets.push_back({V4L2_CID_GAIN, static_cast<std::int32_t>(std::lround(*c.analogueGain))});
    if (c.autoWhiteBalance)
        sets.push_back({V4L2_CID_AUTO_WHITE_BALANCE, *c.autoWhiteBalance ? 1 : 0});
    if (c.colourTemperatureK)
        sets.push_back({V4L2_CID_WHITE_BALANCE_TEMPERATURE, *c.colourTemperatureK});
    if (c.redGain)
        sets.push_back({V4L2_CID_RED_BALANCE, static_cast<std::int32_t>(std::lround(*c.redGain))});
    if (c.blueGain)
        sets.push_back(
            {V4L2_CID_BLUE_BALANCE, static_cast<std::int32_t>(std::lround(*c.blueGain))});
    if (sets.empty()) return {};

    std::vector<v4l2_ext_control> ext(sets.size());
    for (std::size_t i = 0; i < sets.size(); ++i) {
        ext[i] = v4l2_ext_control{};
        ext[i].id = sets[i].id;
        ext[i].value = sets[i].value;
    }
    v4l2_ext_controls ctrls{};
    ctrls.which = V4L2_CTRL_WHICH_CUR_VAL;
    ctrls.count = static_cast<std::uint32_t>(ext.size());
    ctrls.controls = ext.data();
    std::string failed;
    if (dev_->ioctl(fd_.get(), VIDIOC_S_EXT_CTRLS, &ctrls) < 0) {
        // Fall back to one VIDIOC_S_CTRL per control so one unsupported control does not block
        // the others.
        for (const Set& s : sets) {
            v4l2_control ctl{s.id, s.value};
            int rc = dev_->ioctl(fd_.get(), VIDIOC_S_CTRL, &ctl);
            if (rc < 0 && s.id == V4L2_CID_EXPOSURE_AUTO && s.value != V4L2_EXPOSURE_MANUAL) {
                ctl.value = V4L2_EXPOSURE_AUTO;  // some sensors only know full auto
                rc = dev_->ioctl(fd_.get(), VIDIOC_S_CTRL, &ctl);
            }
            if (rc < 0)
                failed += std::string(failed.empty() ? "" : ", ") + ctrlName(s.id) + " (" +
                          errnoText(errno) + ")";
        }
    }
    // With auto exposure off the exposure is known: read it back for frame timestamps.
    if (c.autoExposure && !*c.autoExposure) {
        v4l2_control ctl{V4L2_CID_EXPOSURE_ABSOLUTE, 0};
        if (dev_->ioctl(fd_.get(), VIDIOC_G_CTRL, &ctl) == 0) exposureUs_ = ctl.value * 100LL;
    } else if (c.autoExposure && *c.autoExposure) {
        exposureUs_ = 0;
    }
    if (c.exposureUs) exposureUs_ = std::max<std::int64_t>(1, *c.exposureUs / 100) * 100;
    if (!failed.empty())
        return captureError(Errc::Unsupported, info_.device + " rejects control(s): " + failed);
    return {};
}

Result<void> V4l2Camera::setControls(const Controls& c) {
    controls_.mergeFrom(c);
    // Re-locking after auto: drop a stale manual exposure so the device keeps its own value.
    if (c.autoExposure && *c.autoExposure) controls_.exposureUs.reset();
    auto r = applyControls(c);
    if (exposureUs_ > 0 && controls_.autoExposure && !*controls_.autoExposure)
        controls_.exposureUs = exposureUs_;
    return r;
}

Controls V4l2Camera::controls() const {
    return controls_;
}

CameraInfo V4l2Camera::info() const {
    return info_;
}

}  // namespace headbooth::capture
