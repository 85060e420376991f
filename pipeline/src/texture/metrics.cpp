#include "headbooth/pipeline/texture/metrics.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/core/image_cv.h"

namespace headbooth::pipeline::texture {

namespace {
bool seen(Label l) {
    return l == Label::Front || l == Label::Profile;
}
}  // namespace

SeamStep seamStep(const ImageF& colour, const LabelMap& labels) {
    const int W = labels.width, H = labels.height, R = 3, tile = 32;
    auto sideMean = [&](int x, int y, Label l, double out[3]) {
        double n = 0;
        out[0] = out[1] = out[2] = 0;
        for (int j = -R; j <= R; ++j)
            for (int i = -R; i <= R; ++i) {
                const int xx = x + i, yy = y + j;
                if (xx < 0 || yy < 0 || xx >= W || yy >= H || labels.at(xx, yy) != l) continue;
                for (int c = 0; c < 3; ++c) out[c] += colour.at(xx, yy, c);
                n += 1;
            }
        for (int c = 0; c < 3; ++c) out[c] /= n;
    };
    struct Acc {
        double s[3] = {0, 0, 0};
        std::size_t n = 0;
    };
    std::map<int, Acc> tiles;
    SeamStep out;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const Label a = labels.at(x, y);
            if (!seen(a)) continue;
            const int nb[2][2] = {{x + 1, y}, {x, y + 1}};
            for (const auto& q : nb) {
                if (q[0] >= W || q[1] >= H) continue;
                const Label b = labels.at(q[0], q[1]);
                if (!seen(b) || b == a) continue;
                double ma[3], mb[3];
                sideMean(x, y, a, ma);
                sideMean(q[0], q[1], b, mb);
                const double sign = a == Label::Front ? 1.0 : -1.0;
                Acc& t = tiles[(y / tile) * ((W + tile - 1) / tile) + x / tile];
                for (int c = 0; c < 3; ++c) t.s[c] += sign * (ma[c] - mb[c]);
                ++t.n;
                ++out.pairs;
            }
        }
    double sum = 0;
    for (const auto& [k, t] : tiles) {
        double m = 0;
        for (int c = 0; c < 3; ++c) m += std::abs(t.s[c] / t.n) / 3.0;
        sum += m * t.n;
    }
    if (out.pairs) out.step255 = 255.0 * sum / out.pairs;
    return out;
}

double detailRetention(const ImageF& result, const LabelMap& labels, const ViewTexture& front,
                       const ViewTexture& profile, int threads) {
    const int W = labels.width, H = labels.height;
    if (W < 3 || H < 3) return 0.0;
    // 3×3 sums by rows: for each row, horizontal 3-sums of the result, front and profile colours
    // (9 values) and of the "seen and this view has data" flags (2 counts) are kept for the rows
    // y − 1, y, y + 1 in a ring; a texel's 3×3 sum is the sum of its three row sums.
    constexpr int kVals = 9, kCounts = 2;
    auto rowSums = [&](int y, std::vector<double>& v, std::vector<int>& n) {
        auto flagF = [&](int x) {
            return seen(labels.at(x, y)) && front.weight.at(x, y) > 0 ? 1 : 0;
        };
        auto flagP = [&](int x) {
            return seen(labels.at(x, y)) && profile.weight.at(x, y) > 0 ? 1 : 0;
        };
        for (int x = 1; x < W - 1; ++x) {
            double* o = &v[static_cast<std::size_t>(x) * kVals];
            for (int c = 0; c < 3; ++c) {
                o[c] = double(result.at(x - 1, y, c)) + result.at(x, y, c) + result.at(x + 1, y, c);
                o[3 + c] = double(front.colour.at(x - 1, y, c)) + front.colour.at(x, y, c) +
                           front.colour.at(x + 1, y, c);
                o[6 + c] = double(profile.colour.at(x - 1, y, c)) + profile.colour.at(x, y, c) +
                           profile.colour.at(x + 1, y, c);
            }
            n[static_cast<std::size_t>(x) * kCounts] = flagF(x - 1) + flagF(x) + flagF(x + 1);
            n[static_cast<std::size_t>(x) * kCounts + 1] = flagP(x - 1) + flagP(x) + flagP(x + 1);
        }
    };
    // Row bands in parallel; each band sums its rows in order, the bands are added in order.
    const int bands = std::max(1, std::min(H - 2, 64));
    std::vector<double> bandRes(bands, 0.0), bandBest(bands, 0.0);
    parallelRows(bands, threads, [&](int b0, int b1) {
        std::vector<double> v[3];
        std::vector<int> n[3];
        for (int k = 0; k < 3; ++k) {
            v[k].assign(static_cast<std::size_t>(W) * kVals, 0.0);
            n[k].assign(static_cast<std::size_t>(W) * kCounts, 0);
        }
        for (int b = b0; b < b1; ++b) {
            const int ya = 1 + b * (H - 2) / bands, yb = 1 + (b + 1) * (H - 2) / bands;
            double eRes = 0, eBest = 0;
            if (ya < yb) {
                rowSums(ya - 1, v[(ya - 1) % 3], n[(ya - 1) % 3]);
                rowSums(ya, v[ya % 3], n[ya % 3]);
            }
            for (int y = ya; y < yb; ++y) {
                rowSums(y + 1, v[(y + 1) % 3], n[(y + 1) % 3]);
                const std::vector<double>&va = v[(y + 2) % 3], &vb = v[y % 3], &vc = v[(y + 1) % 3];
                const std::vector<int>&na = n[(y + 2) % 3], &nb = n[y % 3], &nc = n[(y + 1) % 3];
                for (int x = 1; x < W - 1; ++x) {
                    const bool useFront = front.weight.at(x, y) >= profile.weight.at(x, y);
                    const int k = useFront ? 0 : 1;
                    const std::size_t ci = static_cast<std::size_t>(x) * kCounts + k;
                    if (na[ci] + nb[ci] + nc[ci] != 9) continue;
                    const ViewTexture& best = useFront ? front : profile;
                    const std::size_t vi = static_cast<std::size_t>(x) * kVals;
                    const int off = useFront ? 3 : 6;
                    for (int c = 0; c < 3; ++c) {
                        const double mr = va[vi + c] + vb[vi + c] + vc[vi + c];
                        const double mb = va[vi + off + c] + vb[vi + off + c] + vc[vi + off + c];
                        const double hr = result.at(x, y, c) - mr / 9.0;
                        const double hb = best.colour.at(x, y, c) - mb / 9.0;
                        eRes += hr * hb;  // the part of the result's detail that is the best view's
                        eBest += hb * hb;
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
