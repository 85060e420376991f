// Robust boundary differences: the median along the boundary and the MAD clamp.
#include "headbooth/pipeline/texture/compensation.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "compensation_internal.h"

namespace headbooth::pipeline::texture {

namespace {

// Median of v (reordered); v must not be empty. Even sizes: the mean of the two middle values.
float medianOf(std::vector<float>& v) {
    const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    float m = *mid;
    if (v.size() % 2 == 0) m = 0.5f * (m + *std::max_element(v.begin(), mid));
    return m;
}

}  // namespace

void medianAlongBoundary(std::vector<BoundarySample>& samples, int radius) {
    if (radius <= 0 || samples.size() < 2) return;
    detail::TexelBox b{std::numeric_limits<int>::max(), std::numeric_limits<int>::max(),
               std::numeric_limits<int>::min(), std::numeric_limits<int>::min()};
    for (const auto& s : samples) {
        b.x0 = std::min(b.x0, s.x);
        b.y0 = std::min(b.y0, s.y);
        b.x1 = std::max(b.x1, s.x);
        b.y1 = std::max(b.y1, s.y);
    }
    // Sample index per texel of the samples' box (boundaries are thin: the box is small).
    const int bw = b.x1 - b.x0 + 1, bh = b.y1 - b.y0 + 1;
    std::vector<int> at(static_cast<std::size_t>(bw) * bh, -1);
    for (std::size_t k = 0; k < samples.size(); ++k)
        at[static_cast<std::size_t>(samples[k].y - b.y0) * bw + (samples[k].x - b.x0)] =
            static_cast<int>(k);
    const std::vector<BoundarySample> original = samples;
    std::array<std::vector<float>, 3> window;
    for (std::size_t k = 0; k < samples.size(); ++k) {
        for (auto& w : window) w.clear();
        const int sx = original[k].x - b.x0, sy = original[k].y - b.y0;
        for (int y = std::max(0, sy - radius); y <= std::min(bh - 1, sy + radius); ++y)
            for (int x = std::max(0, sx - radius); x <= std::min(bw - 1, sx + radius); ++x) {
                const int j = at[static_cast<std::size_t>(y) * bw + x];
                if (j < 0) continue;
                for (int c = 0; c < 3; ++c) window[c].push_back(original[j].d[c]);
            }
        for (int c = 0; c < 3; ++c) samples[k].d[c] = medianOf(window[c]);
    }
}

void clampToMad(std::vector<BoundarySample>& samples, float k) {
    if (k <= 0.f || samples.empty()) return;
    std::vector<float> v(samples.size());
    for (int c = 0; c < 3; ++c) {
        for (std::size_t i = 0; i < samples.size(); ++i) v[i] = samples[i].d[c];
        const float m = medianOf(v);
        for (std::size_t i = 0; i < samples.size(); ++i) v[i] = std::abs(samples[i].d[c] - m);
        const float lim = k * 1.4826f * medianOf(v);
        for (auto& s : samples) s.d[c] = std::clamp(s.d[c], m - lim, m + lim);
    }
}

}  // namespace headbooth::pipeline::texture
