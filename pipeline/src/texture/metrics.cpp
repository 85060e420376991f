#include "headbooth/pipeline/texture/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/core/image_cv.h"

namespace headbooth::pipeline::texture {

namespace {
bool seen(Label l) {
    return l == Label::Front || l == Label::Profile;
}
}  // namespace

SeamStep seamStep(const ImageF& colour, const LabelMap& labels, int threads) {
    const int W = labels.width, H = labels.height, R = 3, tile = 32;
    auto sideMean = [&](int x, int y, Label l, double out[3]) {
        double n = 0;
        out[0] = out[1] = out[2] = 0;
        for (int yy = std::max(0, y - R); yy <= std::min(H - 1, y + R); ++yy) {
            const Label* lr = &labels.data[static_cast<std::size_t>(yy) * W];
            const float* cr = &colour.data[static_cast<std::size_t>(yy) * W * 3];
            for (int xx = std::max(0, x - R); xx <= std::min(W - 1, x + R); ++xx) {
                if (lr[xx] != l) continue;
                for (int c = 0; c < 3; ++c) out[c] += cr[xx * 3 + c];
                n += 1;
            }
        }
        for (int c = 0; c < 3; ++c) out[c] /= n;
    };
    struct Acc {
        double s[3] = {0, 0, 0};
        std::size_t n = 0;
    };
    const int tilesX = (W + tile - 1) / tile, tilesY = (H + tile - 1) / tile;
    std::vector<Acc> tiles(static_cast<std::size_t>(tilesX) * tilesY);
    // A pair counts in the tile of its first texel: the tile rows are independent (threads),
    // and each tile sums its pairs in row-major order whatever the split.
    parallelFor(tilesY, threads, [&](int t0, int t1) {
        for (int y = t0 * tile; y < std::min(H, t1 * tile); ++y) {
            const Label* row = &labels.data[static_cast<std::size_t>(y) * W];
            for (int x = 0; x < W; ++x) {
                const Label a = row[x];
                if (!seen(a)) continue;
                const int nb[2][2] = {{x + 1, y}, {x, y + 1}};
                // This texel's side mean once for both of its pairs.
                double ma[3];
                bool haveMa = false;
                for (const auto& q : nb) {
                    if (q[0] >= W || q[1] >= H) continue;
                    const Label b = labels.at(q[0], q[1]);
                    if (!seen(b) || b == a) continue;
                    if (!haveMa) {
                        sideMean(x, y, a, ma);
                        haveMa = true;
                    }
                    double mb[3];
                    sideMean(q[0], q[1], b, mb);
                    const double sign = a == Label::Front ? 1.0 : -1.0;
                    Acc& t = tiles[static_cast<std::size_t>(y / tile) * tilesX + x / tile];
                    for (int c = 0; c < 3; ++c) t.s[c] += sign * (ma[c] - mb[c]);
                    ++t.n;
                }
            }
        }
    });
    SeamStep out;
    double sum = 0;
    for (const Acc& t : tiles) {
        if (!t.n) continue;
        double m = 0;
        for (int c = 0; c < 3; ++c) m += std::abs(t.s[c] / t.n) / 3.0;
        sum += m * t.n;
        out.pairs += t.n;
    }
    if (out.pairs) out.step255 = 255.0 * sum / out.pairs;
    return out;
}

double detailRetention(const ImageF& result, const LabelMap& labels, const ViewTexture& front,
                       const ViewTexture& profile, int threads) {
    const int W = labels.width, H = labels.height;
    if (W < 3 || H < 3) return 0.0;
    // 3×3 sums by rows: for each row, the horizontal 3-sums of the result, front and profile
    // colours and of the "seen and this view has data" flags are kept for the rows y − 1, y,
    // y + 1 in a ring; a texel's 3×3 sum is the sum of its three row sums. The products are
    // summed in double.
    struct Row {
        std::vector<float> res, f, p;              // 3 per texel, valid for x in [1, W − 2]
        std::vector<std::uint8_t> nf, np, ff, fp;  // 3-sums of the flags; the flags
    };
    const std::size_t W3 = static_cast<std::size_t>(W) * 3;
    auto rowSums = [&](int y, Row& r) {
        const std::size_t o = static_cast<std::size_t>(y) * W;
        const float* cr = &result.data[o * 3];
        const float* cf = &front.colour.data[o * 3];
        const float* cp = &profile.colour.data[o * 3];
        // Element i of the 3-sum (i in [3, 3W − 3)) is c[i − 3] + c[i] + c[i + 3]; Eigen's
        // packet maths makes these SIMD loops whatever the compiler's vectoriser decides.
        const Eigen::Index n = static_cast<Eigen::Index>(W3) - 6;
        auto threeSum = [n](const float* c, std::vector<float>& out) {
            using Span = Eigen::Map<const Eigen::ArrayXf>;
            Eigen::Map<Eigen::ArrayXf>(out.data() + 3, n) =
                Span(c, n) + Span(c + 3, n) + Span(c + 6, n);
        };
        threeSum(cr, r.res);
        threeSum(cf, r.f);
        threeSum(cp, r.p);
        const Label* l = &labels.data[o];
        const float* wf = &front.weight.data[o];
        const float* wp = &profile.weight.data[o];
        for (int x = 0; x < W; ++x) {
            const bool s = seen(l[x]);
            r.ff[x] = s && wf[x] > 0;
            r.fp[x] = s && wp[x] > 0;
        }
        for (int x = 1; x < W - 1; ++x) {
            r.nf[x] = static_cast<std::uint8_t>(r.ff[x - 1] + r.ff[x] + r.ff[x + 1]);
            r.np[x] = static_cast<std::uint8_t>(r.fp[x - 1] + r.fp[x] + r.fp[x + 1]);
        }
    };
    // Row bands in parallel; each band sums its rows in order, the bands are added in order.
    const int bands = std::max(1, std::min(H - 2, 64));
    std::vector<double> bandRes(bands, 0.0), bandBest(bands, 0.0);
    parallelFor(bands, threads, [&](int b0, int b1) {
        Row ring[3];
        for (Row& r : ring) {
            r.res.assign(W3, 0.f);
            r.f.assign(W3, 0.f);
            r.p.assign(W3, 0.f);
            for (auto* v : {&r.nf, &r.np, &r.ff, &r.fp}) v->assign(W, 0);
        }
        for (int b = b0; b < b1; ++b) {
            const int ya = 1 + b * (H - 2) / bands, yb = 1 + (b + 1) * (H - 2) / bands;
            double eRes = 0, eBest = 0;
            if (ya < yb) {
                rowSums(ya - 1, ring[(ya - 1) % 3]);
                rowSums(ya, ring[ya % 3]);
            }
            for (int y = ya; y < yb; ++y) {
                rowSums(y + 1, ring[(y + 1) % 3]);
                const Row &ra = ring[(y + 2) % 3], &rb = ring[y % 3], &rc = ring[(y + 1) % 3];
                const std::size_t o = static_cast<std::size_t>(y) * W;
                const float* wf = &front.weight.data[o];
                const float* wp = &profile.weight.data[o];
                const float* cr = &result.data[o * 3];
                for (int x = 1; x < W - 1; ++x) {
                    const bool useFront = wf[x] >= wp[x];
                    const int n =
                        useFront ? ra.nf[x] + rb.nf[x] + rc.nf[x] : ra.np[x] + rb.np[x] + rc.np[x];
                    if (n != 9) continue;
                    const float* cb =
                        (useFront ? &front.colour.data[o * 3] : &profile.colour.data[o * 3]);
                    const std::vector<float>&sa = useFront ? ra.f : ra.p,
                          &sb = useFront ? rb.f : rb.p, &sc = useFront ? rc.f : rc.p;
                    const std::size_t i = static_cast<std::size_t>(x) * 3;
                    for (int c = 0; c < 3; ++c) {
                        const float mr = ra.res[i + c] + rb.res[i + c] + rc.res[i + c];
                        const float mb = sa[i + c] + sb[i + c] + sc[i + c];
                        const float hr = cr[i + c] - mr * (1.f / 9.f);
                        const float hb = cb[i + c] - mb * (1.f / 9.f);
                        // The part of the result's detail that is the best view's.
                        eRes += double(hr * hb);
                        eBest += double(hb * hb);
                    }
                }
            }
            bandRes[b] = eRes;
            bandBest[b] = eBest;
        }
    });
    double eRes = 0, eBest = 0;
    for (int b = 0; b < bands; ++b) eRes += bandRes[b], eBest += bandBest[b];
    return eBest > 0 ? eRes / eBest : 0.0;
}

GroundTruthScores compareToGroundTruth(const ImageF& result, const ImageF& truth,
                                       const LabelMap& labels) {
    GroundTruthScores s;
    const std::size_t N = labels.data.size();
    double rg[3] = {0, 0, 0}, gg[3] = {0, 0, 0};
    for (std::size_t i = 0; i < N; ++i) {
        if (!seen(labels.data[i])) continue;
        ++s.texels;
        for (int c = 0; c < 3; ++c) {
            rg[c] += double(result.data[i * 3 + c]) * truth.data[i * 3 + c];
            gg[c] += double(truth.data[i * 3 + c]) * truth.data[i * 3 + c];
        }
    }
    if (!s.texels) return s;
    for (int c = 0; c < 3; ++c) s.gain[c] = gg[c] > 0 ? rg[c] / gg[c] : 1.0;
    double se = 0;
    ImageF scaled = truth;
    for (std::size_t i = 0; i < N; ++i)
        for (int c = 0; c < 3; ++c) {
            scaled.data[i * 3 + c] = static_cast<float>(truth.data[i * 3 + c] * s.gain[c]);
            if (!seen(labels.data[i])) continue;
            const double r = std::clamp(result.data[i * 3 + c], 0.f, 1.f);
            const double e = r - scaled.data[i * 3 + c];
            se += e * e;
        }
    const double mse = se / (3.0 * s.texels);
    s.psnr = mse > 0 ? 10.0 * std::log10(1.0 / mse) : 99.0;

    // SSIM (Wang et al. 2004), Gaussian window σ = 1.5, C1 = (0.01)², C2 = (0.03)².
    cv::Mat X = core::wrap(const_cast<ImageF&>(result)).clone(), Y = core::wrap(scaled).clone();
    cv::min(cv::max(X, 0.0), 1.0, X);
    const cv::Size k(11, 11);
    cv::Mat mx, my, sxx, syy, sxy;
    cv::GaussianBlur(X, mx, k, 1.5);
    cv::GaussianBlur(Y, my, k, 1.5);
    cv::GaussianBlur(X.mul(X), sxx, k, 1.5);
    cv::GaussianBlur(Y.mul(Y), syy, k, 1.5);
    cv::GaussianBlur(X.mul(Y), sxy, k, 1.5);
    const double C1 = 1e-4, C2 = 9e-4;
    double sum = 0;
    std::size_t n = 0;
    const int W = labels.width;
    for (std::size_t i = 0; i < N; ++i) {
        if (!seen(labels.data[i])) continue;
        const int x = static_cast<int>(i % W), y = static_cast<int>(i / W);
        const float* pmx = mx.ptr<float>(y) + x * 3;
        const float* pmy = my.ptr<float>(y) + x * 3;
        const float* pxx = sxx.ptr<float>(y) + x * 3;
        const float* pyy = syy.ptr<float>(y) + x * 3;
        const float* pxy = sxy.ptr<float>(y) + x * 3;
        for (int c = 0; c < 3; ++c) {
            const double a = pmx[c], b = pmy[c];
            const double vx = pxx[c] - a * a, vy = pyy[c] - b * b, cxy = pxy[c] - a * b;
            sum += ((2 * a * b + C1) * (2 * cxy + C2)) / ((a * a + b * b + C1) * (vx + vy + C2));
        }
        ++n;
    }
    s.ssim = n ? sum / (3.0 * n) : 0;
    return s;
}

}  // namespace headbooth::pipeline::texture
