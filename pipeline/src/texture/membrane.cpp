// Boundary compensation by membrane (Laplace) interpolation: the Poisson alternative to the
// inverse-square sum, multigrid red-black relaxation.
#include "headbooth/pipeline/texture/compensation.h"

#include <cstdint>
#include <utility>
#include <vector>

#include "compensation_internal.h"

namespace headbooth::pipeline::texture {

std::vector<Rgb> membraneInterpolate(const std::vector<TexelPoint>& targets,
                                     const std::vector<BoundarySample>& sources, int sweeps) {
    std::vector<Rgb> out(targets.size(), Rgb{0.f, 0.f, 0.f});
    if (targets.empty() || sources.empty()) return out;
    const detail::TexelBox box = detail::boundingBox(targets, sources);
    const int x0 = box.x0, y0 = box.y0, x1 = box.x1, y1 = box.y1;
    const int W = x1 - x0 + 1, H = y1 - y0 + 1;

    // Grid state: 0 outside, 1 unknown, 2 fixed. Values per channel.
    struct Grid {
        int w = 0, h = 0;
        std::vector<std::uint8_t> state;
        std::vector<float> value;  // 3 per cell
    };
    std::vector<Grid> pyr(1);
    pyr[0].w = W;
    pyr[0].h = H;
    pyr[0].state.assign(static_cast<std::size_t>(W) * H, 0);
    pyr[0].value.assign(static_cast<std::size_t>(W) * H * 3, 0.f);
    for (const auto& t : targets) pyr[0].state[(t.y - y0) * W + (t.x - x0)] = 1;
    for (const auto& s : sources) {
        const std::size_t i = static_cast<std::size_t>(s.y - y0) * W + (s.x - x0);
        pyr[0].state[i] = 2;
        for (int c = 0; c < 3; ++c) pyr[0].value[i * 3 + c] = s.d[c];
    }
    while (pyr.back().w > 8 && pyr.back().h > 8) {
        const Grid& f = pyr.back();
        Grid g;
        g.w = (f.w + 1) / 2;
        g.h = (f.h + 1) / 2;
        g.state.assign(static_cast<std::size_t>(g.w) * g.h, 0);
        g.value.assign(static_cast<std::size_t>(g.w) * g.h * 3, 0.f);
        for (int y = 0; y < g.h; ++y)
            for (int x = 0; x < g.w; ++x) {
                int fixedCount = 0, inside = 0;
                float sum[3] = {0, 0, 0};
                for (int dy = 0; dy < 2; ++dy)
                    for (int dx = 0; dx < 2; ++dx) {
                        const int fx = 2 * x + dx, fy = 2 * y + dy;
                        if (fx >= f.w || fy >= f.h) continue;
                        const std::size_t i = static_cast<std::size_t>(fy) * f.w + fx;
                        if (f.state[i] == 2) {
                            ++fixedCount;
                            for (int c = 0; c < 3; ++c) sum[c] += f.value[i * 3 + c];
                        }
                        if (f.state[i]) ++inside;
                    }
                const std::size_t j = static_cast<std::size_t>(y) * g.w + x;
                if (fixedCount) {
                    g.state[j] = 2;
                    for (int c = 0; c < 3; ++c) g.value[j * 3 + c] = sum[c] / fixedCount;
                } else if (inside) {
                    g.state[j] = 1;
                }
            }
        pyr.push_back(std::move(g));
    }
    // Coarse to fine: relax, then prolong the unknowns as the next level's initial guess.
    for (int l = static_cast<int>(pyr.size()) - 1; l >= 0; --l) {
        Grid& g = pyr[l];
        const int iters = (l == static_cast<int>(pyr.size()) - 1) ? sweeps * 4 : sweeps;
        const float omega = 1.7f;
        for (int it = 0; it < iters; ++it)
            for (int colour = 0; colour < 2; ++colour)
                for (int y = 0; y < g.h; ++y)
                    for (int x = (y + colour) & 1; x < g.w; x += 2) {
                        const std::size_t i = static_cast<std::size_t>(y) * g.w + x;
                        if (g.state[i] != 1) continue;
                        float sum[3] = {0, 0, 0};
                        int n = 0;
                        const int nb[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
                        for (const auto& q : nb) {
                            if (q[0] < 0 || q[1] < 0 || q[0] >= g.w || q[1] >= g.h) continue;
                            const std::size_t j = static_cast<std::size_t>(q[1]) * g.w + q[0];
                            if (!g.state[j]) continue;
                            ++n;
                            for (int c = 0; c < 3; ++c) sum[c] += g.value[j * 3 + c];
                        }
                        if (!n) continue;
                        for (int c = 0; c < 3; ++c)
                            g.value[i * 3 + c] += omega * (sum[c] / n - g.value[i * 3 + c]);
                    }
        if (l > 0) {
            Grid& f = pyr[l - 1];
            for (int y = 0; y < f.h; ++y)
                for (int x = 0; x < f.w; ++x) {
                    const std::size_t i = static_cast<std::size_t>(y) * f.w + x;
                    if (f.state[i] != 1) continue;
                    const std::size_t j = static_cast<std::size_t>(y / 2) * g.w + x / 2;
                    for (int c = 0; c < 3; ++c) f.value[i * 3 + c] = g.value[j * 3 + c];
                }
        }
    }
    for (std::size_t i = 0; i < targets.size(); ++i) {
        const std::size_t j = static_cast<std::size_t>(targets[i].y - y0) * W + (targets[i].x - x0);
        for (int c = 0; c < 3; ++c) out[i][c] = pyr[0].value[j * 3 + c];
    }
    return out;
}

}  // namespace headbooth::pipeline::texture
