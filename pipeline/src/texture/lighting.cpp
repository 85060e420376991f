// Seed 1 §3.5: lighting correction with a Lambertian flash-at-camera + ambient model.
#include <algorithm>
#include <array>
#include <cmath>

#include "headbooth/pipeline/texture/steps.h"

namespace headbooth::pipeline::texture {

namespace {

float grey(const ImageF& im, std::size_t i) {
    return 0.299f * im.data[i * 3] + 0.587f * im.data[i * 3 + 1] + 0.114f * im.data[i * 3 + 2];
}

// Fits flash/ambient = α·w + β per colour channel over texels seen in the view (flash and
// ambient light may differ in colour); returns I_d/I_a = α/β (≥ 0) per channel.
std::array<double, 3> ratioFromAmbient(const ViewTexture& flash, const ViewTexture& ambient,
                                       const LightingOptions& o, std::size_t& samples) {
    std::array<double, 3> k{0, 0, 0};
    for (int c = 0; c < 3; ++c) {
        double sw = 0, sr = 0, sww = 0, swr = 0, n = 0;
        // Every 3rd texel is plenty for two numbers.
        for (std::size_t i = 0; i < flash.weight.size(); i += 3) {
            const float w = flash.weight.data[i];
            if (w < 0.1f || ambient.weight.data[i] <= 0) continue;
            const float a = ambient.colour.data[i * 3 + c], f = flash.colour.data[i * 3 + c];
            if (a < o.minIntensity * 0.5f || f < o.minIntensity || f > 0.98f) continue;
            const double r = f / a;
            sw += w;
            sr += r;
            sww += double(w) * w;
            swr += w * r;
            n += 1;
        }
        if (c == 0) samples += static_cast<std::size_t>(n);
        if (n < 100) continue;
        const double det = n * sww - sw * sw;
        if (std::abs(det) < 1e-12) continue;
        const double alpha = (n * swr - sw * sr) / det;
        const double beta = (sr - alpha * sw) / n;
        if (beta > 0) k[c] = std::max(0.0, alpha / beta);
    }
    return k;
}

// body(begin, end) over texel index ranges on the row bands of parallelRows.
template <typename F>
void forTexels(std::size_t n, int width, int threads, F&& body) {
    const int rows = width > 0 ? static_cast<int>(n / width) : 0;
    parallelRows(rows, threads, [&](int y0, int y1) {
        body(static_cast<std::size_t>(y0) * width, static_cast<std::size_t>(y1) * width);
    });
}

void relight(ViewTexture& t, const std::array<double, 3>& k, int threads) {
    forTexels(t.weight.size(), t.weight.width, threads, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
            const float w = t.weight.data[i];
            if (w <= 0) continue;
            for (int c = 0; c < 3; ++c)
                t.colour.data[i * 3 + c] *= static_cast<float>(1.0 / (k[c] * w + 1.0));
        }
    });
}

float percentile(std::vector<float> v, double p) {
    if (v.empty()) return 0;
    const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1)));
    std::nth_element(v.begin(), v.begin() + k, v.end());
    return v[k];
}

}  // namespace

LightingEstimate correctLighting(ViewTexture& front, ViewTexture& profile,
                                 const ViewTexture* frontAmbient, const ViewTexture* profileAmbient,
                                 const LightingOptions& o) {
    LightingEstimate est;
    if (!o.enabled) return est;
    const std::size_t N = front.weight.size();
    // Original front intensities (for the range-keeping scale).
    std::vector<float> before;
    before.reserve(N / 4);
    constexpr std::size_t kStride = 5;  // percentiles from a regular subsample
    for (std::size_t i = 0; i < N; i += kStride)
        if (front.weight.data[i] > 0) before.push_back(grey(front.colour, i));

    // Remember n·v of the front for the keep-front relighting of the profile.
    const Plane& wf = front.weight;  // relighting changes colours only
    std::array<double, 3> kf{0, 0, 0}, kp{0, 0, 0};
    if (frontAmbient && profileAmbient) {
        est.fromAmbient = true;
        kf = ratioFromAmbient(front, *frontAmbient, o, est.samples);
        kp = ratioFromAmbient(profile, *profileAmbient, o, est.samples);
        est.ratioFront = (kf[0] + kf[1] + kf[2]) / 3.0;
        est.ratioProfile = (kp[0] + kp[1] + kp[2]) / 3.0;
    } else {
        // c_f (w_p k + 1) = c_p (w_f k + 1)  =>  k (c_f w_p − c_p w_f) = c_p − c_f.
        double saa = 0, sab = 0;
        for (std::size_t i = 0; i < N; i += 2) {
            const float a1 = front.weight.data[i], a2 = profile.weight.data[i];
            if (a1 < o.minWeight || a2 < o.minWeight) continue;
            const float cf = grey(front.colour, i), cp = grey(profile.colour, i);
            if (cf < o.minIntensity || cp < o.minIntensity || cf > 0.98f || cp > 0.98f) continue;
            const double a = cf * a2 - cp * a1, b = cp - cf;
            saa += a * a;
            sab += a * b;
            ++est.samples;
        }
        const double k = (est.samples >= 50 && saa > 1e-12) ? std::max(0.0, sab / saa) : 0.0;
        est.ratioFront = est.ratioProfile = k;
        kf = kp = {k, k, k};
    }
    relight(front, kf, o.threads);
    relight(profile, kp, o.threads);

    // Remaining per-channel scale between the views (ambient and exposure differ per camera),
    // least squares over the texels both see well.
    double num[3] = {0, 0, 0}, den[3] = {0, 0, 0};
    std::size_t overlap = 0;
    for (std::size_t i = 0; i < N; i += 2) {
        if (front.weight.data[i] < o.minWeight || profile.weight.data[i] < o.minWeight) continue;
        ++overlap;
        for (int c = 0; c < 3; ++c) {
            num[c] += double(front.colour.data[i * 3 + c]) * profile.colour.data[i * 3 + c];
            den[c] += double(profile.colour.data[i * 3 + c]) * profile.colour.data[i * 3 + c];
        }
    }
    float gain[3] = {1, 1, 1};
    if (overlap >= 50)
        for (int c = 0; c < 3; ++c)
            if (den[c] > 0) gain[c] = static_cast<float>(num[c] / den[c]);
    est.profileGain = (gain[0] + gain[1] + gain[2]) / 3.0;
    forTexels(N, front.weight.width, o.threads, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i)
            for (int c = 0; c < 3; ++c) profile.colour.data[i * 3 + c] *= gain[c];
    });

    if (o.keepFront) {
        // Back to the front's own lighting: multiply both by the front's flash factor.
        for (std::size_t i = 0; i < N; ++i)
            for (int c = 0; c < 3; ++c) {
                const float s = static_cast<float>(kf[c] * wf.data[i] + 1.0);
                front.colour.data[i * 3 + c] *= s;
                profile.colour.data[i * 3 + c] *= s;
            }
        est.scale = 1;
    } else {
        // One common scale that keeps the front's intensity range (99th percentile).
        std::vector<float> after;
        after.reserve(before.size());
        for (std::size_t i = 0; i < N; i += kStride)
            if (front.weight.data[i] > 0) after.push_back(grey(front.colour, i));
        const float p0 = percentile(before, 0.99), p1 = percentile(after, 0.99);
        est.scale = (p1 > 1e-4f) ? p0 / p1 : 1.0;
        const float s = static_cast<float>(est.scale);
        forTexels(N, front.weight.width, o.threads, [&](std::size_t b, std::size_t e) {
            for (std::size_t i = 3 * b; i < 3 * e; ++i) {
                front.colour.data[i] *= s;
                profile.colour.data[i] *= s;
            }
        });
    }
    est.applied = true;
    return est;
}

}  // namespace headbooth::pipeline::texture
