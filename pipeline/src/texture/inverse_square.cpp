// Boundary compensation: the inverse-square sum of Lempitsky et al. §3.4, naive (reference) and
// fast (hierarchical Chebyshev tiles, see compensation.h).
#include "headbooth/pipeline/texture/compensation.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

#include "compensation_internal.h"
#include "lanes.h"

namespace headbooth::pipeline::texture {

using detail::TexelBox;

std::vector<Rgb> inverseSquareBruteForce(const std::vector<TexelPoint>& targets,
                                         const std::vector<BoundarySample>& sources) {
    std::vector<Rgb> out(targets.size(), Rgb{0.f, 0.f, 0.f});
    if (sources.empty()) return out;
    for (std::size_t i = 0; i < targets.size(); ++i) {
        double num[3] = {0, 0, 0}, den = 0;
        for (const auto& s : sources) {
            const double dx = targets[i].x - s.x, dy = targets[i].y - s.y;
            const double r = dx * dx + dy * dy;
            if (r == 0) continue;
            const double g = 1.0 / r;
            den += g;
            for (int c = 0; c < 3; ++c) num[c] += g * s.d[c];
        }
        if (den > 0)
            for (int c = 0; c < 3; ++c) out[i][c] = static_cast<float>(num[c] / den);
    }
    return out;
}

TexelBox detail::boundingBox(const std::vector<TexelPoint>& targets,
                             const std::vector<BoundarySample>& sources) {
    TexelBox b{std::numeric_limits<int>::max(), std::numeric_limits<int>::max(),
               std::numeric_limits<int>::min(), std::numeric_limits<int>::min()};
    auto grow = [&](int x, int y) {
        b.x0 = std::min(b.x0, x);
        b.y0 = std::min(b.y0, y);
        b.x1 = std::max(b.x1, x);
        b.y1 = std::max(b.y1, y);
    };
    for (const auto& t : targets) grow(t.x, t.y);
    for (const auto& s : sources) grow(s.x, s.y);
    return b;
}

namespace {

// Two double lanes (lanes.h; SSE2 on x86-64): IEEE per lane like scalar code.
using lanes::V2d;

constexpr int kNodes = 6;  // the interaction sums divide nodes in pairs (dyv below lists 3)  //
                           // Chebyshev nodes per axis and tile
constexpr int kNodeCount = kNodes * kNodes;
constexpr int kAcc = 4;  // numerator R, G, B and denominator

// Chebyshev points of the first kind on [-1, 1] and their barycentric weights.
struct Chebyshev {
    std::array<double, kNodes> xi{};
    std::array<double, kNodes> w{};
    Chebyshev() {
        for (int m = 0; m < kNodes; ++m) {
            const double a = (2 * m + 1) * std::numbers::pi / (2 * kNodes);
            xi[m] = std::cos(a);
            w[m] = ((m % 2) ? -1.0 : 1.0) * std::sin(a);
        }
    }
    // Lagrange basis values at t in [-1, 1] (barycentric formula).
    std::array<float, kNodes> basis(double t) const {
        std::array<float, kNodes> l{};
        for (int m = 0; m < kNodes; ++m)
            if (std::abs(t - xi[m]) < 1e-12) {
                l[m] = 1.f;
                return l;
            }
        double sum = 0;
        std::array<double, kNodes> q{};
        for (int m = 0; m < kNodes; ++m) {
            q[m] = w[m] / (t - xi[m]);
            sum += q[m];
        }
        for (int m = 0; m < kNodes; ++m) l[m] = static_cast<float>(q[m] / sum);
        return l;
    }
};

// Compressed lists of point indices per tile.
struct Buckets {
    std::vector<int> offset;  // size tiles + 1
    std::vector<int> index;
};

template <typename P>
Buckets bucket(const std::vector<P>& points, int x0, int y0, int tile, int nx, int ny) {
    Buckets b;
    b.offset.assign(static_cast<std::size_t>(nx) * ny + 1, 0);
    std::vector<int> cell(points.size());
    // Tiles are powers of two (16, 32, …): shifts instead of integer divisions per point.
    int shift = -1;
    for (int k = 0; k < 30; ++k)
        if ((1 << k) == tile) shift = k;
    for (std::size_t i = 0; i < points.size(); ++i) {
        const int dx = points[i].x - x0, dy = points[i].y - y0;  // ≥ 0
        const int tx = shift >= 0 ? dx >> shift : dx / tile,
                  ty = shift >= 0 ? dy >> shift : dy / tile;
        cell[i] = ty * nx + tx;
        ++b.offset[cell[i] + 1];
    }
    for (std::size_t t = 1; t < b.offset.size(); ++t) b.offset[t] += b.offset[t - 1];
    b.index.resize(points.size());
    std::vector<int> fill(b.offset.begin(), b.offset.end() - 1);
    for (std::size_t i = 0; i < points.size(); ++i) b.index[fill[cell[i]]++] = static_cast<int>(i);
    return b;
}

struct Level {
    int tile = 0;
    int nx = 0, ny = 0;
    Buckets sources;
    std::vector<std::uint8_t> active;  // tile contains a target
    std::vector<float> nodes;          // per tile kNodeCount × kAcc
};

// The fast sum over `box` (inclusive, holding every target and source). `targets` supplies the
// target texels: markLeaves(x0, y0, leaf, nx, ny, active) flags the leaf tiles holding targets,
// forEach(t, tx, ty, f) calls f(x, y, key) for each target of leaf tile t, store(key, acc) takes
// the sums (numerator R, G, B, denominator) of one target. Each target's value depends only on
// its position: the same for any target representation.
template <typename Targets>
void inverseSquareCore(const TexelBox& box, const std::vector<BoundarySample>& sources,
                       const FastInterpolationOptions& options, Targets& targets) {
    const int x0 = box.x0, y0 = box.y0, x1 = box.x1, y1 = box.y1;
    const int extent = std::max(x1 - x0 + 1, y1 - y0 + 1);
    const int leaf = std::max(4, options.leafTile);

    std::vector<Level> levels;
    for (int tile = leaf;; tile *= 2) {
        Level l;
        l.tile = tile;
        l.nx = (x1 - x0 + tile) / tile;
        l.ny = (y1 - y0 + tile) / tile;
        l.sources = bucket(sources, x0, y0, tile, l.nx, l.ny);
        l.active.assign(static_cast<std::size_t>(l.nx) * l.ny, 0);
        levels.push_back(std::move(l));
        if (tile >= extent) break;
    }
    const int L = static_cast<int>(levels.size());
    targets.markLeaves(x0, y0, leaf, levels[0].nx, levels[0].ny, levels[0].active);
    for (int l = 1; l < L; ++l)
        for (int ty = 0; ty < levels[l - 1].ny; ++ty)
            for (int tx = 0; tx < levels[l - 1].nx; ++tx)
                if (levels[l - 1].active[ty * levels[l - 1].nx + tx])
                    levels[l].active[(ty / 2) * levels[l].nx + tx / 2] = 1;

    const Chebyshev cheb;
    // Parent -> child node interpolation: child half c (0 low, 1 high) of the parent interval.
    std::array<std::array<std::array<float, kNodes>, kNodes>, 2> childFromParent{};
    for (int c = 0; c < 2; ++c)
        for (int n = 0; n < kNodes; ++n)
            childFromParent[c][n] = cheb.basis((cheb.xi[n] + (c ? 1.0 : -1.0)) * 0.5);
    // Leaf texel interpolation: texel offset o in 0..leaf-1, interval [-0.5, leaf-0.5].
    std::vector<std::array<float, kNodes>> texelBasis(leaf);
    for (int o = 0; o < leaf; ++o) texelBasis[o] = cheb.basis((o + 0.5) / (leaf * 0.5) - 1.0);

    for (int l = L - 1; l >= 0; --l) {
        Level& lv = levels[l];
        lv.nodes.assign(static_cast<std::size_t>(lv.nx) * lv.ny * kNodeCount * kAcc, 0.f);
        const Level* parent = (l + 1 < L) ? &levels[l + 1] : nullptr;
        parallelFor(lv.ny, options.threads, [&](int rowBegin, int rowEnd) {
            std::array<float, kNodes> nxf{}, nyf{};
            for (int ty = rowBegin; ty < rowEnd; ++ty)
                for (int tx = 0; tx < lv.nx; ++tx) {
                    const int t = ty * lv.nx + tx;
                    if (!lv.active[t]) continue;
                    float* V = &lv.nodes[static_cast<std::size_t>(t) * kNodeCount * kAcc];
                    // Inherit the parent's far field (L2L by tensor Chebyshev interpolation).
                    if (parent) {
                        const int px = tx / 2, py = ty / 2;
                        const float* P =
                            &parent->nodes[static_cast<std::size_t>(py * parent->nx + px) *
                                           kNodeCount * kAcc];
                        const auto& Sx = childFromParent[tx & 1];
                        const auto& Sy = childFromParent[ty & 1];
                        float tmp[kNodes][kNodes][kAcc] = {};  // [parent row][child col]
                        for (int my = 0; my < kNodes; ++my)
                            for (int n = 0; n < kNodes; ++n)
                                for (int mx = 0; mx < kNodes; ++mx) {
                                    const float s = Sx[n][mx];
                                    const float* p = P + (my * kNodes + mx) * kAcc;
                                    for (int a = 0; a < kAcc; ++a) tmp[my][n][a] += s * p[a];
                                }
                        for (int n = 0; n < kNodes; ++n)
                            for (int my = 0; my < kNodes; ++my) {
                                const float s = Sy[n][my];
                                for (int nxi = 0; nxi < kNodes; ++nxi)
                                    for (int a = 0; a < kAcc; ++a)
                                        V[(n * kNodes + nxi) * kAcc + a] += s * tmp[my][nxi][a];
                            }
                    }
                    // Interaction list: children of the parent's neighbours that are not our
                    // neighbours (at least one tile of separation).
                    const double half = lv.tile * 0.5;
                    const double cxT = x0 + tx * lv.tile - 0.5 + half;
                    const double cyT = y0 + ty * lv.tile - 0.5 + half;
                    for (int n = 0; n < kNodes; ++n) {
                        nxf[n] = static_cast<float>(cxT + half * cheb.xi[n]);
                        nyf[n] = static_cast<float>(cyT + half * cheb.xi[n]);
                    }
                    // The y nodes as lanes 0–3 and 4–5, the two spare lanes far away (no division
                    // by zero there).
                    const lanes::V4f nyA{nyf[0], nyf[1], nyf[2], nyf[3]};
                    const lanes::V4f nyB{nyf[4], nyf[5], nyf[5] + 1e6f, nyf[5] + 1e6f};
                    const int sx0 = std::max(0, (tx / 2 - 1) * 2),
                              sx1 = std::min(lv.nx - 1, (tx / 2 + 1) * 2 + 1);
                    const int sy0 = std::max(0, (ty / 2 - 1) * 2),
                              sy1 = std::min(lv.ny - 1, (ty / 2 + 1) * 2 + 1);
                    // The four sums (numerator R, G, B and denominator) of a node are one float
                    // lane vector; the reciprocals of a source's 36 node distances are twelve
                    // four-lane divisions (the y nodes 0–3 and 4–5 for each x node). Interaction
                    // tiles are at least one tile apart, so no distance is below the tile size.
                    lanes::V4f acc[kNodeCount];
                    bool any = false;
                    for (int sy = sy0; sy <= sy1; ++sy)
                        for (int sx = sx0; sx <= sx1; ++sx) {
                            if (std::abs(sx - tx) <= 1 && std::abs(sy - ty) <= 1) continue;
                            const int s = sy * lv.nx + sx;
                            const int b = lv.sources.offset[s], e = lv.sources.offset[s + 1];
                            if (b == e) continue;
                            if (!any) {
                                for (auto& q : acc) q = lanes::V4f{};
                                any = true;
                            }
                            for (int k = b; k < e; ++k) {
                                const BoundarySample& src = sources[lv.sources.index[k]];
                                const float sxf = static_cast<float>(src.x);
                                const float syf = static_cast<float>(src.y);
                                const lanes::V4f dyA = nyA - syf, dyB = nyB - syf;
                                const lanes::V4f dyA2 = dyA * dyA, dyB2 = dyB * dyB;
                                const lanes::V4f dv{src.d[0], src.d[1], src.d[2], 1.f};
                                for (int n = 0; n < kNodes; ++n) {
                                    const float dx = nxf[n] - sxf;
                                    const lanes::V4f dx2 = lanes::splat(dx * dx);
                                    const lanes::V4f gA = 1.f / (dx2 + dyA2);
                                    const lanes::V4f gB = 1.f / (dx2 + dyB2);
                                    for (int m = 0; m < 4; ++m) acc[m * kNodes + n] += gA[m] * dv;
                                    for (int m = 0; m < 2; ++m)
                                        acc[(4 + m) * kNodes + n] += gB[m] * dv;
                                }
                            }
                        }
                    if (any)
                        for (int q = 0; q < kNodeCount; ++q)
                            lanes::store(V + q * kAcc, lanes::load(V + q * kAcc) + acc[q]);
                }
        });
    }

    // Leaves: interpolate the far field at each texel, add the near field directly.
    const Level& lv = levels[0];
    parallelFor(lv.ny, options.threads, [&](int rowBegin, int rowEnd) {
        std::vector<float> rowsX(static_cast<std::size_t>(kNodes) * leaf * kAcc);
        std::vector<float> far(static_cast<std::size_t>(leaf) * leaf * kAcc);
        std::vector<float> nearX, nearY, nearD0, nearD1, nearD2;
        std::vector<float> tgX, tgY;
        std::vector<int> tgFar;
        std::vector<std::size_t> tgKey;
        for (int ty = rowBegin; ty < rowEnd; ++ty)
            for (int tx = 0; tx < lv.nx; ++tx) {
                const int t = ty * lv.nx + tx;
                if (!lv.active[t]) continue;
                const float* V = &lv.nodes[static_cast<std::size_t>(t) * kNodeCount * kAcc];
                const int sx0 = std::max(0, tx - 1), sx1 = std::min(lv.nx - 1, tx + 1);
                const int sy0 = std::max(0, ty - 1), sy1 = std::min(lv.ny - 1, ty + 1);
                // Far field at every texel of the tile, separably: along x for each node row,
                // then along y (leaf·p·(p + leaf) multiply-adds per channel instead of p² per
                // texel).
                // The kAcc = 4 sums of a node or texel are one four-lane vector.
                static_assert(kAcc == 4);
                for (int m = 0; m < kNodes; ++m)
                    for (int o = 0; o < leaf; ++o) {
                        lanes::V4f a{};
                        for (int n = 0; n < kNodes; ++n)
                            a += texelBasis[o][n] * lanes::load(V + (m * kNodes + n) * kAcc);
                        lanes::store(&rowsX[(m * leaf + o) * kAcc], a);
                    }
                for (int oy = 0; oy < leaf; ++oy)
                    for (int ox = 0; ox < leaf; ++ox) {
                        lanes::V4f a{};
                        for (int m = 0; m < kNodes; ++m)
                            a += texelBasis[oy][m] * lanes::load(&rowsX[(m * leaf + ox) * kAcc]);
                        lanes::store(&far[(oy * leaf + ox) * kAcc], a);
                    }
                nearX.clear(), nearY.clear(), nearD0.clear(), nearD1.clear(), nearD2.clear();
                for (int sy = sy0; sy <= sy1; ++sy)
                    for (int sx = sx0; sx <= sx1; ++sx) {
                        const int s = sy * lv.nx + sx;
                        for (int k = lv.sources.offset[s]; k < lv.sources.offset[s + 1]; ++k) {
                            const BoundarySample& src = sources[lv.sources.index[k]];
                            nearX.push_back(static_cast<float>(src.x));
                            nearY.push_back(static_cast<float>(src.y));
                            nearD0.push_back(src.d[0]);
                            nearD1.push_back(src.d[1]);
                            nearD2.push_back(src.d[2]);
                        }
                    }
                if (nearX.empty()) {  // far field only (most tiles)
                    targets.forEach(t, tx, ty, [&](int x, int y, std::size_t key) {
                        const int ox = x - x0 - tx * leaf, oy = y - y0 - ty * leaf;
                        const float* f = &far[(oy * leaf + ox) * kAcc];
                        const double acc[kAcc] = {f[0], f[1], f[2], f[3]};
                        targets.store(key, acc);
                    });
                    continue;
                }
                // The tile's targets, then their near fields four at a time: one lane per
                // target, each lane summing over the sources in the scalar order.
                tgX.clear(), tgY.clear(), tgFar.clear(), tgKey.clear();
                targets.forEach(t, tx, ty, [&](int x, int y, std::size_t key) {
                    const int ox = x - x0 - tx * leaf, oy = y - y0 - ty * leaf;
                    tgX.push_back(static_cast<float>(x));
                    tgY.push_back(static_cast<float>(y));
                    tgFar.push_back((oy * leaf + ox) * kAcc);
                    tgKey.push_back(key);
                });
                for (std::size_t j = 0; j < tgKey.size(); j += 4) {
                    const std::size_t used = std::min<std::size_t>(4, tgKey.size() - j);
                    lanes::V4f px{}, py{};
                    for (std::size_t q = 0; q < 4; ++q) {
                        px[q] = tgX[j + (q < used ? q : 0)];
                        py[q] = tgY[j + (q < used ? q : 0)];
                    }
                    lanes::V4f n0{}, n1{}, n2{}, n3{};
                    for (std::size_t k = 0; k < nearX.size(); ++k) {
                        const lanes::V4f dx = px - nearX[k], dy = py - nearY[k];
                        const lanes::V4f r = dx * dx + dy * dy;
                        const lanes::V4f g = r > 0.f ? 1.f / r : lanes::V4f{};
                        n0 += g * nearD0[k];
                        n1 += g * nearD1[k];
                        n2 += g * nearD2[k];
                        n3 += g;
                    }
                    for (std::size_t q = 0; q < used; ++q) {
                        const float* f = &far[tgFar[j + q]];
                        double acc[kAcc] = {f[0], f[1], f[2], f[3]};
                        acc[0] += n0[q];
                        acc[1] += n1[q];
                        acc[2] += n2[q];
                        acc[3] += n3[q];
                        targets.store(tgKey[j + q], acc);
                    }
                }
            }
    });
}

// Targets as a list (inverseSquareFast): bucketed per leaf tile, results into `out`.
struct ListTargets {
    const std::vector<TexelPoint>& points;
    std::vector<Rgb>& out;
    Buckets buckets;
    void markLeaves(int x0, int y0, int leaf, int nx, int ny, std::vector<std::uint8_t>& active) {
        buckets = bucket(points, x0, y0, leaf, nx, ny);
        for (int t = 0; t < nx * ny; ++t) active[t] = buckets.offset[t + 1] > buckets.offset[t];
    }
    template <typename F>
    void forEach(int t, int, int, F&& f) const {
        for (int q = buckets.offset[t]; q < buckets.offset[t + 1]; ++q) {
            const int idx = buckets.index[q];
            f(points[idx].x, points[idx].y, idx);
        }
    }
    void store(std::size_t idx, const double* acc) const {
        if (acc[3] > 0)
            for (int c = 0; c < 3; ++c) out[idx][c] = static_cast<float>(acc[c] / acc[3]);
    }
};

// Targets as a mask over the box (compensateRegions): leaf tiles scan their rows of the mask,
// results are added to the texture in place — no target list, buckets or result vector.
struct GridTargets {
    int bx = 0, by = 0, bw = 0, bh = 0;     // box origin and size
    const std::vector<std::uint8_t>& mask;  // bw × bh, 1 = target
    ImageF& texture;
    int leaf = 16;
    void markLeaves(int x0, int y0, int lf, int nx, int ny, std::vector<std::uint8_t>& active) {
        (void)x0, (void)y0, (void)nx;
        leaf = lf;
        // Leaf tile (tx, ty) covers box columns tx·leaf .. and rows ty·leaf .. (x0 = bx).
        // Per row, the tiles not yet known to be active, each by one memchr over its columns.
        for (int y = 0; y < bh; ++y) {
            const std::uint8_t* row = &mask[static_cast<std::size_t>(y) * bw];
            const int ty = y / leaf;
            if (ty >= ny) break;
            std::uint8_t* tileRow = &active[static_cast<std::size_t>(ty) * nx];
            for (int tx = 0; tx < nx && tx * leaf < bw; ++tx) {
                if (tileRow[tx]) continue;
                const int xb = tx * leaf, n = std::min(bw - xb, leaf);
                if (std::memchr(row + xb, 1, static_cast<std::size_t>(n))) tileRow[tx] = 1;
            }
        }
    }
    template <typename F>
    void forEach(int, int tx, int ty, F&& f) const {
        const int xb = tx * leaf, xe = std::min(bw, xb + leaf);
        const int yb = ty * leaf, ye = std::min(bh, yb + leaf);
        for (int y = yb; y < ye; ++y) {
            const std::uint8_t* row = &mask[static_cast<std::size_t>(y) * bw];
            for (int x = xb; x < xe; ++x)
                if (row[x])
                    f(bx + x, by + y, static_cast<std::size_t>(by + y) * texture.width + (bx + x));
        }
    }
    // The texel's own index: each target is written by the one thread that owns its leaf tile.
    void store(std::size_t texel, const double* acc) const {
        if (!(acc[3] > 0)) return;
        // The three quotients as a 2-lane and a 1-lane division (the same IEEE quotients).
        const V2d q = V2d{acc[0], acc[1]} / V2d{acc[3], acc[3]};
        float* t = &texture.data[texel * 3];
        t[0] += static_cast<float>(q[0]);
        t[1] += static_cast<float>(q[1]);
        t[2] += static_cast<float>(acc[2] / acc[3]);
    }
};

}  // namespace

std::vector<Rgb> inverseSquareFast(const std::vector<TexelPoint>& targets,
                                   const std::vector<BoundarySample>& sources,
                                   const FastInterpolationOptions& options) {
    std::vector<Rgb> out(targets.size(), Rgb{0.f, 0.f, 0.f});
    if (targets.empty() || sources.empty()) return out;
    ListTargets lt{targets, out, {}};
    inverseSquareCore(detail::boundingBox(targets, sources), sources, options, lt);
    return out;
}

void detail::inverseSquareOnMask(const TexelBox& box, int bw, int bh,
                                 const std::vector<std::uint8_t>& mask,
                                 const std::vector<BoundarySample>& sources, int threads,
                                 ImageF& texture) {
    GridTargets grid{box.x0, box.y0, bw, bh, mask, texture};
    inverseSquareCore(box, sources, {16, threads}, grid);
}

}  // namespace headbooth::pipeline::texture
