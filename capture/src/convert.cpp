#include "convert.h"

#include <turbojpeg.h>

#include <algorithm>
#include <memory>
#include <string>

#include "headbooth/capture/errors.h"

namespace headbooth::capture::detail {

namespace {
inline std::uint8_t clamp8(int v) {
    return static_cast<std::uint8_t>(std::clamp(v, 0, 255));
}
}  // namespace

void yuyvToPacked(const std::uint8_t* src, int width, int height, int srcStride, bool bgr,
                  std::uint8_t* dst) {
    // BT.601 limited range, fixed point (×256): R = 1.164(Y-16) + 1.596(V-128) ...
    for (int y = 0; y < height; ++y) {
        const std::uint8_t* s = src + static_cast<std::size_t>(y) * srcStride;
        std::uint8_t* d = dst + static_cast<std::size_t>(y) * width * 3;
        for (int x = 0; x < width; x += 2) {
            const int u = s[1] - 128, v = s[3] - 128;
            const int rv = 409 * v, guv = -100 * u - 208 * v, bu = 516 * u;
            for (int k = 0; k < 2 && x + k < width; ++k) {
                const int c = 298 * (s[k * 2] - 16) + 128;
                const std::uint8_t r = clamp8((c + rv) >> 8), g = clamp8((c + guv) >> 8),
                                   b = clamp8((c + bu) >> 8);
                std::uint8_t* p = d + (x + k) * 3;
                p[0] = bgr ? b : r;
                p[1] = g;
                p[2] = bgr ? r : b;
            }
            s += 4;
        }
    }
}

Result<std::vector<std::uint8_t>> decodeMjpeg(const std::uint8_t* data, std::size_t size, int width,
                                              int height, int* outWidth, int* outHeight) {
    // A JPEG starts with SOI (FF D8) and ends with EOI (FF D9); UVC cameras deliver truncated or
    // zero-filled frames on USB hiccups, which the decoder may only warn about.
    if (size < 4 || data[0] != 0xFF || data[1] != 0xD8)
        return makeError(Errc::BadFrame, "MJPEG frame has no JPEG start marker (" +
                                             std::to_string(size) + " bytes)");
    std::unique_ptr<void, int (*)(tjhandle)> tj(tjInitDecompress(), &tjDestroy);
    if (!tj) return makeError(Errc::IoError, "libjpeg-turbo: cannot create a decompressor");
    int w = 0, h = 0, subsamp = 0, colorspace = 0;
    if (tjDecompressHeader3(tj.get(), data, static_cast<unsigned long>(size), &w, &h, &subsamp,
                            &colorspace) != 0)
        return makeError(Errc::BadFrame,
                         std::string("MJPEG header unreadable: ") + tjGetErrorStr2(tj.get()));
    if ((width > 0 && w != width) || (height > 0 && h != height))
        return makeError(Errc::BadFrame, "MJPEG frame is " + std::to_string(w) + "x" +
                                             std::to_string(h) + ", stream is " +
                                             std::to_string(width) + "x" + std::to_string(height));
    std::vector<std::uint8_t> out(static_cast<std::size_t>(w) * h * 3);
    const int rc = tjDecompress2(tj.get(), data, static_cast<unsigned long>(size), out.data(), w,
                                 w * 3, h, TJPF_BGR, TJFLAG_FASTDCT);
    // tjDecompress2 returns -1 for warnings too; any warning means missing/corrupt data.
    if (rc != 0)
        return makeError(Errc::BadFrame,
                         std::string("corrupt MJPEG frame: ") + tjGetErrorStr2(tj.get()));
    if (outWidth) *outWidth = w;
    if (outHeight) *outHeight = h;
    return out;
}

}  // namespace headbooth::capture::detail
