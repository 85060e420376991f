// Tangent-space normal map (headbooth/pipeline/core/normal_map.h).
#include "headbooth/pipeline/core/normal_map.h"

#include <cmath>
#include <cstddef>
#include <utility>
#include <vector>

#include "headbooth/pipeline/core/lanes.h"

namespace headbooth::pipeline::core {

// Four texels per step (lanes.h: the same operations per lane as the scalar tail), the last
// texel (no +u neighbour) and the rest scalar.
void normalMapRow(const float* cur, const float* up, int W, float heightScale, std::uint8_t* o) {
    using namespace lanes;
    int x = 0;
    for (; x + 4 < W; x += 4) {
        const V4f h = load(cur + x);
        const V4f dx = (load(cur + x + 1) - h) * heightScale;
        const V4f dy = (load(up + x) - h) * heightScale;
        const V4f inv = invSqrt(dx * dx + dy * dy + 1.f);
        const V4i n[3] = {__builtin_convertvector((-dx * inv + 1.f) * 127.5f + 0.5f, V4i),
                          __builtin_convertvector((-dy * inv + 1.f) * 127.5f + 0.5f, V4i),
                          __builtin_convertvector((inv + 1.f) * 127.5f + 0.5f, V4i)};
        for (int k = 0; k < 4; ++k)
            for (int c = 0; c < 3; ++c) o[3 * (x + k) + c] = static_cast<std::uint8_t>(n[c][k]);
    }
    for (; x < W; ++x) {
        const float h = cur[x];
        const float hx = x + 1 < W ? cur[x + 1] : h;
        const float hv = up[x];
        const float dx = (hx - h) * heightScale, dy = (hv - h) * heightScale;
        const float inv = 1.f / std::sqrt(dx * dx + dy * dy + 1.f);
        const float n[3] = {-dx * inv, -dy * inv, inv};
        for (int c = 0; c < 3; ++c)
            o[3 * x + c] = static_cast<std::uint8_t>((n[c] + 1.f) * 127.5f + 0.5f);
    }
}

Image8 normalMapFromAlbedo(const Image8& albedo, float heightScale) {
    const int W = albedo.width, H = albedo.height;
    Image8 out(W, H, 3);
    std::vector<float> cur(static_cast<std::size_t>(W)), up(static_cast<std::size_t>(W));
    const auto greyRow = [&albedo, W](int y, float* g) {
        for (int x = 0; x < W; ++x) {
            const std::uint8_t* p = &albedo.at(x, y);
            g[x] = albedo.channels >= 3 ? 0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2] : p[0];
        }
    };
    for (int y = 0; y < H; ++y) {
        greyRow(y, cur.data());
        normalMapRow(cur.data(), y > 0 ? up.data() : cur.data(), W, heightScale,
                     &out.data[static_cast<std::size_t>(y) * W * 3]);
        std::swap(cur, up);
    }
    return out;
}

}  // namespace headbooth::pipeline::core
