// KMS surface: the booth screen without X or Wayland. DRM/KMS picks a connector and mode and
// scans out GBM buffer objects that EGL renders into; each present() swaps, page-flips on vsync
// and waits for the flip event (with a timeout). On destruction the CRTC configuration found at
// start is restored, so the console (or whatever ran before) comes back.
//
// Ownership: every kernel or driver handle has one RAII owner (UniqueFd, GbmDevicePtr,
// GbmSurfacePtr, DRM framebuffers tied to their buffer object's lifetime, EGL owners from
// egl_util.h); members are declared so that reverse destruction order is the safe teardown order.
#ifdef HEADBOOTH_WITH_KMS

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <gbm.h>
#include <xf86drm.h>
#include <xf86drmMode.h>

#include <GLES3/gl3.h>

#include "egl_util.h"
#include "headbooth/unique_fd.h"
#include "surface_impl.h"

namespace headbooth::display::detail {
namespace {

struct ResourcesDeleter {
    void operator()(drmModeRes* r) const { drmModeFreeResources(r); }
};
struct ConnectorDeleter {
    void operator()(drmModeConnector* c) const { drmModeFreeConnector(c); }
};
struct EncoderDeleter {
    void operator()(drmModeEncoder* e) const { drmModeFreeEncoder(e); }
};
struct CrtcDeleter {
    void operator()(drmModeCrtc* c) const { drmModeFreeCrtc(c); }
};
struct GbmDeviceDeleter {
    void operator()(gbm_device* d) const { gbm_device_destroy(d); }
};
struct GbmSurfaceDeleter {
    void operator()(gbm_surface* s) const { gbm_surface_destroy(s); }
};
using ResourcesPtr = std::unique_ptr<drmModeRes, ResourcesDeleter>;
using ConnectorPtr = std::unique_ptr<drmModeConnector, ConnectorDeleter>;
using EncoderPtr = std::unique_ptr<drmModeEncoder, EncoderDeleter>;
using CrtcPtr = std::unique_ptr<drmModeCrtc, CrtcDeleter>;
using GbmDevicePtr = std::unique_ptr<gbm_device, GbmDeviceDeleter>;
using GbmSurfacePtr = std::unique_ptr<gbm_surface, GbmSurfaceDeleter>;

std::string connectorName(const drmModeConnector* c) {
    const char* type = drmModeGetConnectorTypeName(c->connector_type);
    return std::string(type ? type : "Unknown") + "-" + std::to_string(c->connector_type_id);
}

std::string modeName(const drmModeModeInfo& m) {
    return std::to_string(m.hdisplay) + "x" + std::to_string(m.vdisplay) + "@" +
           std::to_string(m.vrefresh);
}

/// DRM framebuffer for a GBM buffer object, created once per bo and removed with it.
struct BoFramebuffer {
    int fd;
    std::uint32_t id;
};
void destroyBoFramebuffer(gbm_bo*, void* data) {
    auto* fb = static_cast<BoFramebuffer*>(data);
    if (fb->id) drmModeRmFB(fb->fd, fb->id);
    delete fb;
}

Result<std::uint32_t> framebufferFor(int fd, gbm_bo* bo) {
    if (auto* fb = static_cast<BoFramebuffer*>(gbm_bo_get_user_data(bo))) return fb->id;
    std::uint32_t handles[4] = {gbm_bo_get_handle(bo).u32, 0, 0, 0};
    std::uint32_t strides[4] = {gbm_bo_get_stride(bo), 0, 0, 0};
    std::uint32_t offsets[4] = {0, 0, 0, 0};
    std::uint32_t id = 0;
    if (drmModeAddFB2(fd, gbm_bo_get_width(bo), gbm_bo_get_height(bo), gbm_bo_get_format(bo),
                      handles, strides, offsets, &id, 0) != 0)
        return makeError(Errc::DrmError,
                         std::string("drmModeAddFB2 failed: ") + std::strerror(errno));
    gbm_bo_set_user_data(bo, new BoFramebuffer{fd, id}, destroyBoFramebuffer);
    return id;
}

struct Output {
    std::string device;
    UniqueFd fd;
    std::uint32_t connectorId = 0;
    std::string connector;
    std::uint32_t crtcId = 0;
    drmModeModeInfo mode{};
};

Result<drmModeModeInfo> pickMode(const drmModeConnector* c, const std::string& want) {
    if (c->count_modes == 0)
        return makeError(Errc::NoMode, "connector " + connectorName(c) + " reports no modes");
    if (want.empty()) {
        for (int i = 0; i < c->count_modes; ++i)
            if (c->modes[i].type & DRM_MODE_TYPE_PREFERRED) return c->modes[i];
        return c->modes[0];
    }
    int w = 0, h = 0, hz = 0;
    if (std::sscanf(want.c_str(), "%dx%d@%d", &w, &h, &hz) < 2)
        return makeError(Errc::NoMode, "display mode '" + want + "' is not WIDTHxHEIGHT[@HZ]");
    std::string available;
    for (int i = 0; i < c->count_modes; ++i) {
        const auto& m = c->modes[i];
        if (m.hdisplay == w && m.vdisplay == h && (hz == 0 || int(m.vrefresh) == hz)) return m;
        available += (available.empty() ? "" : ", ") + modeName(m);
    }
    return makeError(Errc::NoMode, "connector " + connectorName(c) + " has no mode " + want +
                                       " (available: " + available + ")");
}

std::optional<std::uint32_t> pickCrtc(int fd, const drmModeRes* res, const drmModeConnector* c) {
    if (c->encoder_id) {
        EncoderPtr enc(drmModeGetEncoder(fd, c->encoder_id));
        if (enc && enc->crtc_id) return enc->crtc_id;
    }
    for (int e = 0; e < c->count_encoders; ++e) {
        EncoderPtr enc(drmModeGetEncoder(fd, c->encoders[e]));
        if (!enc) continue;
        for (int i = 0; i < res->count_crtcs; ++i)
            if (enc->possible_crtcs & (1u << i)) return res->crtcs[i];
    }
    return std::nullopt;
}

/// Finds device + connected connector + mode + CRTC. Distinguishes "no device" from "no
/// connected display", which need different operator actions.
Result<Output> findOutput(const SurfaceOptions& options) {
    std::vector<std::string> devices;
    if (!options.drmDevice.empty()) {
        devices.push_back(options.drmDevice);
    } else {
        std::error_code ec;
        for (const auto& e : std::filesystem::directory_iterator("/dev/dri", ec))
            if (e.path().filename().string().rfind("card", 0) == 0)
                devices.push_back(e.path().string());
        std::sort(devices.begin(), devices.end());
    }
    if (devices.empty())
        return makeError(Errc::NoDevice,
                         "no DRM device: /dev/dri/card* does not exist (no GPU/display driver "
                         "loaded, or the device is not passed into this container); use the "
                         "'headless' display surface without a screen");
    std::string tried;
    bool anyOpened = false;
    for (const auto& dev : devices) {
        UniqueFd fd(::open(dev.c_str(), O_RDWR | O_CLOEXEC));
        if (fd.get() < 0) {
            tried += "; " + dev + ": " + std::strerror(errno);
            continue;
        }
        ResourcesPtr res(drmModeGetResources(fd.get()));
        if (!res) {
            tried += "; " + dev + ": not a KMS device";
            continue;
        }
        anyOpened = true;
        for (int i = 0; i < res->count_connectors; ++i) {
            ConnectorPtr c(drmModeGetConnector(fd.get(), res->connectors[i]));
            if (!c) continue;
            const std::string name = connectorName(c.get());
            if (!options.connector.empty() && name != options.connector) continue;
            if (c->connection != DRM_MODE_CONNECTED) {
                tried += "; " + dev + " " + name + ": not connected";
                continue;
            }
            auto mode = pickMode(c.get(), options.mode);
            if (!mode) return mode.error();
            auto crtc = pickCrtc(fd.get(), res.get(), c.get());
            if (!crtc) {
                tried += "; " + dev + " " + name + ": no free CRTC";
                continue;
            }
            Output out;
            out.device = dev;
            out.fd = std::move(fd);
            out.connectorId = c->connector_id;
            out.connector = name;
            out.crtcId = *crtc;
            out.mode = *mode;
            return out;
        }
    }
    if (!anyOpened) return makeError(Errc::NoDevice, "no usable DRM device" + tried);
    return makeError(Errc::NoDisplay,
                     std::string("no connected display") +
                         (options.connector.empty() ? "" : " on connector " + options.connector) +
                         " (check the screen's cable and power)" + tried);
}

class KmsSurface final : public Surface {
  public:
    explicit KmsSurface(Output out) : out_(std::move(out)) {}

    ~KmsSurface() override {
        if (saved_) {
            std::uint32_t conn = out_.connectorId;
            drmModeSetCrtc(out_.fd.get(), saved_->crtc_id, saved_->buffer_id, saved_->x, saved_->y,
                           &conn, 1, &saved_->mode);
        }
        if (gbmSurface_) {
            if (current_) gbm_surface_release_buffer(gbmSurface_.get(), current_);
            if (pending_) gbm_surface_release_buffer(gbmSurface_.get(), pending_);
        }
        // Remaining members go in reverse declaration order: EGL context, EGL surface, EGL
        // display, GBM surface (its bos remove their DRM framebuffers), GBM device, fd.
    }

    Result<void> init() {
        const int fd = out_.fd.get();
        saved_.reset(drmModeGetCrtc(fd, out_.crtcId));
        gbmDevice_.reset(gbm_create_device(fd));
        if (!gbmDevice_)
            return makeError(Errc::DrmError, "gbm_create_device(" + out_.device + ") failed");
        const auto w = out_.mode.hdisplay, h = out_.mode.vdisplay;
        gbmSurface_.reset(gbm_surface_create(gbmDevice_.get(), w, h, GBM_FORMAT_XRGB8888,
                                             GBM_BO_USE_SCANOUT | GBM_BO_USE_RENDERING));
        if (!gbmSurface_)
            return makeError(Errc::DrmError,
                             "gbm_surface_create(" + modeName(out_.mode) + ") failed");
        auto d = openPlatformDisplay(EGL_PLATFORM_GBM_KHR, gbmDevice_.get(), "gbm");
        if (!d) return d.error();
        eglDisplay_ = std::move(*d);
        // The config's native visual must match the GBM surface format.
        EGLint count = 0;
        const EGLint attribs[] = {EGL_SURFACE_TYPE,
                                  EGL_WINDOW_BIT,
                                  EGL_RENDERABLE_TYPE,
                                  EGL_OPENGL_ES3_BIT,
                                  EGL_RED_SIZE,
                                  8,
                                  EGL_GREEN_SIZE,
                                  8,
                                  EGL_BLUE_SIZE,
                                  8,
                                  EGL_NONE};
        eglChooseConfig(eglDisplay_.get(), attribs, nullptr, 0, &count);
        std::vector<EGLConfig> configs(static_cast<std::size_t>(std::max(count, 0)));
        eglChooseConfig(eglDisplay_.get(), attribs, configs.data(), count, &count);
        EGLConfig config = nullptr;
        for (EGLConfig c : configs) {
            EGLint id = 0;
            if (eglGetConfigAttrib(eglDisplay_.get(), c, EGL_NATIVE_VISUAL_ID, &id) &&
                id == GBM_FORMAT_XRGB8888) {
                config = c;
                break;
            }
        }
        if (!config) return makeError(Errc::EglError, "no EGL config matches GBM_FORMAT_XRGB8888");
        EGLSurface s = eglCreateWindowSurface(
            eglDisplay_.get(), config, reinterpret_cast<EGLNativeWindowType>(gbmSurface_.get()),
            nullptr);
        if (s == EGL_NO_SURFACE) return eglFailure("eglCreateWindowSurface(gbm)");
        eglSurface_ = EglSurface(eglDisplay_.get(), s);
        auto ctx = createGles3Context(eglDisplay_.get(), config);
        if (!ctx) return ctx.error();
        eglContext_ = std::move(*ctx);
        if (!eglMakeCurrent(eglDisplay_.get(), s, s, eglContext_.get()))
            return eglFailure("eglMakeCurrent(kms)");
        eglSwapInterval(eglDisplay_.get(), 1);
        return {};
    }

    const char* name() const override { return "kms"; }
    int width() const override { return out_.mode.hdisplay; }
    int height() const override { return out_.mode.vdisplay; }
    std::uint32_t framebuffer() const override { return 0; }
    bool vsync() const override { return true; }

    Result<void> present() override {
        if (!eglSwapBuffers(eglDisplay_.get(), eglSurface_.get()))
            return eglFailure("eglSwapBuffers(kms)");
        gbm_bo* bo = gbm_surface_lock_front_buffer(gbmSurface_.get());
        if (!bo) return makeError(Errc::DrmError, "gbm_surface_lock_front_buffer failed");
        auto fb = framebufferFor(out_.fd.get(), bo);
        if (!fb) {
            gbm_surface_release_buffer(gbmSurface_.get(), bo);
            return fb.error();
        }
        const int fd = out_.fd.get();
        if (!modeSet_) {
            std::uint32_t conn = out_.connectorId;
            if (drmModeSetCrtc(fd, out_.crtcId, *fb, 0, 0, &conn, 1, &out_.mode) != 0) {
                const int err = errno;
                gbm_surface_release_buffer(gbmSurface_.get(), bo);
                return makeError(Errc::DrmError,
                                 "drmModeSetCrtc(" + out_.connector + ", " + modeName(out_.mode) +
                                     ") failed: " + std::strerror(err) +
                                     (err == EACCES || err == EPERM
                                          ? " (another process is DRM master: stop the desktop "
                                            "or run headboothd on a free VT)"
                                          : ""));
            }
            modeSet_ = true;
            current_ = bo;
            return {};
        }
        pending_ = bo;
        flipDone_ = false;
        if (drmModePageFlip(fd, out_.crtcId, *fb, DRM_MODE_PAGE_FLIP_EVENT, this) != 0) {
            const int err = errno;
            gbm_surface_release_buffer(gbmSurface_.get(), pending_);
            pending_ = nullptr;
            return makeError(Errc::DrmError,
                             std::string("drmModePageFlip failed: ") + std::strerror(err));
        }
        drmEventContext ev{};
        ev.version = 2;
        ev.page_flip_handler = [](int, unsigned, unsigned, unsigned, void* self) {
            static_cast<KmsSurface*>(self)->flipDone_ = true;
        };
        while (!flipDone_) {
            pollfd p{fd, POLLIN, 0};
            const int r = ::poll(&p, 1, 1000);  // a flip takes one refresh; 1 s means trouble
            if (r == 0)
                return makeError(Errc::Timeout,
                                 "page flip on " + out_.connector + " did not complete within 1 s");
            if (r < 0) {
                if (errno == EINTR) continue;
                return makeError(Errc::DrmError, std::string("poll(drm): ") + std::strerror(errno));
            }
            drmHandleEvent(fd, &ev);
        }
        gbm_surface_release_buffer(gbmSurface_.get(), current_);
        current_ = pending_;
        pending_ = nullptr;
        return {};
    }

  private:
    Output out_;  // owns the DRM fd: declared first, destroyed last
    CrtcPtr saved_;
    GbmDevicePtr gbmDevice_;
    GbmSurfacePtr gbmSurface_;
    EglDisplay eglDisplay_;
    EglSurface eglSurface_;
    EglContext eglContext_;
    gbm_bo* current_ = nullptr;  ///< on screen; borrowed from gbmSurface_
    gbm_bo* pending_ = nullptr;  ///< flip requested
    bool modeSet_ = false;
    bool flipDone_ = false;
};

}  // namespace

Result<std::unique_ptr<Surface>> createKmsSurface(const SurfaceOptions& options) {
    auto out = findOutput(options);
    if (!out) return out.error();
    auto surface = std::make_unique<KmsSurface>(std::move(*out));
    if (auto r = surface->init(); !r) return r.error();
    return std::unique_ptr<Surface>(std::move(surface));
}

}  // namespace headbooth::display::detail

#endif  // HEADBOOTH_WITH_KMS
