// Lempitsky et al. §3.5: lighting correction with a Lambertian flash-at-camera + ambient model.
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

// body(begin, end) over texel index ranges on the row bands of parallelFor.
template <typename F>
void forTexels(std::size_t n, int width, int threads, F&& body) {
    const int rows = width > 0 ? static_cast<int>(n / width) : 0;
    parallelFor(rows, threads, [&](int y0, int y1) {
        body(static_cast<std::size_t>(y0) * width, static_cast<std::size_t>(y1) * width);
    });
}

// Runs the tasks concurrently, one per thread (serially with one thread). Each task's own
// arithmetic is unchanged, so the results do not depend on the thread count.
void concurrently(int threads, const std::vector<std::function<void()>>& tasks) {
    parallelFor(static_cast<int>(tasks.size()), threads, [&](int b, int e) {
        for (int t = b; t < e; ++t) tasks[t]();
    });
}

float percentile(std::vector<float> v, double p) {
    if (v.empty()) return 0;
    const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1)));
    std::nth_element(v.begin(), v.begin() + k, v.end());
    return v[k];
}

// The relighting factors 1 / ((n·v) I_d/I_a + 1) of the three channels of the front (weight a1,
// ratios kf) and the profile (a2, kp); 1 where the weight is not > 0. In float, the six
// reciprocals as two 4-lane divisions.
struct RelitRatios {
    lanes::V4f k0, k1;  ///< (kf R, kf G, kf B, kp R), (kp G, kp B, 0, 0)
    explicit RelitRatios(const std::array<double, 3>& kf, const std::array<double, 3>& kp)
        : k0{float(kf[0]), float(kf[1]), float(kf[2]), float(kp[0])},
          k1{float(kp[1]), float(kp[2]), 0.f, 0.f} {}
};
[[gnu::always_inline]] inline void relitFactors(const RelitRatios& k, float a1, float a2,
                                                float rf[3], float rp[3]) {
    const float d1 = a1 > 0 ? a1 : 0.f, d2 = a2 > 0 ? a2 : 0.f;
    const lanes::V4f r0 = 1.f / (k.k0 * lanes::V4f{d1, d1, d1, d2} + 1.f);
    const lanes::V4f r1 = 1.f / (k.k1 * lanes::V4f{d2, d2, d2, d2} + 1.f);
    rf[0] = r0[0];
    rf[1] = r0[1];
    rf[2] = r0[2];
    rp[0] = r0[3];
    rp[1] = r1[0];
    rp[2] = r1[1];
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
    const RelitRatios ratios(kf, kp);

    // Two sums over the texels, in one parallel sweep over fixed row chunks (each chunk's sums
    // added in chunk order, so the result does not depend on the thread count):
    // - the remaining per-channel scale between the views (ambient and exposure differ per
    //   camera), least squares over the texels both see well (every 2nd texel);
    // - one common scale that keeps the front's intensity range (99th percentile), from a
    //   regular subsample (every 5th texel) before and after relighting.
    constexpr int kChunks = 16;
    constexpr std::size_t kRangeStride = 5;
    struct Chunk {
        double num[3] = {0, 0, 0}, den[3] = {0, 0, 0};
        std::size_t overlap = 0;
        std::vector<float> before, after;
    };
    std::vector<Chunk> chunks(kChunks);
    const std::size_t W = static_cast<std::size_t>(wf.width);
    const int rows = wf.height;
    parallelFor(kChunks, o.threads, [&](int c0, int c1) {
        for (int k = c0; k < c1; ++k) {
            Chunk& ch = chunks[k];
            const std::size_t b = static_cast<std::size_t>(rows * k / kChunks) * W,
                              e = static_cast<std::size_t>(rows * (k + 1) / kChunks) * W;
            for (std::size_t i = b + (b & 1); i < e; i += 2) {
                const float a1 = wf.data[i], a2 = wp.data[i];
                if (a1 < o.minWeight || a2 < o.minWeight) continue;
                ++ch.overlap;
                float rf[3], rp[3];
                relitFactors(ratios, a1, a2, rf, rp);
                for (int c = 0; c < 3; ++c) {
                    const double f = front.colour.data[i * 3 + c] * rf[c];
                    const double q = profile.colour.data[i * 3 + c] * rp[c];
                    ch.num[c] += f * q;
                    ch.den[c] += q * q;
                }
            }
            if (o.keepFront) continue;
            for (std::size_t i = (b + kRangeStride - 1) / kRangeStride * kRangeStride; i < e;
                 i += kRangeStride) {
                const float w = wf.data[i];
                if (w <= 0) continue;
                const float* p = &front.colour.data[i * 3];
                float rf[3], rp[3];
                relitFactors(ratios, w, 0.f, rf, rp);
                ch.before.push_back(0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2]);
                ch.after.push_back(0.299f * p[0] * rf[0] + 0.587f * p[1] * rf[1] +
                                   0.114f * p[2] * rf[2]);
            }
        }
    });
    double num[3] = {0, 0, 0}, den[3] = {0, 0, 0};
    std::size_t overlap = 0;
    std::vector<float> before, after;
    for (const Chunk& ch : chunks) {
        for (int c = 0; c < 3; ++c) num[c] += ch.num[c], den[c] += ch.den[c];
        overlap += ch.overlap;
        before.insert(before.end(), ch.before.begin(), ch.before.end());
        after.insert(after.end(), ch.after.begin(), ch.after.end());
    }
    est.scale = 1;
    if (!o.keepFront) {
        float p0 = 0, p1 = 0;
        concurrently(o.threads, {[&] { p0 = percentile(std::move(before), 0.99); },
                                 [&] { p1 = percentile(std::move(after), 0.99); }});
        est.scale = (p1 > 1e-4f) ? p0 / p1 : 1.0;
    }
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
            relitFactors(ratios, a1, a2, rf, rp);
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
