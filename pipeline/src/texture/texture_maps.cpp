#include "headbooth/pipeline/texture/texture_maps.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/texture/filters.h"

namespace headbooth::pipeline::texture {

int threadCount(int threads) {
    return std::max(1,
                    threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency()));
}

void parallelRows(int count, int threads, const std::function<void(int, int)>& body) {
    if (count <= 0) return;
    const int n = std::min(threadCount(threads), count);
    if (n == 1) {
        body(0, count);
        return;
    }
    std::vector<std::thread> pool;
    pool.reserve(n - 1);
    const int chunk = (count + n - 1) / n;
    for (int t = 1; t < n; ++t) {
        const int b = t * chunk, e = std::min(count, b + chunk);
        if (b < e) pool.emplace_back(body, b, e);
    }
    body(0, std::min(count, chunk));
    for (auto& th : pool) th.join();
}

Image8 toImage8(const ImageF& image) {
    Image8 out(image.width, image.height, image.channels);
    for (std::size_t i = 0; i < image.data.size(); ++i) out.data[i] = toByte(image.data[i]);
    return out;
}

ImageF toImageF(const Image8& image) {
    ImageF out(image.width, image.height, image.channels);
    for (std::size_t i = 0; i < image.data.size(); ++i) out.data[i] = image.data[i] / 255.f;
    return out;
}

namespace {

// Normalised convolution with OpenCV's vectorised filter2D on the columns [xb, xe) plus a
// one-texel apron: ĉ = Σ v·c·m / Σ v·m. Writes texel (x, y) to out + (y·outStride + x − ox)·3
// and, if given, 1 to valid[y·outStride + x − ox] where the centre is valid and some neighbour
// weight is > 0 (untouched elsewhere). The masked colour and the mask are packed as the four
// channels (c·m, m) of one image, so a single filter2D pass gives both sums. Packing and
// unpacking are per texel, rows in parallel.
void filterColumns(const ImageF& colour, const Plane& mask, const std::array<float, 9>& v, int xb,
                   int xe, int threads, float* out, float* valid, int outStride, int ox) {
    const int W = colour.width, H = colour.height;
    const int ab = std::max(0, xb - 1), ae = std::min(W, xe + 1), aw = ae - ab;
    cv::Mat packed(H, aw, CV_32FC4);
    parallelRows(H, threads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y) {
            float* p = packed.ptr<float>(y);
            for (int x = 0; x < aw; ++x) {
                const float k = mask.at(ab + x, y) > 0 ? 1.f : 0.f;
                const float* src = &colour.at(ab + x, y, 0);
                p[4 * x] = src[0] * k;
                p[4 * x + 1] = src[1] * k;
                p[4 * x + 2] = src[2] * k;
                p[4 * x + 3] = k;
            }
        }
    });
    cv::Mat kernel(3, 3, CV_32FC1);
    for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i) kernel.at<float>(j, i) = v[j * 3 + i];
    cv::Mat filtered;
    cv::filter2D(packed, filtered, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_CONSTANT);
    parallelRows(H, threads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y) {
            const float* pf = filtered.ptr<float>(y);
            const float* pk = packed.ptr<float>(y);
            for (int x = xb; x < xe; ++x) {
                const int ax = x - ab;
                const float sum = pf[4 * ax + 3];
                if (pk[4 * ax + 3] <= 0 || sum <= 1e-6f) continue;
                const float inv = 1.f / sum;
                const std::size_t o = static_cast<std::size_t>(y) * outStride + (x - ox);
                float* dst = out + o * 3;
                dst[0] = pf[4 * ax] * inv;
                dst[1] = pf[4 * ax + 1] * inv;
                dst[2] = pf[4 * ax + 2] * inv;
                if (valid) valid[o] = 1.f;
            }
        }
    });
}

}  // namespace

void visualFilter(const ImageF& colour, const Plane& mask, const std::array<float, 9>& v,
                  ImageF& filtered, Plane& valid, int threads, int x0, int x1) {
    const int W = colour.width, H = colour.height, C = colour.channels;
    const int xb = std::max(0, x0), xe = x1 < 0 ? W : std::min(W, x1);
    // Reuse the outputs when they already have the right size (several column ranges).
    if (filtered.width != W || filtered.height != H || filtered.channels != C)
        filtered = ImageF(W, H, C);
    if (valid.width != W || valid.height != H) valid = Plane(W, H, 0.f);
    if (xe <= xb || C != 3) return;
    filterColumns(colour, mask, v, xb, xe, threads, filtered.data.data(), valid.data.data(), W, 0);
}

ImageF visualFilterColumns(const ImageF& colour, const Plane& mask, const std::array<float, 9>& v,
                           int x0, int x1, int threads) {
    const int W = colour.width, H = colour.height;
    const int xb = std::clamp(x0, 0, W), xe = std::clamp(x1, xb, W);
    ImageF out(xe - xb, H, 3);
    if (xe <= xb || colour.channels != 3) return out;
    filterColumns(colour, mask, v, xb, xe, threads, out.data.data(), nullptr, xe - xb, xb);
    return out;
}

}  // namespace headbooth::pipeline::texture
