// Boundary compensation of the texture's regions: connected components of a label, their
// boundary differences (§3.2 visual filters or the wide footprint) and the correction of their
// interior by the chosen method.
#include "headbooth/pipeline/texture/compensation.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "headbooth/pipeline/texture/filters.h"
#include "compensation_internal.h"

namespace headbooth::pipeline::texture {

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
    return makeError("InvalidArgument", "compensation method '" + name +
                                            "' is unknown (compensate, bruteforce, poisson, none)");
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
        detail::TexelBox box{W, H, -1, -1};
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
            detail::coarseInverseSquareOnMask(box, bw, bh, mask, boundary, pass.coarse,
                                              pass.threads, texture);
        } else if (pass.method == CompensationMethod::Compensate) {
            // The exact fast sum straight on the mask, adding into the texture: no target list,
            // buckets or result vector (the same values as inverseSquareFast on the list).
            if (interiorCount)
                detail::inverseSquareOnMask(box, bw, bh, mask, boundary, pass.threads, texture);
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
