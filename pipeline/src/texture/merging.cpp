// Lempitsky et al. §3.2 (optimal merging lines) and §3.3 (merge with level-of-detail regions).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <mutex>
#include <utility>

#include "headbooth/pipeline/texture/filters.h"
#include "headbooth/pipeline/texture/steps.h"

namespace headbooth::pipeline::texture {

MergingLineOptions::MergingLineOptions() : visualFilter(kDefaultVisualFilter) {}

Result<std::array<Stripe, 2>> findStripes(const Plane& wf, const Plane& wp,
                                          const MergingLineOptions& o) {
    const int W = wf.width, H = wf.height;
    std::vector<int> both(W, 0), any(W, 0);
    // Column counts over row bands in parallel (integer sums: same result for any split).
    std::mutex m;
    parallelFor(H, o.threads, [&](int y0, int y1) {
        std::vector<int> b(W, 0), a(W, 0);
        for (int y = y0; y < y1; ++y)
            for (int x = 0; x < W; ++x) {
                const float f = wf.at(x, y), p = wp.at(x, y);
                a[x] += f > 0 || p > 0;
                b[x] += f >= o.stripeMinWeight && p >= o.stripeMinWeight;
            }
        std::lock_guard<std::mutex> lock(m);
        for (int x = 0; x < W; ++x) any[x] += a[x], both[x] += b[x];
    });
    std::array<Stripe, 2> s{};
    const char* names[2] = {"left (subject's right side)", "right (subject's left side)"};
    for (int side = 0; side < 2; ++side) {
        const int b = side ? W / 2 : 0, e = side ? W : W / 2;
        int lo = -1, hi = -1;
        for (int x = b; x < e; ++x)
            if (any[x] > 0 && both[x] >= o.stripeRowFraction * any[x]) {
                if (lo < 0) lo = x;
                hi = x;
            }
        if (lo < 0 || hi - lo < 2)
            return makeError(Errc::NoOverlap,
                             std::string("front and profile textures do not overlap on the ") +
                                 names[side] + " half of the atlas; check the cameras and mesh");
        s[side] = {lo, hi};
    }
    return s;
}

namespace {

using Cores = std::array<std::vector<int>, 2>;

/// The front core with `minWeight` (first) and of w_f ≥ w_p alone (second), in one walk per
/// row and side: the first holds wherever the second does, so the walk ends when the first
/// ends (both the same with minWeight 0).
std::pair<Cores, Cores> frontCores(const Plane& wf, const Plane& wp, float run, float minWeight) {
    const int W = wf.width, H = wf.height;
    std::pair<Cores, Cores> c;
    for (Cores* k : {&c.first, &c.second}) (*k)[0].assign(H, -1), (*k)[1].assign(H, -1);
    const int maxRun = std::max(1, static_cast<int>(std::lround(run * W)));
    if (run <= 0) return c;
    for (int y = 0; y < H; ++y)
        for (int side = 0; side < 2; ++side) {
            // Outwards from the centre column: left side W/2−1 → 0, right side W/2 → W−1.
            const int step = side ? 1 : -1;
            int run1 = 0, run2 = 0, last1 = -1, last2 = -1;
            for (int x = side ? W / 2 : W / 2 - 1; x >= 0 && x < W; x += step) {
                const float f = wf.at(x, y), p = wp.at(x, y);
                const bool frontAsGood = f > 0 && f >= p;
                if (run2 < maxRun) {  // the w_f ≥ w_p core still runs
                    if (frontAsGood)
                        last2 = x, run2 = 0;
                    else if (p > f)
                        ++run2;
                }
                if (frontAsGood || (minWeight > 0 && f > 0 && f >= minWeight)) {
                    last1 = x;
                    run1 = 0;
                } else if (p > f && ++run1 >= maxRun) {
                    break;
                }
            }
            c.first[side][y] = last1;
            c.second[side][y] = last2;
        }
    return c;
}

}  // namespace

std::array<std::vector<int>, 2> frontCore(const Plane& wf, const Plane& wp, float run,
                                          float minWeight) {
    return frontCores(wf, wp, run, minWeight).first;
}

Plane mergingPenalty(const ImageF& frontFiltered, const ImageF& profileFiltered, const Plane& wf,
                     const Plane& wp, const Stripe& stripe, bool profileOnLeft,
                     const MergingLineOptions& o, const std::vector<int>* core) {
    const int SW = stripe.sr - stripe.sl + 1, H = wf.height;
    Plane p(SW, H, 0.f);
    const float diffScale = o.lambda * static_cast<float>(stripe.sr - stripe.sl) * 255.f / 3.f;
    // Filtered images of the texture's width, or of the stripe's (visualFilterColumns).
    const int fOff = frontFiltered.width == SW && SW != wf.width ? stripe.sl : 0;
    const int pOff = profileFiltered.width == SW && SW != wf.width ? stripe.sl : 0;
    parallelFor(H, o.threads, [&](int y0, int y1) {
        std::vector<double> pre(SW + 1), fre(SW + 1);
        for (int y = y0; y < y1; ++y) {
            // Prefix sums of the "badness" of taking each texel from the profile / the front.
            pre[0] = fre[0] = 0;
            for (int i = 0; i < SW; ++i) {
                const float a = wp.at(stripe.sl + i, y), b = wf.at(stripe.sl + i, y);
                pre[i + 1] = pre[i] + (a <= 0 ? o.blankPenalty : 1.f - a);
                fre[i + 1] = fre[i] + (b <= 0 ? o.blankPenalty : 1.f - b);
            }
            for (int i = 0; i < SW; ++i) {
                const int x = stripe.sl + i;
                float d = 0;
                if (wf.at(x, y) > 0 && wp.at(x, y) > 0)
                    for (int c = 0; c < 3; ++c)
                        d += std::abs(frontFiltered.at(x - fOff, y, c) -
                                      profileFiltered.at(x - pOff, y, c));
                double sum;
                if (profileOnLeft)  // profile on sl..s, front on s+1..sr
                    sum = pre[i + 1] + (fre[SW] - fre[i + 1]);
                else  // front on sl..s-1, profile on s..sr
                    sum = fre[i] + (pre[SW] - pre[i]);
                // Core texels handed to the profile: left stripe x ≥ core, right x ≤ core.
                if (core && (*core)[y] >= 0) {
                    const int c = (*core)[y];
                    const int handed = profileOnLeft ? x - c + 1 : c - x + 1;
                    if (handed > 0) sum += static_cast<double>(o.blankPenalty) * handed;
                }
                p.at(i, y) = static_cast<float>(diffScale * d + sum);
            }
        }
    });
    return p;
}

std::vector<int> minimumPath(const Plane& penalty) {
    const int W = penalty.width, H = penalty.height;
    std::vector<int> path(H, 0);
    if (W == 0 || H == 0) return path;
    std::vector<double> cost(penalty.data.begin(), penalty.data.begin() + W), next(W);
    std::vector<std::int8_t> from(static_cast<std::size_t>(W) * H, 0);
    for (int y = 1; y < H; ++y) {
        for (int x = 0; x < W; ++x) {
            double best = cost[x];
            std::int8_t arg = 0;
            if (x > 0 && cost[x - 1] < best) best = cost[x - 1], arg = -1;
            if (x + 1 < W && cost[x + 1] < best) best = cost[x + 1], arg = 1;
            next[x] = best + penalty.at(x, y);
            from[static_cast<std::size_t>(y) * W + x] = arg;
        }
        std::swap(cost, next);
    }
    int x = static_cast<int>(std::min_element(cost.begin(), cost.end()) - cost.begin());
    for (int y = H - 1; y >= 0; --y) {
        path[y] = x;
        x += from[static_cast<std::size_t>(y) * W + x];
    }
    return path;
}

Result<MergingLines> findMergingLines(const ViewTexture& front, const ViewTexture& profile,
                                      const TexelSurface& surface, const MergingLineOptions& o) {
    (void)surface;
    auto stripes = findStripes(front.weight, profile.weight, o);
    if (!stripes) return stripes.error();
    MergingLines lines;
    lines.stripes = *stripes;
    auto cores = frontCores(front.weight, profile.weight, o.frontCoreRun, o.frontCoreMinWeight);
    lines.core = std::move(cores.first);
    if (o.frontCoreMinWeight > 0) {
        lines.lodCore = std::move(cores.second);
        lines.lodKeepWeight = o.frontCoreMinWeight;
    }
    // ĉ is needed inside the stripes only: stripe-wide images, no full-size buffers. The four
    // filters (2 stripes × front, profile) are independent: one per thread (each filter's own
    // passes then single-threaded; the same values for any thread count).
    // Their images are allocated here, on this thread (prepareColumnFilter: memory the next
    // run reuses instead of fresh pages).
    std::array<ImageF, 4> filtered;  // side 0 front, side 0 profile, side 1 front, side 1 profile
    std::array<FilterScratch, 4> scratch;
    for (int k = 0; k < 4; ++k) {
        const Stripe& s = lines.stripes[k / 2];
        prepareColumnFilter(k % 2 ? profile.colour : front.colour, s.sl, s.sr + 1, filtered[k],
                            scratch[k]);
    }
    parallelFor(4, o.threads, [&](int k0, int k1) {
        for (int k = k0; k < k1; ++k) {
            const Stripe& s = lines.stripes[k / 2];
            const ViewTexture& t = k % 2 ? profile : front;
            visualFilterColumns(t.colour, t.weight, o.visualFilter, s.sl, s.sr + 1, filtered[k],
                                scratch[k], 1);
        }
    });
    // The two sides' penalties and paths (the dynamic programme is sequential in y) side by
    // side, one per thread; each penalty's rows then on one thread (the same values).
    MergingLineOptions perSide = o;
    perSide.threads = 1;
    parallelFor(2, o.threads, [&](int s0, int s1) {
        for (int side = s0; side < s1; ++side) {
            const Stripe& s = lines.stripes[side];
            const ImageF& ff = filtered[2 * side];
            const ImageF& pf = filtered[2 * side + 1];
            const Plane pen =
                mergingPenalty(ff, pf, front.weight, profile.weight, s, side == 0, perSide,
                               o.frontCoreRun > 0 ? &lines.core[side] : nullptr);
            std::vector<int> path = minimumPath(pen);
            double total = 0;
            for (int y = 0; y < pen.height; ++y) {
                total += pen.at(path[y], y);
                path[y] += s.sl;
            }
            (side == 0 ? lines.left : lines.right) = std::move(path);
            (side == 0 ? lines.leftPenalty : lines.rightPenalty) = total;
        }
    });
    return lines;
}

MergeResult mergeTextures(const ViewTexture& front, const ViewTexture& profile,
                          const TexelSurface& surface, const MergingLines& lines,
                          const MergeOptions& options) {
    const int W = surface.width, H = surface.height;
    MergeResult m;
    // Both written completely below, rows in parallel (no serial zero fill of 52 MB first).
    m.colour = ImageF(W, H, 3, core::Uninitialised{});
    m.labels = LabelMap(W, H, core::Uninitialised{});
    const auto& wf = front.weight;
    const auto& wp = profile.weight;
    // Labels by the lines and, in the same pass, the level-of-detail candidates
    // T_p = {w_f < w_p} inside the front part.
    std::vector<std::uint8_t> cand(options.levelOfDetail ? static_cast<std::size_t>(W) * H : 0);
    const bool keepBand = lines.lodKeepWeight > 0 &&
                          lines.lodCore[0].size() == static_cast<std::size_t>(H) &&
                          lines.lodCore[1].size() == static_cast<std::size_t>(H);
    parallelFor(H, options.threads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y)
            for (int x = 0; x < W; ++x) {
                const std::size_t i = static_cast<std::size_t>(y) * W + x;
                if (!surface.covered[i]) {
                    m.labels.data[i] = Label::Outside;
                    continue;
                }
                const bool central = x > lines.left[y] && x < lines.right[y];
                m.labels.data[i] = central ? Label::Front : Label::Profile;
                if (central && options.levelOfDetail) {
                    // Not in the band the core's minimum weight adds beyond the w_f ≥ w_p core.
                    bool band = false;
                    if (keepBand && wf.data[i] >= lines.lodKeepWeight) {
                        const int c = lines.lodCore[x < W / 2 ? 0 : 1][y];
                        band = c >= 0 && (x < W / 2 ? x < c : x > c);
                    }
                    cand[i] = !band && wf.data[i] < wp.data[i];
                }
            }
    });
    if (options.levelOfDetail) {
        // T_p as 4-connected components.
        std::vector<int> comp;
        std::vector<std::array<int, 2>> stack;  // coordinates: no division per texel
        for (std::size_t s = 0; s < cand.size(); ++s) {
            // Candidates are sparse: skip 8 zero bytes at a time.
            if ((s & 7) == 0 && s + 8 <= cand.size()) {
                std::uint64_t word;
                std::memcpy(&word, &cand[s], 8);
                if (word == 0) {
                    s += 7;
                    continue;
                }
            }
            if (cand[s] != 1) continue;
            comp.clear();
            stack.assign(1, {static_cast<int>(s % W), static_cast<int>(s / W)});
            cand[s] = 2;
            bool frontBlank = false;
            while (!stack.empty()) {
                const auto [x, y] = stack.back();
                stack.pop_back();
                const int i = y * W + x;
                comp.push_back(i);
                if (wf.data[i] <= 0) frontBlank = true;
                const int nb[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
                for (const auto& q : nb) {
                    if (q[0] < 0 || q[1] < 0 || q[0] >= W || q[1] >= H) continue;
                    const int j = q[1] * W + q[0];
                    if (cand[j] == 1) {
                        cand[j] = 2;
                        stack.push_back({q[0], q[1]});
                    }
                }
            }
            if (static_cast<int>(comp.size()) < options.minLodRegion && !frontBlank) continue;
            ++m.lodRegions;
            m.lodTexels += comp.size();
            for (int i : comp) m.labels.data[i] = Label::Profile;
        }
    }
    // Data availability: a chosen source without data gives way to the other one.
    parallelFor(H, options.threads, [&](int y0, int y1) {
        const std::size_t b = static_cast<std::size_t>(y0) * W,
                          e = static_cast<std::size_t>(y1) * W;
        for (std::size_t i = b; i < e; ++i) {
            Label& l = m.labels.data[i];
            float* dst = &m.colour.data[i * 3];
            if (l == Label::Outside) {
                dst[0] = dst[1] = dst[2] = 0.f;
                continue;
            }
            if (l == Label::Front && wf.data[i] <= 0)
                l = wp.data[i] > 0 ? Label::Profile : Label::Blank;
            if (l == Label::Profile && wp.data[i] <= 0)
                l = wf.data[i] > 0 ? Label::Front : Label::Blank;
            const ImageF* src = l == Label::Front
                                    ? &front.colour
                                    : (l == Label::Profile ? &profile.colour : nullptr);
            for (int c = 0; c < 3; ++c) dst[c] = src ? src->data[i * 3 + c] : 0.f;
        }
    });
    return m;
}

}  // namespace headbooth::pipeline::texture
