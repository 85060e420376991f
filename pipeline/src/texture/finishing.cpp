// Blank filling (Lempitsky et al. §3.6), multiband alternative (§3.4), normal map (Kán §3.3),
// baselines.
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/core/image_cv.h"
#include "headbooth/pipeline/core/normal_map.h"
#include "headbooth/pipeline/texture/compensation.h"
#include "headbooth/pipeline/texture/filters.h"
#include "headbooth/pipeline/texture/steps.h"
#include "lanes.h"

namespace headbooth::pipeline::texture {

namespace {

// `valid(i)` is true where texel i (row-major) holds a value.
template <typename Valid>
void pushPullFillImpl(ImageF& colour, const Valid& valid, int threads) {
    // Mask-weighted pyramid down ("push"), then fill the holes of each level from the coarser
    // level ("pull"). Smooth, fast hole filling used where the values only must not be black.
    // The finest level is `colour` itself (masked on the fly, filled in place at the end):
    // no full-size copy of the colours and the mask.
    const int C = colour.channels;
    const int W = colour.width, H = colour.height;
    const auto mask = [&](std::size_t i) { return valid(i) ? 1.f : 0.f; };
    if (W <= 1 && H <= 1) {
        for (std::size_t i = 0; i < static_cast<std::size_t>(W) * H; ++i)
            for (int c = 0; c < C; ++c) colour.data[i * C + c] *= mask(i);
        return;
    }
    struct Lvl {
        int w, h;
        std::vector<float> c, m;
    };
    const auto normalise = [C, threads](Lvl& g) {
        parallelFor(g.h, g.h >= 256 ? threads : 1, [&](int y0, int y1) {
            for (std::size_t j = static_cast<std::size_t>(y0) * g.w;
                 j < static_cast<std::size_t>(y1) * g.w; ++j)
                if (g.m[j] > 0) {
                    for (int c = 0; c < C; ++c) g.c[j * C + c] /= g.m[j];
                    g.m[j] = 1.f;
                }
        });
    };
    std::vector<Lvl> pyr(1);  // pyr[k] is level k + 1
    {
        Lvl& g = pyr[0];
        g.w = (W + 1) / 2;
        g.h = (H + 1) / 2;
        g.c.assign(static_cast<std::size_t>(g.w) * g.h * C, 0.f);
        g.m.assign(static_cast<std::size_t>(g.w) * g.h, 0.f);
        // Rows of level 1 in parallel; each output texel sums its 2×2 inputs in the same order
        // as a serial row-major scan.
        parallelFor(g.h, threads, [&](int j0, int j1) {
            for (int y = 2 * j0; y < std::min(H, 2 * j1); ++y)
                for (int x = 0; x < W; ++x) {
                    const std::size_t i = static_cast<std::size_t>(y) * W + x;
                    const std::size_t j = static_cast<std::size_t>(y / 2) * g.w + x / 2;
                    const float m = mask(i);
                    g.m[j] += m;
                    for (int c = 0; c < C; ++c) g.c[j * C + c] += colour.data[i * C + c] * m;
                }
        });
        normalise(g);
    }
    while (pyr.back().w > 1 || pyr.back().h > 1) {
        const Lvl& f = pyr.back();
        Lvl g;
        g.w = (f.w + 1) / 2;
        g.h = (f.h + 1) / 2;
        g.c.assign(static_cast<std::size_t>(g.w) * g.h * C, 0.f);
        g.m.assign(static_cast<std::size_t>(g.w) * g.h, 0.f);
        // Rows of the coarser level in parallel on the large levels (same sums, same order).
        parallelFor(g.h, g.h >= 256 ? threads : 1, [&](int j0, int j1) {
            for (int y = 2 * j0; y < std::min(f.h, 2 * j1); ++y)
                for (int x = 0; x < f.w; ++x) {
                    const std::size_t i = static_cast<std::size_t>(y) * f.w + x;
                    const std::size_t j = static_cast<std::size_t>(y / 2) * g.w + x / 2;
                    g.m[j] += f.m[i];
                    for (int c = 0; c < C; ++c) g.c[j * C + c] += f.c[i * C + c];
                }
        });
        normalise(g);
        pyr.push_back(std::move(g));
    }
    for (int l = static_cast<int>(pyr.size()) - 2; l >= 0; --l) {
        Lvl& f = pyr[l];
        const Lvl& g = pyr[l + 1];
        parallelFor(f.h, f.h >= 256 ? threads : 1, [&](int y0, int y1) {
            for (int y = y0; y < y1; ++y)
                for (int x = 0; x < f.w; ++x) {
                    const std::size_t i = static_cast<std::size_t>(y) * f.w + x;
                    if (f.m[i] > 0) continue;
                    const std::size_t j = static_cast<std::size_t>(y / 2) * g.w + x / 2;
                    for (int c = 0; c < C; ++c) f.c[i * C + c] = g.c[j * C + c];
                    f.m[i] = 1.f;
                }
        });
    }
    const Lvl& g = pyr[0];
    parallelFor(H, threads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y)
            for (int x = 0; x < W; ++x) {
                const std::size_t i = static_cast<std::size_t>(y) * W + x;
                if (valid(i)) continue;
                const std::size_t j = static_cast<std::size_t>(y / 2) * g.w + x / 2;
                for (int c = 0; c < C; ++c) colour.data[i * C + c] = g.c[j * C + c];
            }
    });
}

}  // namespace

void pushPullFill(ImageF& colour, const Plane& valid, int threads) {
    pushPullFillImpl(
        colour, [&](std::size_t i) { return valid.data[i] > 0; }, threads);
}

BlankFillStats fillBlanks(ImageF& colour, LabelMap& labels, const BlankFillOptions& o,
                          const std::array<float, 9>& v) {
    BlankFillStats st;
    const int W = labels.width, H = labels.height;
    // Default colour on the blank texels, rows in parallel (integer counts: any split).
    std::atomic<std::size_t> blank{0};
    parallelFor(H, o.threads, [&](int y0, int y1) {
        std::size_t n = 0;
        for (std::size_t i = static_cast<std::size_t>(y0) * W; i < static_cast<std::size_t>(y1) * W;
             ++i)
            if (labels.data[i] == Label::Blank) {
                ++n;
                for (int c = 0; c < 3; ++c) colour.data[i * 3 + c] = o.defaultColour[c];
            }
        blank += n;
    });
    st.blankTexels = blank;
    if (st.blankTexels && o.compensate) {
        CompensationPass pass;
        pass.region = Label::Blank;
        pass.adjacent = {Label::Front, Label::Profile};
        // The reference is the known texels' colours (unchanged by this pass, which only
        // writes blank texels); ĉ_ref at a blank boundary texel uses its known neighbours.
        pass.reference = &colour;
        pass.referenceLabels = {Label::Front, Label::Profile};
        pass.visualFilter = v;
        pass.threads = o.threads;
        pass.coarse = o.coarse;
        st.regions = compensateRegions(colour, labels, pass).regions;
    }
    if (o.backSeamBand > 0)
        closeBackSeam(colour, labels,
                      std::max(1, static_cast<int>(std::lround(o.backSeamBand * W))), o.threads);
    if (o.bleed > 0)
        pushPullFillImpl(
            colour, [&](std::size_t i) { return labels.data[i] != Label::Outside; }, o.threads);
    return st;
}

void closeBackSeam(ImageF& colour, const LabelMap& labels, int band, int threads) {
    const int W = labels.width, H = labels.height;
    constexpr int kEdge = 3;  // columns averaged on each side
    if (W < 2 * (band + kEdge) || H == 0) return;
    auto covered = [&](int x, int y) { return labels.at(x, y) != Label::Outside; };
    // The step per row where both edges are covered.
    std::vector<std::array<float, 3>> step(H, {0.f, 0.f, 0.f});
    std::vector<char> valid(H, 0);
    for (int y = 0; y < H; ++y) {
        bool ok = true;
        for (int k = 0; k < kEdge; ++k) ok = ok && covered(k, y) && covered(W - 1 - k, y);
        if (!ok) continue;
        valid[y] = 1;
        for (int c = 0; c < 3; ++c) {
            float left = 0, right = 0;
            for (int k = 0; k < kEdge; ++k) {
                left += colour.at(k, y, c);
                right += colour.at(W - 1 - k, y, c);
            }
            step[y][c] = (right - left) / kEdge;
        }
    }
    // Smoothed over rows (valid rows only): a noisy row must not streak the band.
    const int r = std::max(1, band / 4);
    std::vector<std::array<float, 3>> d(H, {0.f, 0.f, 0.f});
    for (int y = 0; y < H; ++y) {
        if (!valid[y]) continue;
        std::array<double, 3> sum{0, 0, 0};
        int n = 0;
        for (int yy = std::max(0, y - r); yy <= std::min(H - 1, y + r); ++yy)
            if (valid[yy]) {
                ++n;
                for (int c = 0; c < 3; ++c) sum[c] += step[yy][c];
            }
        for (int c = 0; c < 3; ++c) d[y][c] = static_cast<float>(sum[c] / n);
    }
    std::vector<float> fade(band);
    for (int x = 0; x < band; ++x) {
        const float t = static_cast<float>(x) / band;
        fade[x] = 1.f - t * t * (3.f - 2.f * t);
    }
    parallelFor(H, threads, [&](int y0, int y1) {
        for (int y = y0; y < y1; ++y) {
            if (!valid[y]) continue;
            for (int x = 0; x < band; ++x)
                for (int c = 0; c < 3; ++c) {
                    const float half = 0.5f * d[y][c] * fade[x];
                    if (covered(x, y)) colour.at(x, y, c) += half;
                    if (covered(W - 1 - x, y)) colour.at(W - 1 - x, y, c) -= half;
                }
        }
    });
}

ImageF multibandBlend(const ViewTexture& front, const ViewTexture& profile,
                      const MergeResult& merge, int levels) {
    const int W = front.colour.width, H = front.colour.height;
    ImageF f = front.colour, p = profile.colour;
    Plane fv(W, H), pv(W, H);
    for (std::size_t i = 0; i < fv.size(); ++i) {
        fv.data[i] = front.weight.data[i] > 0 ? 1.f : 0.f;
        pv.data[i] = profile.weight.data[i] > 0 ? 1.f : 0.f;
    }
    pushPullFill(f, fv);
    pushPullFill(p, pv);
    cv::Mat F = core::wrap(f), P = core::wrap(p);
    cv::Mat M(H, W, CV_32FC1);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            // Lempitsky et al. §3.4: the Gaussian layers are blended with the texel weights (front
            // share w_f / (w_f + w_p)) instead of a binary region mask.
            const float a = front.weight.at(x, y), b = profile.weight.at(x, y);
            M.at<float>(y, x) = (a + b) > 0 ? a / (a + b) : 0.5f;
        }
    std::vector<cv::Mat> gf{F}, gp{P}, gm{M};
    for (int l = 1; l < levels; ++l) {
        cv::Mat a, b, c;
        cv::pyrDown(gf.back(), a);
        cv::pyrDown(gp.back(), b);
        cv::pyrDown(gm.back(), c);
        gf.push_back(a);
        gp.push_back(b);
        gm.push_back(c);
    }
    cv::Mat out;
    for (int l = levels - 1; l >= 0; --l) {
        // Fresh matrices: assigning an expression to a header of gf[l] would overwrite it.
        cv::Mat lf, lp;
        if (l < levels - 1) {
            cv::Mat uf, up;
            cv::pyrUp(gf[l + 1], uf, gf[l].size());
            cv::pyrUp(gp[l + 1], up, gp[l].size());
            cv::subtract(gf[l], uf, lf);
            cv::subtract(gp[l], up, lp);
        } else {
            lf = gf[l].clone();
            lp = gp[l].clone();
        }
        cv::Mat m3;
        cv::cvtColor(gm[l], m3, cv::COLOR_GRAY2BGR);
        cv::Mat one = cv::Mat(m3.size(), m3.type(), cv::Scalar::all(1.0));
        cv::Mat band = lf.mul(m3) + lp.mul(one - m3);
        if (out.empty()) {
            out = band;
        } else {
            cv::Mat up;
            cv::pyrUp(out, up, band.size());
            out = up + band;
        }
    }
    ImageF res(W, H, 3);
    std::memcpy(res.data.data(), out.ptr<float>(), res.data.size() * sizeof(float));
    // Keep merged colours where only one source exists, zero outside the layout.
    for (std::size_t i = 0; i < fv.size(); ++i) {
        const Label l = merge.labels.data[i];
        if (l == Label::Outside || l == Label::Blank)
            for (int c = 0; c < 3; ++c) res.data[i * 3 + c] = merge.colour.data[i * 3 + c];
    }
    return res;
}

namespace {

// Rec. 601 grey (0..255) of row y as height; `clamp`: of the colours clamped to 0..1.
void greyRow(const ImageF& colour, int y, bool clamp, float* g) {
    const int W = colour.width;
    const float* c = &colour.data[static_cast<std::size_t>(y) * W * 3];
    for (int x = 0; x < W; ++x) {
        float r = c[3 * x], gr = c[3 * x + 1], b = c[3 * x + 2];
        if (clamp) {
            r = std::clamp(r, 0.f, 1.f);
            gr = std::clamp(gr, 0.f, 1.f);
            b = std::clamp(b, 0.f, 1.f);
        }
        g[x] = 255.f * (0.299f * r + 0.587f * gr + 0.114f * b);
    }
}

// Clamps n colour values to 0..1 in place and writes their toByte values to `bytes`.
void clampToBytes(float* values, std::size_t n, std::uint8_t* bytes) {
    using namespace lanes;
    std::size_t i = 0;
    for (; i + 4 <= n; i += 4) {
        const V4f v = clamp01(load(values + i));
        store(values + i, v);
        const V4b b = bytesOfUnit(v);
        std::memcpy(bytes + i, &b, sizeof b);
    }
    for (; i < n; ++i) {
        values[i] = std::clamp(values[i], 0.f, 1.f);
        bytes[i] = toByte(values[i]);
    }
}

}  // namespace

Image8 normalMap(const ImageF& colour, float heightScale, int threads) {
    const int W = colour.width, H = colour.height;
    // One row of heights at a time (each thread keeps the row above its current one): no
    // full-size height buffer, each texel's grey evaluated once per thread.
    Image8 out(W, H, 3);
    parallelFor(H, threads, [&](int y0, int y1) {
        std::vector<float> cur(W), up(W);
        if (y0 > 0) greyRow(colour, y0 - 1, false, up.data());
        for (int y = y0; y < y1; ++y) {
            greyRow(colour, y, false, cur.data());
            const float* hvRow = y > 0 ? up.data() : cur.data();  // +v neighbour: row above
            core::normalMapRow(cur.data(), hvRow, W, heightScale,
                               &out.data[static_cast<std::size_t>(y) * W * 3]);
            std::swap(cur, up);
        }
    });
    return out;
}

std::pair<Image8, Image8> clampedTextureAndNormals(ImageF& colour, float heightScale, int threads) {
    const int W = colour.width, H = colour.height;
    // Every byte of both is written below.
    std::pair<Image8, Image8> out{Image8(W, H, 3, core::Uninitialised{}),
                                  Image8(W, H, 3, core::Uninitialised{})};
    Image8& texture = out.first;
    if (H == 0) return out;
    // One band of rows per thread; the row above each band is another band's, which that
    // thread clamps in place meanwhile: its heights are taken here first (clamped on the fly).
    const int bands = std::min(threadCount(threads), H);
    const int bandRows = (H + bands - 1) / bands;
    std::vector<std::vector<float>> above(bands, std::vector<float>(W));
    for (int b = 1; b < bands; ++b)
        if (b * bandRows < H) greyRow(colour, b * bandRows - 1, true, above[b].data());
    parallelFor(bands, threads, [&](int b0, int b1) {
        std::vector<float> cur(W), up(W);
        for (int b = b0; b < b1; ++b) {
            const int y0 = b * bandRows, y1 = std::min(H, y0 + bandRows);
            if (y0 > 0) std::swap(up, above[b]);
            for (int y = y0; y < y1; ++y) {
                const std::size_t rb = static_cast<std::size_t>(y) * W * 3;
                clampToBytes(&colour.data[rb], static_cast<std::size_t>(W) * 3, &texture.data[rb]);
                greyRow(colour, y, false, cur.data());
                const float* hvRow = y > 0 ? up.data() : cur.data();  // +v neighbour: row above
                core::normalMapRow(cur.data(), hvRow, W, heightScale, &out.second.data[rb]);
                std::swap(cur, up);
            }
        }
    });
    return out;
}

ImageF seed2Baseline(const ViewTexture& front, const ViewTexture& profile, int jointLeft,
                     int jointRight, int blendTexels, LabelMap* labels) {
    const int W = front.colour.width, H = front.colour.height;
    ImageF out(W, H, 3);
    if (labels) *labels = LabelMap(W, H, Label::Outside);
    const float b = static_cast<float>(std::max(1, blendTexels));
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const std::size_t i = static_cast<std::size_t>(y) * W + x;
            const float wf = front.weight.data[i], wp = profile.weight.data[i];
            float a = std::min(std::clamp((x - (jointLeft - b / 2)) / b, 0.f, 1.f),
                               std::clamp(((jointRight + b / 2) - x) / b, 0.f, 1.f));
            if (wf <= 0 && wp <= 0) {
                continue;
            }
            if (wf <= 0) a = 0;
            if (wp <= 0) a = 1;
            for (int c = 0; c < 3; ++c)
                out.data[i * 3 + c] =
                    a * front.colour.data[i * 3 + c] + (1 - a) * profile.colour.data[i * 3 + c];
            if (labels) labels->data[i] = a >= 0.5f ? Label::Front : Label::Profile;
        }
    if (labels)
        for (std::size_t i = 0; i < labels->data.size(); ++i)
            if (labels->data[i] == Label::Outside &&
                (front.weight.data[i] > 0 || profile.weight.data[i] > 0))
                labels->data[i] = Label::Front;
    return out;
}

ImageF weightedBaseline(const std::vector<const ViewTexture*>& views, LabelMap* labels) {
    const int W = views.front()->colour.width, H = views.front()->colour.height;
    ImageF out(W, H, 3);
    if (labels) *labels = LabelMap(W, H, Label::Outside);
    for (std::size_t i = 0; i < static_cast<std::size_t>(W) * H; ++i) {
        float acc[3] = {0, 0, 0}, ws = 0, best = 0;
        std::size_t arg = 0;
        for (std::size_t v = 0; v < views.size(); ++v) {
            const float w = views[v]->weight.data[i];
            if (w <= 0) continue;
            ws += w;
            for (int c = 0; c < 3; ++c) acc[c] += w * views[v]->colour.data[i * 3 + c];
            if (w > best) best = w, arg = v;
        }
        if (ws <= 0) continue;
        for (int c = 0; c < 3; ++c) out.data[i * 3 + c] = acc[c] / ws;
        if (labels) labels->data[i] = arg == 0 ? Label::Front : Label::Profile;
    }
    return out;
}

}  // namespace headbooth::pipeline::texture
