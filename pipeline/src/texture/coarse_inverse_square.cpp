// Boundary compensation: the inverse-square sum on a coarse grid of cells, interpolated to the
// texels (coarseInverseSquare, compensation.h), for targets given as a list or as a mask.
#include "headbooth/pipeline/texture/compensation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "compensation_internal.h"

namespace headbooth::pipeline::texture {

using detail::TexelBox;

namespace {

// The cells of coarseInverseSquare over a box: f×f texels each, cell (i, j) standing for its
// centre texel position. A source cell holds the mean difference of its boundary texels (one
// coarse source each); solve() evaluates the exact sum at the centres of the target cells, and
// at() interpolates bilinearly between the centres of the (up to) four nearest cells that hold
// a value. Coordinates are relative to the box's origin.
class CoarseField {
  public:
    CoarseField(const TexelBox& box, const std::vector<BoundarySample>& sources, int f)
        : f_(f), cw_((box.x1 - box.x0) / f + 1), ch_((box.y1 - box.y0) / f + 1) {
        // Cells of power-of-two size: shifts instead of divisions per texel.
        for (int k = 0; k < 16; ++k)
            if ((1 << k) == f) shift_ = k;
        const std::size_t nc = static_cast<std::size_t>(cw_) * ch_;
        state_.assign(nc, kNone);
        value_.assign(nc * 3, 0.f);
        std::vector<int> count(nc, 0);
        for (const auto& s : sources) {
            const std::size_t c = index(cell(s.x - box.x0), cell(s.y - box.y0));
            state_[c] = kSource;
            ++count[c];
            for (int k = 0; k < 3; ++k) value_[c * 3 + k] += s.d[k];
        }
        for (std::size_t c = 0; c < nc; ++c)
            if (count[c]) {
                BoundarySample b{static_cast<int>(c % cw_), static_cast<int>(c / cw_), {}};
                for (int k = 0; k < 3; ++k) b.d[k] = value_[c * 3 + k] /= count[c];
                sources_.push_back(b);
            }
    }

    /// The cell coordinate of a texel coordinate.
    int cell(int v) const { return shift_ >= 0 ? v >> shift_ : v / f_; }
    std::size_t index(int i, int j) const { return static_cast<std::size_t>(j) * cw_ + i; }

    /// Makes cell c a target cell unless it is a source cell.
    void markTarget(std::size_t c) {
        if (state_[c] == kNone) state_[c] = kTarget;
    }

    /// The formula on the coarse grid (source cells keep their own mean difference: the field's
    /// limit at a source), and the interpolation weights, which depend only on the texel's
    /// offset in its cell (tabulated per offset).
    void solve(int threads) {
        std::vector<TexelPoint> targets;
        std::vector<std::uint32_t> targetCell;
        for (std::size_t c = 0; c < state_.size(); ++c)
            if (state_[c] == kTarget) {
                targets.push_back({static_cast<int>(c % cw_), static_cast<int>(c / cw_)});
                targetCell.push_back(static_cast<std::uint32_t>(c));
            }
        // Each target's value depends only on its position, not on the order of the list.
        const std::vector<Rgb> coarse = inverseSquareFast(targets, sources_, {16, threads});
        for (std::size_t q = 0; q < coarse.size(); ++q)
            for (int k = 0; k < 3; ++k) value_[targetCell[q] * 3 + k] = coarse[q][k];
        taps_.resize(static_cast<std::size_t>(f_) * f_);
        for (int oy = 0; oy < f_; ++oy)
            for (int ox = 0; ox < f_; ++ox) {
                const float cx = (ox - 0.5f * (f_ - 1)) / f_, cy = (oy - 0.5f * (f_ - 1)) / f_;
                const int i0 = static_cast<int>(std::floor(cx)),
                          j0 = static_cast<int>(std::floor(cy));
                taps_[oy * f_ + ox] = {i0, j0, cx - i0, cy - j0};
            }
    }

    /// The interpolated field at texel (x, y); false where no cell around it holds a value.
    /// The texel's own cell is always one of the four.
    bool at(int x, int y, float out[3]) const {
        const int ci0 = cell(x), cj0 = cell(y);
        const Tap& tp = taps_[(y - cj0 * f_) * f_ + (x - ci0 * f_)];
        float acc[3] = {0, 0, 0}, ws = 0;
        for (int dj = 0; dj <= 1; ++dj)
            for (int di = 0; di <= 1; ++di) {
                const int ci = ci0 + tp.di + di, cj = cj0 + tp.dj + dj;
                if (ci < 0 || cj < 0 || ci >= cw_ || cj >= ch_) continue;
                const std::size_t c = index(ci, cj);
                if (!state_[c]) continue;
                const float w = (di ? tp.ax : 1.f - tp.ax) * (dj ? tp.ay : 1.f - tp.ay);
                if (w <= 0) continue;
                ws += w;
                for (int k = 0; k < 3; ++k) acc[k] += w * value_[c * 3 + k];
            }
        if (!(ws > 0)) return false;
        for (int k = 0; k < 3; ++k) out[k] = acc[k] / ws;
        return true;
    }

  private:
    static constexpr std::uint8_t kNone = 0, kTarget = 1, kSource = 2;
    struct Tap {
        int di, dj;  // cell offset of the top-left of the four cells
        float ax, ay;
    };
    int f_, cw_, ch_;
    int shift_ = -1;
    std::vector<std::uint8_t> state_;
    std::vector<float> value_;  // 3 per cell
    std::vector<BoundarySample> sources_;
    std::vector<Tap> taps_;
};

}  // namespace

std::vector<Rgb> coarseInverseSquare(const std::vector<TexelPoint>& targets,
                                     const std::vector<BoundarySample>& sources, int factor,
                                     int threads) {
    std::vector<Rgb> out(targets.size(), Rgb{0.f, 0.f, 0.f});
    if (targets.empty() || sources.empty()) return out;
    const int f = std::max(1, factor);
    if (f == 1) return inverseSquareFast(targets, sources, {16, threads});
    const TexelBox box = detail::boundingBox(targets, sources);
    CoarseField field(box, sources, f);
    for (const TexelPoint& t : targets)
        field.markTarget(field.index(field.cell(t.x - box.x0), field.cell(t.y - box.y0)));
    field.solve(threads);
    parallelRows(static_cast<int>((targets.size() + 4095) / 4096), threads, [&](int b, int e) {
        const std::size_t ib = static_cast<std::size_t>(b) * 4096,
                          ie = std::min(targets.size(), static_cast<std::size_t>(e) * 4096);
        for (std::size_t i = ib; i < ie; ++i) {
            float v[3];
            if (field.at(targets[i].x - box.x0, targets[i].y - box.y0, v))
                for (int k = 0; k < 3; ++k) out[i][k] = v[k];
        }
    });
    return out;
}

void detail::coarseInverseSquareOnMask(const TexelBox& box, int bw, int bh,
                                       const std::vector<std::uint8_t>& mask,
                                       const std::vector<BoundarySample>& sources, int f,
                                       int threads, ImageF& texture) {
    CoarseField field(box, sources, f);
    for (int y = 0; y < bh; ++y) {
        const std::uint8_t* row = &mask[static_cast<std::size_t>(y) * bw];
        const std::size_t cellRow = field.index(0, field.cell(y));
        for (int x = 0; x < bw; ++x)
            if (row[x]) field.markTarget(cellRow + field.cell(x));
    }
    field.solve(threads);
    parallelRows(bh, threads, [&](int r0, int r1) {
        for (int y = r0; y < r1; ++y) {
            const std::uint8_t* row = &mask[static_cast<std::size_t>(y) * bw];
            for (int x = 0; x < bw; ++x) {
                float v[3];
                if (!row[x] || !field.at(x, y, v)) continue;
                float* t = &texture.at(box.x0 + x, box.y0 + y, 0);
                for (int k = 0; k < 3; ++k) t[k] += v[k];
            }
        }
    });
}

}  // namespace headbooth::pipeline::texture
