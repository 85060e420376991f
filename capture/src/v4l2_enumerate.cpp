#include <fcntl.h>
#include <linux/videodev2.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <filesystem>
#include <vector>

#include "headbooth/capture/v4l2_camera.h"
#include "v4l2_util.h"

namespace headbooth::capture {

namespace fs = std::filesystem;
using detail::errnoText;
using detail::fourccString;

Result<std::string> resolveV4l2Device(const V4l2Options& options) {
    const std::string& d = options.device;
    if (d.empty()) return captureError(Errc::InvalidArgument, "camera device is empty");
    if (d.front() == '/') return d;
    std::error_code ec;
    for (const std::string& dir : {options.byIdDir, options.byPathDir}) {
        fs::path p = fs::path(dir) / d;
        if (fs::exists(p, ec)) return p.string();
    }
    // A unique substring of a by-id name (e.g. "Logitech_BRIO_1234"): what operators type.
    std::vector<std::string> matches;
    if (fs::is_directory(options.byIdDir, ec))
        for (const auto& e : fs::directory_iterator(options.byIdDir, ec))
            if (e.path().filename().string().find(d) != std::string::npos &&
                e.path().filename().string().find("video-index0") != std::string::npos)
                matches.push_back(e.path().string());
    if (matches.size() == 1) return matches.front();
    if (matches.size() > 1)
        return captureError(Errc::InvalidArgument,
                            "camera device '" + d + "' matches " + std::to_string(matches.size()) +
                                " devices in " + options.byIdDir + "; give the full name");
    return captureError(Errc::NoDevice, "camera device '" + d + "' not found in " +
                                            options.byIdDir + " or " + options.byPathDir);
}

// ---- enumeration -------------------------------------------------------------------------

Result<V4l2DeviceInfo> queryV4l2Device(const std::shared_ptr<V4l2Device>& dev,
                                       const std::string& path) {
    const int raw = dev->open(path, O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (raw < 0) {
        const int err = errno;
        return captureError(errcFromErrno(err), "cannot open " + path + ": " + errnoText(err));
    }
    V4l2Fd fd(dev, raw);
    v4l2_capability cap{};
    if (dev->ioctl(fd.get(), VIDIOC_QUERYCAP, &cap) < 0)
        return captureError(Errc::Unsupported, path + " is not a V4L2 device");
    const std::uint32_t caps =
        (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    if (!(caps & V4L2_CAP_VIDEO_CAPTURE))
        return captureError(Errc::Unsupported, path + " is not a video capture node");
    V4l2DeviceInfo info;
    info.path = path;
    info.card = reinterpret_cast<const char*>(cap.card);
    info.driver = reinterpret_cast<const char*>(cap.driver);
    info.bus = reinterpret_cast<const char*>(cap.bus_info);
    for (std::uint32_t i = 0;; ++i) {
        v4l2_fmtdesc desc{};
        desc.index = i;
        desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        if (dev->ioctl(fd.get(), VIDIOC_ENUM_FMT, &desc) < 0) break;
        V4l2FormatInfo f;
        f.fourcc = fourccString(desc.pixelformat);
        f.description = reinterpret_cast<const char*>(desc.description);
        for (std::uint32_t k = 0;; ++k) {
            v4l2_frmsizeenum fs{};
            fs.index = k;
            fs.pixel_format = desc.pixelformat;
            if (dev->ioctl(fd.get(), VIDIOC_ENUM_FRAMESIZES, &fs) < 0) break;
            if (fs.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
                f.sizes.emplace_back(fs.discrete.width, fs.discrete.height);
            } else {
                f.sizes.emplace_back(fs.stepwise.min_width, fs.stepwise.min_height);
                f.sizes.emplace_back(fs.stepwise.max_width, fs.stepwise.max_height);
                break;
            }
        }
        info.formats.push_back(std::move(f));
    }
    return info;
}

std::vector<V4l2DeviceInfo> listV4l2Devices(const std::shared_ptr<V4l2Device>& dev,
                                            const std::string& devDir) {
    std::vector<V4l2DeviceInfo> out;
    std::error_code ec;
    std::vector<std::string> nodes;
    for (const auto& e : fs::directory_iterator(devDir, ec)) {
        const std::string name = e.path().filename().string();
        if (name.rfind("video", 0) == 0 && name.size() > 5 &&
            std::all_of(name.begin() + 5, name.end(), ::isdigit))
            nodes.push_back(e.path().string());
    }
    std::sort(nodes.begin(), nodes.end());
    for (const auto& node : nodes) {
        auto info = queryV4l2Device(dev, node);
        if (!info) continue;
        for (const auto& link : fs::directory_iterator(fs::path(devDir) / "v4l/by-id", ec)) {
            std::error_code ec2;
            if (fs::canonical(link.path(), ec2) == fs::path(node))
                info->links.push_back(link.path().filename().string());
        }
        out.push_back(std::move(*info));
    }
    return out;
}

}  // namespace headbooth::capture
