#include "headbooth/pipeline/texture/texture_maps.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/texture/filters.h"

namespace headbooth::pipeline::texture {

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

// The columns a filter over [xb, xe) reads: one texel of apron on each side, within the image.
struct Apron {
    int begin, width;
};
Apron apron(int W, int xb, int xe) {
    const int ab = std::max(0, xb - 1);
    return {ab, std::min(W, xe + 1) - ab};
}

// The scratch images for a filter over `aw` columns (the stripe plus its apron) × H rows.
void sizeScratch(FilterScratch& scratch, int aw, int H) {
    for (ImageF* m : {&scratch.packed, &scratch.filtered})
        if (m->width != aw || m->height != H || m->channels != 4)
            *m = ImageF(aw, H, 4, core::Uninitialised{});
}

// Normalised convolution with OpenCV's vectorised filter2D on the columns [xb, xe) plus a
// one-texel apron: ĉ = Σ v·c·m / Σ v·m. Writes texel (x, y) to out + (y·outStride + x − ox)·3
// and, if given, 1 to valid[y·outStride + x − ox] where the centre is valid and some neighbour
// weight is > 0; elsewhere the texel is set to 0 with `zeroInvalid`, else left untouched. The
// masked colour and the mask are packed as the four channels (c·m, m) of one image, so a single
// filter2D pass gives both sums; `scratch` holds that image and the filtered one (sized here if
// it is not yet). Packing and unpacking are per texel, rows in parallel.
void filterColumns(const ImageF& colour, const Plane& mask, const std::array<float, 9>& v, int xb,
                   int xe, int threads, float* out, float* valid, int outStride, int ox,
                   bool zeroInvalid, FilterScratch& scratch) {
    const int W = colour.width, H = colour.height;
    const auto [ab, aw] = apron(W, xb, xe);
    sizeScratch(scratch, aw, H);
    cv::Mat packed(H, aw, CV_32FC4, scratch.packed.data.data());
    cv::Mat filtered(H, aw, CV_32FC4, scratch.filtered.data.data());
    parallelFor(H, threads, [&](int y0, int y1) {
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
    // Into the scratch image: same size and type, so filter2D does not reallocate it.
    cv::filter2D(packed, filtered, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_CONSTANT);
    parallelFor(H, threads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y) {
            const float* pf = filtered.ptr<float>(y);
            const float* pk = packed.ptr<float>(y);
            for (int x = xb; x < xe; ++x) {
                const int ax = x - ab;
                const float sum = pf[4 * ax + 3];
                const std::size_t o = static_cast<std::size_t>(y) * outStride + (x - ox);
                float* dst = out + o * 3;
                if (pk[4 * ax + 3] <= 0 || sum <= 1e-6f) {
                    if (zeroInvalid) dst[0] = dst[1] = dst[2] = 0.f;
                    continue;
                }
                const float inv = 1.f / sum;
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
    FilterScratch scratch;
    filterColumns(colour, mask, v, xb, xe, threads, filtered.data.data(), valid.data.data(), W, 0,
                  false, scratch);
}

void prepareColumnFilter(const ImageF& colour, int x0, int x1, ImageF& out,
                         FilterScratch& scratch) {
    const int W = colour.width, H = colour.height;
    const int xb = std::clamp(x0, 0, W), xe = std::clamp(x1, xb, W);
    if (out.width != xe - xb || out.height != H || out.channels != 3)
        out = ImageF(xe - xb, H, 3, core::Uninitialised{});
    sizeScratch(scratch, apron(W, xb, xe).width, H);
}

void visualFilterColumns(const ImageF& colour, const Plane& mask, const std::array<float, 9>& v,
                         int x0, int x1, ImageF& out, FilterScratch& scratch, int threads) {
    const int W = colour.width;
    const int xb = std::clamp(x0, 0, W), xe = std::clamp(x1, xb, W);
    prepareColumnFilter(colour, x0, x1, out, scratch);
    if (xe <= xb || colour.channels != 3) {
        std::fill(out.data.begin(), out.data.end(), 0.f);
        return;
    }
    filterColumns(colour, mask, v, xb, xe, threads, out.data.data(), nullptr, xe - xb, xb, true,
                  scratch);
}

ImageF visualFilterColumns(const ImageF& colour, const Plane& mask, const std::array<float, 9>& v,
                           int x0, int x1, int threads) {
    ImageF out;
    FilterScratch scratch;
    visualFilterColumns(colour, mask, v, x0, x1, out, scratch, threads);
    return out;
}

}  // namespace headbooth::pipeline::texture
