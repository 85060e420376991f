#include "headbooth/pipeline/texture/compensation.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>

#include "headbooth/pipeline/texture/filters.h"
#include "lanes.h"

namespace headbooth::pipeline::texture {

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

namespace {

// Inclusive texel bounding box [x0, x1] × [y0, y1] of the targets and the sources together.
struct TexelBox {
    int x0, y0, x1, y1;
};
TexelBox boundingBox(const std::vector<TexelPoint>& targets,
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

}  // namespace

namespace {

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
        parallelRows(lv.ny, options.threads, [&](int rowBegin, int rowEnd) {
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
    parallelRows(lv.ny, options.threads, [&](int rowBegin, int rowEnd) {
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
    inverseSquareCore(boundingBox(targets, sources), sources, options, lt);
    return out;
}

std::vector<Rgb> coarseInverseSquare(const std::vector<TexelPoint>& targets,
                                     const std::vector<BoundarySample>& sources, int factor,
                                     int threads) {
    std::vector<Rgb> out(targets.size(), Rgb{0.f, 0.f, 0.f});
    if (targets.empty() || sources.empty()) return out;
    const int f = std::max(1, factor);
    if (f == 1) return inverseSquareFast(targets, sources, {16, threads});
    // Cells of f×f texels over the bounding box; cell (i, j) stands for its centre texel
    // position. State per cell: 0 none, 1 target cell (contains a target), 2 source cell.
    const TexelBox box = boundingBox(targets, sources);
    const int x0 = box.x0, y0 = box.y0;
    const int cw = (box.x1 - x0) / f + 1, ch = (box.y1 - y0) / f + 1;
    const std::size_t nc = static_cast<std::size_t>(cw) * ch;
    std::vector<std::uint8_t> state(nc, 0);
    std::vector<float> value(nc * 3, 0.f);
    std::vector<int> count(nc, 0);
    auto cellOf = [&](int x, int y) {
        return static_cast<std::size_t>((y - y0) / f) * cw + (x - x0) / f;
    };
    // Source cells: the mean difference of their boundary texels (one coarse source each).
    for (const auto& s : sources) {
        const std::size_t c = cellOf(s.x, s.y);
        state[c] = 2;
        ++count[c];
        for (int k = 0; k < 3; ++k) value[c * 3 + k] += s.d[k];
    }
    std::vector<BoundarySample> coarseSources;
    for (std::size_t c = 0; c < nc; ++c)
        if (count[c]) {
            BoundarySample b{static_cast<int>(c % cw), static_cast<int>(c / cw), {}};
            for (int k = 0; k < 3; ++k) b.d[k] = value[c * 3 + k] /= count[c];
            coarseSources.push_back(b);
        }
    // Each target's cell, once (shifts for power-of-two cells).
    int shift = -1;
    for (int k = 0; k < 8; ++k)
        if ((1 << k) == f) shift = k;
    std::vector<std::uint32_t> cellOfTarget(targets.size());
    parallelRows(static_cast<int>((targets.size() + 4095) / 4096), threads, [&](int b, int e) {
        const std::size_t ib = static_cast<std::size_t>(b) * 4096,
                          ie = std::min(targets.size(), static_cast<std::size_t>(e) * 4096);
        for (std::size_t i = ib; i < ie; ++i) {
            const int dx = targets[i].x - x0, dy = targets[i].y - y0;
            const int cx = shift >= 0 ? dx >> shift : dx / f,
                      cy = shift >= 0 ? dy >> shift : dy / f;
            cellOfTarget[i] = static_cast<std::uint32_t>(cy * cw + cx);
        }
    });
    std::vector<TexelPoint> coarseTargets;
    std::vector<std::uint32_t> targetCell;
    for (const std::uint32_t c : cellOfTarget)
        if (state[c] == 0) {
            state[c] = 1;
            coarseTargets.push_back({static_cast<int>(c % cw), static_cast<int>(c / cw)});
            targetCell.push_back(c);
        }
    // The formula on the coarse grid (source cells keep their own mean difference: the field's
    // limit at a source).
    const std::vector<Rgb> coarse = inverseSquareFast(coarseTargets, coarseSources, {16, threads});
    for (std::size_t q = 0; q < coarse.size(); ++q)
        for (int k = 0; k < 3; ++k) value[targetCell[q] * 3 + k] = coarse[q][k];
    // Bilinear interpolation between the centres of the (up to) four nearest cells that hold a
    // value; the texel's own cell is always one of them. The weights depend only on the texel's
    // offset in its cell: tabulated per offset.
    struct Tap {
        int di, dj;  // cell offset of the top-left of the four cells
        float ax, ay;
    };
    std::vector<Tap> taps(static_cast<std::size_t>(f) * f);
    for (int oy = 0; oy < f; ++oy)
        for (int ox = 0; ox < f; ++ox) {
            const float cx = (ox - 0.5f * (f - 1)) / f, cy = (oy - 0.5f * (f - 1)) / f;
            const int i0 = static_cast<int>(std::floor(cx)), j0 = static_cast<int>(std::floor(cy));
            taps[oy * f + ox] = {i0, j0, cx - i0, cy - j0};
        }
    parallelRows(static_cast<int>((targets.size() + 4095) / 4096), threads, [&](int b, int e) {
        const std::size_t ib = static_cast<std::size_t>(b) * 4096,
                          ie = std::min(targets.size(), static_cast<std::size_t>(e) * 4096);
        for (std::size_t i = ib; i < ie; ++i) {
            const int dx = targets[i].x - x0, dy = targets[i].y - y0;
            const int ci0 = shift >= 0 ? dx >> shift : dx / f,
                      cj0 = shift >= 0 ? dy >> shift : dy / f;
            const int ox = targets[i].x - x0 - ci0 * f, oy = targets[i].y - y0 - cj0 * f;
            const Tap& tp = taps[oy * f + ox];
            float acc[3] = {0, 0, 0}, ws = 0;
            for (int dj = 0; dj <= 1; ++dj)
                for (int di = 0; di <= 1; ++di) {
                    const int ci = ci0 + tp.di + di, cj = cj0 + tp.dj + dj;
                    if (ci < 0 || cj < 0 || ci >= cw || cj >= ch) continue;
                    const std::size_t c = static_cast<std::size_t>(cj) * cw + ci;
                    if (!state[c]) continue;
                    const float w = (di ? tp.ax : 1.f - tp.ax) * (dj ? tp.ay : 1.f - tp.ay);
                    if (w <= 0) continue;
                    ws += w;
                    for (int k = 0; k < 3; ++k) acc[k] += w * value[c * 3 + k];
                }
            if (ws > 0)
                for (int k = 0; k < 3; ++k) out[i][k] = acc[k] / ws;
        }
    });
    return out;
}

namespace {

// coarseInverseSquare with the targets as a mask over `box` (bw × bh, 1 = target), adding the
// interpolated field to the texture in place: the same cells, coarse sum and interpolation
// weights, without the per-texel lists (compensateRegions).
void coarseInverseSquareOnMask(const TexelBox& box, int bw, int bh,
                               const std::vector<std::uint8_t>& mask,
                               const std::vector<BoundarySample>& sources, int f, int threads,
                               ImageF& texture) {
    const int x0 = box.x0, y0 = box.y0;
    const int cw = (box.x1 - x0) / f + 1, ch = (box.y1 - y0) / f + 1;
    const std::size_t nc = static_cast<std::size_t>(cw) * ch;
    std::vector<std::uint8_t> state(nc, 0);
    std::vector<float> value(nc * 3, 0.f);
    std::vector<int> count(nc, 0);
    for (const auto& s : sources) {
        const std::size_t c = static_cast<std::size_t>((s.y - y0) / f) * cw + (s.x - x0) / f;
        state[c] = 2;
        ++count[c];
        for (int k = 0; k < 3; ++k) value[c * 3 + k] += s.d[k];
    }
    std::vector<BoundarySample> coarseSources;
    for (std::size_t c = 0; c < nc; ++c)
        if (count[c]) {
            BoundarySample b{static_cast<int>(c % cw), static_cast<int>(c / cw), {}};
            for (int k = 0; k < 3; ++k) b.d[k] = value[c * 3 + k] /= count[c];
            coarseSources.push_back(b);
        }
    // Cells of power-of-two size: shifts instead of divisions per texel.
    int shift = -1;
    for (int k = 0; k < 16; ++k)
        if ((1 << k) == f) shift = k;
    const auto cellIndex = [&](int v) { return shift >= 0 ? v >> shift : v / f; };
    // Target cells: cells holding a target that are not source cells.
    for (int y = 0; y < bh; ++y) {
        const std::uint8_t* row = &mask[static_cast<std::size_t>(y) * bw];
        std::uint8_t* srow = &state[static_cast<std::size_t>(cellIndex(y)) * cw];
        for (int x = 0; x < bw; ++x)
            if (row[x] && srow[cellIndex(x)] == 0) srow[cellIndex(x)] = 1;
    }
    std::vector<TexelPoint> coarseTargets;
    std::vector<std::uint32_t> targetCell;
    for (std::size_t c = 0; c < nc; ++c)
        if (state[c] == 1) {
            coarseTargets.push_back({static_cast<int>(c % cw), static_cast<int>(c / cw)});
            targetCell.push_back(static_cast<std::uint32_t>(c));
        }
    const std::vector<Rgb> coarse = inverseSquareFast(coarseTargets, coarseSources, {16, threads});
    for (std::size_t q = 0; q < coarse.size(); ++q)
        for (int k = 0; k < 3; ++k) value[targetCell[q] * 3 + k] = coarse[q][k];
    struct Tap {
        int di, dj;
        float ax, ay;
    };
    std::vector<Tap> taps(static_cast<std::size_t>(f) * f);
    for (int oy = 0; oy < f; ++oy)
        for (int ox = 0; ox < f; ++ox) {
            const float cx = (ox - 0.5f * (f - 1)) / f, cy = (oy - 0.5f * (f - 1)) / f;
            const int i0 = static_cast<int>(std::floor(cx)), j0 = static_cast<int>(std::floor(cy));
            taps[oy * f + ox] = {i0, j0, cx - i0, cy - j0};
        }
    parallelRows(bh, threads, [&](int r0, int r1) {
        for (int y = r0; y < r1; ++y) {
            const std::uint8_t* row = &mask[static_cast<std::size_t>(y) * bw];
            const int cj0 = cellIndex(y), oy = y - cj0 * f;
            for (int x = 0; x < bw; ++x) {
                if (!row[x]) continue;
                const int ci0 = cellIndex(x), ox = x - ci0 * f;
                const Tap& tp = taps[oy * f + ox];
                float acc[3] = {0, 0, 0}, ws = 0;
                for (int dj = 0; dj <= 1; ++dj)
                    for (int di = 0; di <= 1; ++di) {
                        const int ci = ci0 + tp.di + di, cj = cj0 + tp.dj + dj;
                        if (ci < 0 || cj < 0 || ci >= cw || cj >= ch) continue;
                        const std::size_t c = static_cast<std::size_t>(cj) * cw + ci;
                        if (!state[c]) continue;
                        const float w = (di ? tp.ax : 1.f - tp.ax) * (dj ? tp.ay : 1.f - tp.ay);
                        if (w <= 0) continue;
                        ws += w;
                        for (int k = 0; k < 3; ++k) acc[k] += w * value[c * 3 + k];
                    }
                if (ws > 0) {
                    float* t = &texture.at(x0 + x, y0 + y, 0);
                    for (int k = 0; k < 3; ++k) t[k] += acc[k] / ws;
                }
            }
        }
    });
}

}  // namespace

const char* toString(CompensationMethod method) {
    switch (method) {
        case CompensationMethod::Compensate:
            return "compensate";
        case CompensationMethod::BruteForce:
            return "bruteforce";
        case CompensationMethod::Poisson:
            return "poisson";
        case CompensationMethod::None:
            return "none";
    }
    return "?";
}

Result<CompensationMethod> compensationMethodFromString(const std::string& name) {
    if (name == "compensate") return CompensationMethod::Compensate;
    if (name == "bruteforce") return CompensationMethod::BruteForce;
    if (name == "poisson") return CompensationMethod::Poisson;
    if (name == "none") return CompensationMethod::None;
    return makeError(Errc::BadInput, "compensation method '" + name +
                                         "' is unknown (compensate, bruteforce, poisson, none)");
}

std::vector<Rgb> membraneInterpolate(const std::vector<TexelPoint>& targets,
                                     const std::vector<BoundarySample>& sources, int sweeps) {
    std::vector<Rgb> out(targets.size(), Rgb{0.f, 0.f, 0.f});
    if (targets.empty() || sources.empty()) return out;
    const TexelBox box = boundingBox(targets, sources);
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

namespace {

// Per-channel mean of (reference − colour) over the texels of the (2·radius+1)² box around
// (x, y) for which shared(xx, yy) holds: the two views compared on the same texels. False when
// no texel of the box qualifies.
template <typename Shared>
bool boxDifferenceAt(const ImageF& reference, const ImageF& colour, Shared&& shared, int radius,
                     int x, int y, float out[3]) {
    double acc[3] = {0, 0, 0};
    int n = 0;
    const int ya = std::max(0, y - radius), yb = std::min(colour.height - 1, y + radius);
    const int xa = std::max(0, x - radius), xb = std::min(colour.width - 1, x + radius);
    for (int yy = ya; yy <= yb; ++yy)
        for (int xx = xa; xx <= xb; ++xx) {
            if (!shared(xx, yy)) continue;
            ++n;
            const float* r = &reference.at(xx, yy, 0);
            const float* c = &colour.at(xx, yy, 0);
            for (int k = 0; k < 3; ++k) acc[k] += r[k] - c[k];
        }
    if (!n) return false;
    for (int k = 0; k < 3; ++k) out[k] = static_cast<float>(acc[k] / n);
    return true;
}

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
    TexelBox b{std::numeric_limits<int>::max(), std::numeric_limits<int>::max(),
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

namespace {

// A set of labels: membership of one label, and the first member in a row of labels, found
// eight labels per step (a byte equal to L is a zero byte of word ^ (L repeated), found with
// the usual carry trick).
class LabelScan {
  public:
    explicit LabelScan(const std::vector<Label>& set) {
        for (Label l : set) {
            member_[static_cast<int>(l)] = true;
            patterns_.push_back(0x0101010101010101ull * static_cast<std::uint8_t>(l));
        }
    }
    bool contains(Label l) const { return member_[static_cast<int>(l)]; }
    /// The first x in [from, to] whose label is in the set, else to + 1.
    int first(const std::uint8_t* row, int from, int to) const {
        int x = from;
        for (; x <= to && (x & 7); ++x)
            if (member_[row[x]]) return x;
        for (; x + 7 <= to; x += 8) {
            std::uint64_t word;
            std::memcpy(&word, row + x, 8);
            if (anyIn(word)) break;
        }
        for (; x <= to; ++x)
            if (member_[row[x]]) return x;
        return to + 1;
    }

  private:
    bool anyIn(std::uint64_t word) const {
        for (std::uint64_t p : patterns_) {
            const std::uint64_t v = word ^ p;
            if ((v - 0x0101010101010101ull) & ~v & 0x8080808080808080ull) return true;
        }
        return false;
    }
    bool member_[256] = {};
    std::vector<std::uint64_t> patterns_;
};

}  // namespace

CompensationStats compensateRegions(ImageF& texture, const LabelMap& labels,
                                    const CompensationPass& pass) {
    CompensationStats stats;
    if (pass.method == CompensationMethod::None || !pass.reference ||
        (!pass.referenceMask && pass.referenceLabels.empty()))
        return stats;
    const int W = labels.width, H = labels.height;
    const auto inRegion = [&](int x, int y) { return labels.at(x, y) == pass.region; };
    bool isReferenceLabel[256] = {};
    for (Label l : pass.referenceLabels) isReferenceLabel[static_cast<int>(l)] = true;
    const bool byLabel = !pass.referenceLabels.empty();
    const auto inReference = [&](int x, int y) {
        return byLabel ? isReferenceLabel[static_cast<int>(labels.at(x, y))]
                       : pass.referenceMask->at(x, y) > 0;
    };
    const LabelScan adjacent(pass.adjacent);

    // Connected components (4-connected) by row runs and union-find instead of a per-texel
    // flood fill: one scan finds the runs of region texels per row, overlapping runs of
    // consecutive rows are joined, and each component is then walked run by run. Components
    // are processed in the order of their first texel in row-major order — the order the
    // flood fill seeded them — because a compensated component can feed the visual filter of
    // a later, diagonally adjacent one.
    struct Run {
        int y, x0, x1;  // inclusive
    };
    // The runs of each band of rows in parallel, then concatenated in row order.
    std::vector<Run> runs;
    std::vector<int> rowStart(static_cast<std::size_t>(H) + 1, 0);
    {
        const int bands = std::min(threadCount(pass.threads), std::max(1, H));
        const int bandRows = (H + bands - 1) / bands;
        std::vector<std::vector<Run>> bandRuns(bands);
        parallelRows(bands, pass.threads, [&](int b0, int b1) {
            for (int b = b0; b < b1; ++b)
                for (int y = b * bandRows; y < std::min(H, (b + 1) * bandRows); ++y) {
                    // rowStart[y] relative to the band's first run for now.
                    rowStart[y] = static_cast<int>(bandRuns[b].size());
                    const Label* row = &labels.data[static_cast<std::size_t>(y) * W];
                    for (int x = 0; x < W;) {
                        if (row[x] != pass.region) {
                            ++x;
                            continue;
                        }
                        const int a = x;
                        while (x < W && row[x] == pass.region) ++x;
                        bandRuns[b].push_back({y, a, x - 1});
                    }
                }
        });
        std::size_t total = 0;
        for (const auto& r : bandRuns) total += r.size();
        runs.reserve(total);
        for (int b = 0; b < bands; ++b) {
            const int base = static_cast<int>(runs.size());
            for (int y = b * bandRows; y < std::min(H, (b + 1) * bandRows); ++y)
                rowStart[y] += base;
            runs.insert(runs.end(), bandRuns[b].begin(), bandRuns[b].end());
        }
    }
    rowStart[H] = static_cast<int>(runs.size());
    std::vector<int> parent(runs.size());
    for (std::size_t r = 0; r < runs.size(); ++r) parent[r] = static_cast<int>(r);
    const auto find = [&](int r) {
        while (parent[r] != r) r = parent[r] = parent[parent[r]];
        return r;
    };
    for (int y = 1; y < H; ++y) {
        int j = rowStart[y - 1];
        for (int r = rowStart[y]; r < rowStart[y + 1]; ++r) {
            while (j < rowStart[y] && runs[j].x1 < runs[r].x0) ++j;
            for (int k = j; k < rowStart[y] && runs[k].x0 <= runs[r].x1; ++k) {
                const int a = find(r), b = find(k);
                if (a != b) parent[std::max(a, b)] = std::min(a, b);
            }
        }
    }
    // Component ids in order of first run; runs bucketed per component (row-major kept).
    std::vector<int> component(runs.size(), -1), firstOfRoot(runs.size(), -1);
    int components = 0;
    for (std::size_t r = 0; r < runs.size(); ++r) {
        const int root = find(static_cast<int>(r));
        if (firstOfRoot[root] < 0) firstOfRoot[root] = components++;
        component[r] = firstOfRoot[root];
    }
    std::vector<int> compStart(static_cast<std::size_t>(components) + 1, 0), compRuns(runs.size());
    for (int c : component) ++compStart[c + 1];
    for (int c = 0; c < components; ++c) compStart[c + 1] += compStart[c];
    {
        std::vector<int> fill(compStart.begin(), compStart.end() - 1);
        for (std::size_t r = 0; r < runs.size(); ++r)
            compRuns[fill[component[r]]++] = static_cast<int>(r);
    }
    const auto adjacentAt = [&](int x, int y) {
        return adjacent.contains(labels.data[static_cast<std::size_t>(y) * W + x]);
    };
    const auto labelRow = [&](int y) {
        return reinterpret_cast<const std::uint8_t*>(&labels.data[static_cast<std::size_t>(y) * W]);
    };
    // d_k at a boundary texel: the wide-footprint difference over the texels both views share
    // (RobustBoundary::footprint), else — or where the box holds no shared texel — the §3.2
    // visual filters ĉ_ref − ĉ_src. False: no difference can be measured (an interior texel).
    const auto inShared = [&](int x, int y) { return inRegion(x, y) && inReference(x, y); };
    const auto boundaryDifference = [&](int x, int y, float d[3]) {
        if (pass.robust.footprint > 0 &&
            boxDifferenceAt(*pass.reference, texture, inShared, pass.robust.footprint, x, y, d))
            return true;
        float ref[3], src[3];
        if (!visualFilterAt(*pass.reference, inReference, pass.visualFilter, x, y, ref) ||
            !visualFilterAt(texture, inRegion, pass.visualFilter, x, y, src))
            return false;
        for (int c = 0; c < 3; ++c) d[c] = ref[c] - src[c];
        return true;
    };
    double sumAbs = 0;
    std::vector<std::uint8_t> mask;
    for (int comp = 0; comp < components; ++comp) {
        ++stats.regions;
        // The component's box and its interior texels as a mask over the box (1 = interior).
        TexelBox box{W, H, -1, -1};
        for (int k = compStart[comp]; k < compStart[comp + 1]; ++k) {
            const Run& run = runs[compRuns[k]];
            box.x0 = std::min(box.x0, run.x0);
            box.x1 = std::max(box.x1, run.x1);
            box.y0 = std::min(box.y0, run.y);
            box.y1 = std::max(box.y1, run.y);
        }
        const int bw = box.x1 - box.x0 + 1, bh = box.y1 - box.y0 + 1;
        mask.assign(static_cast<std::size_t>(bw) * bh, 0);
        // Boundary samples and interior mask, the component's runs in chunks on the threads
        // (the texture is only read here; every run writes its own mask texels), the chunks'
        // samples then concatenated in run order: the serial scan's order.
        const int firstRun = compStart[comp], runCount = compStart[comp + 1] - firstRun;
        constexpr int kRunsPerChunk = 256;
        const int chunks = (runCount + kRunsPerChunk - 1) / kRunsPerChunk;
        std::vector<std::vector<BoundarySample>> chunkBoundary(chunks);
        std::vector<std::size_t> chunkInterior(chunks, 0);
        const auto scanChunk = [&](int ch) {
            std::vector<BoundarySample>& out = chunkBoundary[ch];
            for (int k = firstRun + ch * kRunsPerChunk;
                 k < std::min(firstRun + runCount, firstRun + (ch + 1) * kRunsPerChunk); ++k) {
                const Run& run = runs[compRuns[k]];
                const int y = run.y;
                std::uint8_t* mrow = mask.data() + static_cast<std::size_t>(y - box.y0) * bw;
                // A run texel is on the boundary when the texel above or below it, or (at the
                // run's ends) beside it, has an adjacent label; left/right neighbours inside
                // the run are region texels. The next such texel is found by scanning the rows
                // above and below eight labels at a time; the texels before it are interior.
                const std::uint8_t* above = y > 0 ? labelRow(y - 1) : nullptr;
                const std::uint8_t* below = y + 1 < H ? labelRow(y + 1) : nullptr;
                const bool leftEnd = run.x0 > 0 && adjacentAt(run.x0 - 1, y);
                const bool rightEnd = run.x1 + 1 < W && adjacentAt(run.x1 + 1, y);
                const auto nextIn = [&](const std::uint8_t* row, int from) {
                    return row ? adjacent.first(row, from, run.x1) : run.x1 + 1;
                };
                int nextAbove = nextIn(above, run.x0), nextBelow = nextIn(below, run.x0);
                for (int x = run.x0; x <= run.x1;) {
                    int stop = std::min(nextAbove, nextBelow);
                    if (leftEnd && x == run.x0) stop = run.x0;
                    if (rightEnd) stop = std::min(stop, run.x1);
                    if (stop > x) {
                        std::memset(mrow + (x - box.x0), 1, static_cast<std::size_t>(stop - x));
                        chunkInterior[ch] += static_cast<std::size_t>(stop - x);
                    }
                    if (stop > run.x1) break;
                    BoundarySample b{stop, y, {}};
                    if (boundaryDifference(stop, y, b.d.data())) {
                        out.push_back(b);
                    } else {
                        mrow[stop - box.x0] = 1;
                        ++chunkInterior[ch];
                    }
                    x = stop + 1;
                    if (nextAbove < x) nextAbove = nextIn(above, x);
                    if (nextBelow < x) nextBelow = nextIn(below, x);
                }
            }
        };
        if (chunks > 1) {
            parallelRows(chunks, pass.threads, [&](int c0, int c1) {
                for (int ch = c0; ch < c1; ++ch) scanChunk(ch);
            });
        } else if (chunks == 1) {
            scanChunk(0);  // small components: no thread start
        }
        std::size_t interiorCount = 0;
        std::vector<BoundarySample> boundary;
        if (chunks > 0) boundary = std::move(chunkBoundary[0]);
        for (int ch = 0; ch < chunks; ++ch) {
            interiorCount += chunkInterior[ch];
            if (ch > 0)
                boundary.insert(boundary.end(), chunkBoundary[ch].begin(), chunkBoundary[ch].end());
        }
        medianAlongBoundary(boundary, pass.robust.medianRadius);
        clampToMad(boundary, pass.robust.madClamp);
        for (const auto& b : boundary)
            for (int c = 0; c < 3; ++c) sumAbs += std::abs(b.d[c]) / 3.0;
        stats.regionTexels += interiorCount + boundary.size();
        stats.boundaryTexels += boundary.size();
        if (boundary.empty()) continue;
        const bool coarse = pass.coarse > 1 && interiorCount >= kCoarseMinTexels;
        if (pass.method == CompensationMethod::Compensate && coarse) {
            coarseInverseSquareOnMask(box, bw, bh, mask, boundary, pass.coarse, pass.threads,
                                      texture);
        } else if (pass.method == CompensationMethod::Compensate) {
            // The exact fast sum straight on the mask, adding into the texture: no target list,
            // buckets or result vector (the same values as inverseSquareFast on the list).
            if (interiorCount) {
                GridTargets grid{box.x0, box.y0, bw, bh, mask, texture};
                inverseSquareCore(box, boundary, {16, pass.threads}, grid);
            }
        } else if (pass.method != CompensationMethod::None) {
            // The interior as a list, in row-major order (the order of the runs).
            std::vector<TexelPoint> interior;
            interior.reserve(interiorCount);
            for (int y = 0; y < bh; ++y)
                for (int x = 0; x < bw; ++x)
                    if (mask[static_cast<std::size_t>(y) * bw + x])
                        interior.push_back({box.x0 + x, box.y0 + y});
            std::vector<Rgb> corr;
            switch (pass.method) {
                case CompensationMethod::BruteForce:
                    corr = inverseSquareBruteForce(interior, boundary);
                    break;
                case CompensationMethod::Poisson:
                    corr = membraneInterpolate(interior, boundary);
                    break;
                case CompensationMethod::Compensate:  // on the mask, above
                case CompensationMethod::None:
                    break;
            }
            for (std::size_t i = 0; i < corr.size(); ++i)
                for (int c = 0; c < 3; ++c)
                    texture.at(interior[i].x, interior[i].y, c) += corr[i][c];
        }
        for (const auto& b : boundary)
            for (int c = 0; c < 3; ++c) texture.at(b.x, b.y, c) += b.d[c];
    }
    if (stats.boundaryTexels) stats.meanAbsBoundaryDiff = sumAbs / stats.boundaryTexels;
    return stats;
}

}  // namespace headbooth::pipeline::texture
