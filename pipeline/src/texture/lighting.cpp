// Seed 1 §3.5: lighting correction with a Lambertian flash-at-camera + ambient model.
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>

#include "headbooth/pipeline/texture/steps.h"
#include "lanes.h"

namespace headbooth::pipeline::texture {

namespace {

float grey(const ImageF& im, std::size_t i) {
    return 0.299f * im.data[i * 3] + 0.587f * im.data[i * 3 + 1] + 0.114f * im.data[i * 3 + 2];
}

// Fits flash/ambient = α·w + β per colour channel over samples seen in the view (flash and
// ambient light may differ in colour); returns I_d/I_a = α/β (≥ 0) per channel.
std::array<double, 3> ratioFromAmbient(const std::vector<ExtraSample>& samples,
                                       const LightingOptions& o, std::size_t& used) {
    // The three channels' sums in one pass over the samples (each channel's sums are added in
    // the same order as a pass per channel).
    double sw[3] = {0, 0, 0}, sr[3] = {0, 0, 0}, sww[3] = {0, 0, 0}, swr[3] = {0, 0, 0},
           n[3] = {0, 0, 0};
    for (const ExtraSample& s : samples) {
        const float w = s.weight;
        if (w < 0.1f) continue;
        for (int c = 0; c < 3; ++c) {
            const float a = s.extra[c], f = s.flash[c];
            if (a < o.minIntensity * 0.5f || f < o.minIntensity || f > 0.98f) continue;
            const double r = f / a;
            sw[c] += w;
            sr[c] += r;
            sww[c] += double(w) * w;
            swr[c] += w * r;
            n[c] += 1;
        }
    }
    used += static_cast<std::size_t>(n[0]);
    std::array<double, 3> k{0, 0, 0};
    for (int c = 0; c < 3; ++c) {
        if (n[c] < 100) continue;
        const double det = n[c] * sww[c] - sw[c] * sw[c];
        if (std::abs(det) < 1e-12) continue;
        const double alpha = (n[c] * swr[c] - sw[c] * sr[c]) / det;
        const double beta = (sr[c] - alpha * sw[c]) / n[c];
        if (beta > 0) k[c] = std::max(0.0, alpha / beta);
    }
    return k;
}

std::vector<ExtraSample> samplesOf(const ViewTexture& flash, const ViewTexture& ambient) {
    std::vector<ExtraSample> out;
    for (std::size_t i = 0; i < flash.weight.size(); ++i) {
        if (flash.weight.data[i] <= 0 || ambient.weight.data[i] <= 0) continue;
        ExtraSample s;
        s.texel = static_cast<std::uint32_t>(i);
        s.weight = flash.weight.data[i];
        for (int c = 0; c < 3; ++c) {
            s.flash[c] = flash.colour.data[i * 3 + c];
            s.extra[c] = ambient.colour.data[i * 3 + c];
        }
        out.push_back(s);
    }
    return out;
}

// body(begin, end) over texel index ranges on the row bands of parallelRows.
template <typename F>
void forTexels(std::size_t n, int width, int threads, F&& body) {
    const int rows = width > 0 ? static_cast<int>(n / width) : 0;
    parallelRows(rows, threads, [&](int y0, int y1) {
        body(static_cast<std::size_t>(y0) * width, static_cast<std::size_t>(y1) * width);
    });
}

// Runs the tasks concurrently, one per thread (serially with one thread). Each task's own
// arithmetic is unchanged, so the results do not depend on the thread count.
void concurrently(int threads, const std::vector<std::function<void()>>& tasks) {
    parallelRows(static_cast<int>(tasks.size()), threads, [&](int b, int e) {
        for (int t = b; t < e; ++t) tasks[t]();
    });
}

float percentile(std::vector<float> v, double p) {
    if (v.empty()) return 0;
    const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1)));
    std::nth_element(v.begin(), v.begin() + k, v.end());
    return v[k];
}

using lanes::V2d;

// The relighting factors 1 / ((n·v) I_d/I_a + 1) of the three channels of the front (weight a1,
// ratios kf) and the profile (a2, kp); 1 where the weight is not > 0. The six reciprocals as
// three 2-lane SSE2 divisions (GCC vector extension): per lane the same IEEE double operations
// as the scalar formula, so the factors are bit-identical to it.
[[gnu::always_inline]] inline void relitFactors(const std::array<double, 3>& kf, float a1,
                                                const std::array<double, 3>& kp, float a2,
                                                float rf[3], float rp[3]) {
    const double d1 = a1, d2 = a2;
    // Lanes: (front R, front G), (front B, profile R), (profile G, profile B).
    const V2d den0{kf[0] * d1 + 1.0, kf[1] * d1 + 1.0};
    const V2d den1{kf[2] * d1 + 1.0, kp[0] * d2 + 1.0};
    const V2d den2{kp[1] * d2 + 1.0, kp[2] * d2 + 1.0};
    const V2d r0 = 1.0 / den0, r1 = 1.0 / den1, r2 = 1.0 / den2;
    rf[0] = a1 > 0 ? static_cast<float>(r0[0]) : 1.f;
    rf[1] = a1 > 0 ? static_cast<float>(r0[1]) : 1.f;
    rf[2] = a1 > 0 ? static_cast<float>(r1[0]) : 1.f;
    rp[0] = a2 > 0 ? static_cast<float>(r1[1]) : 1.f;
    rp[1] = a2 > 0 ? static_cast<float>(r2[0]) : 1.f;
    rp[2] = a2 > 0 ? static_cast<float>(r2[1]) : 1.f;
}

}  // namespace

LightingEstimate correctLighting(ViewTexture& front, ViewTexture& profile,
                                 const ViewTexture* frontAmbient, const ViewTexture* profileAmbient,
                                 const LightingOptions& o) {
    if (frontAmbient && profileAmbient) {
        const auto fs = samplesOf(front, *frontAmbient), ps = samplesOf(profile, *profileAmbient);
        return correctLighting(front, profile, &fs, &ps, o);
    }
    return correctLighting(front, profile, static_cast<const std::vector<ExtraSample>*>(nullptr),
                           nullptr, o);
}

LightingEstimate correctLighting(ViewTexture& front, ViewTexture& profile,
                                 const std::vector<ExtraSample>* frontAmbient,
                                 const std::vector<ExtraSample>* profileAmbient,
                                 const LightingOptions& o) {
    LightingEstimate est;
    if (!o.enabled) return est;
    const std::size_t N = front.weight.size();
    const Plane& wf = front.weight;
    const Plane& wp = profile.weight;
    std::array<double, 3> kf{0, 0, 0}, kp{0, 0, 0};
    if (frontAmbient && profileAmbient) {
        est.fromAmbient = true;
        std::size_t usedFront = 0, usedProfile = 0;
        concurrently(o.threads, {[&] { kf = ratioFromAmbient(*frontAmbient, o, usedFront); },
                                 [&] { kp = ratioFromAmbient(*profileAmbient, o, usedProfile); }});
        est.samples += usedFront + usedProfile;
        est.ratioFront = (kf[0] + kf[1] + kf[2]) / 3.0;
        est.ratioProfile = (kp[0] + kp[1] + kp[2]) / 3.0;
    } else {
        // c_f (w_p k + 1) = c_p (w_f k + 1)  =>  k (c_f w_p − c_p w_f) = c_p − c_f.
        double saa = 0, sab = 0;
        for (std::size_t i = 0; i < N; i += 2) {
            const float a1 = wf.data[i], a2 = wp.data[i];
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
    // Relighting factor 1 / ((n·v) I_d/I_a + 1) per channel (relitFactors: both views' at once);
    // the steps below read relit colours on the fly, and one pass at the end applies
    // relighting, gain and scale together.
    const auto relit = [](const std::array<double, 3>& k, float w, int c) {
        return w > 0 ? static_cast<float>(1.0 / (k[c] * w + 1.0)) : 1.f;
    };

    // Remaining per-channel scale between the views (ambient and exposure differ per camera),
    // least squares over the texels both see well; concurrently with the front's scale below.
    double num[3] = {0, 0, 0}, den[3] = {0, 0, 0};
    std::size_t overlap = 0;
    const auto profileGain = [&] {
        for (std::size_t i = 0; i < N; i += 2) {
            const float a1 = wf.data[i], a2 = wp.data[i];
            if (a1 < o.minWeight || a2 < o.minWeight) continue;
            ++overlap;
            float rf[3], rp[3];
            relitFactors(kf, a1, kp, a2, rf, rp);
            for (int c = 0; c < 3; ++c) {
                const double f = front.colour.data[i * 3 + c] * rf[c];
                const double q = profile.colour.data[i * 3 + c] * rp[c];
                num[c] += f * q;
                den[c] += q * q;
            }
        }
    };
    // One common scale that keeps the front's intensity range (99th percentile), from a
    // regular subsample before and after relighting.
    const auto frontRangeScale = [&] {
        constexpr std::size_t kStride = 5;
        std::vector<float> before, after;
        before.reserve(N / kStride / 2);
        after.reserve(N / kStride / 2);
        for (std::size_t i = 0; i < N; i += kStride) {
            const float w = wf.data[i];
            if (w <= 0) continue;
            const float* p = &front.colour.data[i * 3];
            before.push_back(0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2]);
            after.push_back(0.299f * p[0] * relit(kf, w, 0) + 0.587f * p[1] * relit(kf, w, 1) +
                            0.114f * p[2] * relit(kf, w, 2));
        }
        const float p0 = percentile(std::move(before), 0.99),
                    p1 = percentile(std::move(after), 0.99);
        est.scale = (p1 > 1e-4f) ? p0 / p1 : 1.0;
    };
    est.scale = 1;
    if (o.keepFront)
        profileGain();
    else
        concurrently(o.threads, {profileGain, frontRangeScale});
    float gain[3] = {1, 1, 1};
    if (overlap >= 50)
        for (int c = 0; c < 3; ++c)
            if (den[c] > 0) gain[c] = static_cast<float>(num[c] / den[c]);
    est.profileGain = (gain[0] + gain[1] + gain[2]) / 3.0;
    float frontScale[3] = {1, 1, 1};
    if (!o.keepFront)
        for (float& s : frontScale) s = static_cast<float>(est.scale);
    // keepFront: back to the front's own lighting, both multiplied by the front's flash factor
    // (the front's colours are then unchanged).
    forTexels(N, wf.width, o.threads, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) {
            const float a1 = wf.data[i], a2 = wp.data[i];
            // Neither view has data here: both colours are 0 (inverse mapping writes a colour
            // only with its weight), and scaling changes nothing.
            if (!(a1 > 0) && !(a2 > 0)) continue;
            float rf[3], rp[3];
            relitFactors(kf, a1, kp, a2, rf, rp);
            float* f = &front.colour.data[i * 3];
            float* q = &profile.colour.data[i * 3];
            for (int c = 0; c < 3; ++c) {
                const float back =
                    o.keepFront ? static_cast<float>(kf[c] * a1 + 1.0) : frontScale[c];
                f[c] *= rf[c] * back;
                q[c] *= rp[c] * gain[c] * back;
            }
        }
    });
    est.applied = true;
    return est;
}

}  // namespace headbooth::pipeline::texture
