// Generation of the built-in head mesh from the implicit field of head_field.cpp.
//
// Layout (docs/architecture.md §3): a (column, ring) grid. Column j lies in the half-plane of
// azimuth θ_j = atan2(X, Z), so u = 0.5 + θ/2π holds exactly; columns are denser on the face. Every
// vertex is where a ray from a centre C on the Y axis, in that half-plane, leaves the head
// (outermost crossing of F = 0), so the surface is sampled exactly and the UV grid is biunique
// by construction. Rings above the chin share polar angles φ (rows of "latitude" about C, denser
// on the face); the lowest rings cover the submental region and neck per column at equal arc
// length, the last ring lying exactly on the flat neck cut. The crown is a pole with one
// duplicate vertex per column (spherical cap, v = 1). The back seam (u = 0/1) duplicates its
// column. Columns of negative X are exact mirror copies of positive ones (u' = 1 − u).

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "head_field.h"
#include "head_generator.h"
#include "headbooth/parallel.h"

namespace headbooth::pipeline::model::detail {

namespace {

// Rays start on the Y axis at (0, centreY(φ), 0): at y = −10 for the upper head, moving down to
// y = −60 for the lower face, so that rays cross the lip–chin and chin–neck slopes steeply
// rather than grazing them. Rays of increasing φ start lower and point lower, so they never
// cross each other inside a meridian half-plane.
constexpr double kCentreY = -10.0;
constexpr double kLowCentreY = -60.0;
double centreY(double phi) {
    const double t = std::clamp(
        (phi - 95.0 * std::numbers::pi / 180) / (35.0 * std::numbers::pi / 180), 0.0, 1.0);
    return kCentreY + (kLowCentreY - kCentreY) * t * t * (3 - 2 * t);
}
constexpr double kRayStart = 260.0;  ///< all of the head lies within this distance of C
constexpr double kPi = std::numbers::pi;

// Outermost crossing of F = 0 along o + r·d (|d| = 1), marching inwards from rMax.
double outermostHit(const V3& o, const V3& d, double rMax) {
    double r = rMax, prev = rMax;
    double f = headField(o + r * d);
    while (f >= 0 && r > 0) {
        prev = r;
        // F is only a rough distance bound near thin subtractions (mouth slit, nostrils):
        // take short steps once near the head.
        r = std::max(0.0, r - std::clamp(0.5 * f, 0.05, r > 150 ? 8.0 : 1.0));
        f = headField(o + r * d);
    }
    double lo = r, hi = prev;  // F(lo) < 0 ≤ F(hi)
    for (int i = 0; i < 40; ++i) {
        const double mid = 0.5 * (lo + hi);
        (headField(o + mid * d) < 0 ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

V3 meridianDir(double theta, double phi) {
    return {std::sin(phi) * std::sin(theta), std::cos(phi), std::sin(phi) * std::cos(theta)};
}

V3 hitAt(double theta, double phi) {
    const V3 c(0, centreY(phi), 0);
    const V3 d = meridianDir(theta, phi);
    return c + outermostHit(c, d, kRayStart) * d;
}

// Column azimuths: θ = π·g(s), s ∈ [−1, 1], g odd with g'(0) small (dense on the face).
double columnTheta(int j, int n) {
    const double s = 2.0 * j / n - 1.0;
    const double a = 0.42;
    return kPi * s * (a + (1.0 - a) * s * s);
}

double smoothBump(double x, double a, double b, double ramp) {
    auto step = [](double t) {
        t = std::clamp(t, 0.0, 1.0);
        return t * t * (3 - 2 * t);
    };
    return step((x - a) / ramp) * (1.0 - step((x - b) / ramp));
}

// Polar angles of the shared rings, from the pole (0) to phiB: equal steps of arc length
// (averaged over front, side and back meridians) weighted up on the face band.
std::vector<double> ringAngles(int count, double phiB) {
    const int samples = 1200;
    std::vector<double> phis(samples + 1), cum(samples + 1, 0.0);
    const double thetas[] = {0.0, kPi / 6, kPi / 2, kPi};
    const double thetaWeights[] = {2.0, 1.0, 1.0, 1.0};
    std::vector<std::array<V3, 4>> pts(samples + 1);
    for (int i = 0; i <= samples; ++i) {
        phis[i] = phiB * i / samples;
        for (int k = 0; k < 4; ++k) pts[i][k] = hitAt(thetas[k], phis[i]);
    }
    for (int i = 1; i <= samples; ++i) {
        double ds = 0;
        for (int k = 0; k < 4; ++k) ds += thetaWeights[k] * (pts[i][k] - pts[i - 1][k]).norm();
        const double phiDeg = 0.5 * (phis[i] + phis[i - 1]) * 180 / kPi;
        // Face band (forehead to chin) gets ~2.6× the ring density of crown and back.
        const double boost = 1.0 + 1.6 * smoothBump(phiDeg, 60, 148, 8);
        cum[i] = cum[i - 1] + ds * boost;
    }
    std::vector<double> out(count + 1);
    int i = 0;
    for (int k = 0; k <= count; ++k) {
        const double target = cum[samples] * k / count;
        while (i < samples - 1 && cum[i + 1] < target) ++i;
        const double t = (target - cum[i]) / std::max(1e-12, cum[i + 1] - cum[i]);
        out[k] = phis[i] + std::clamp(t, 0.0, 1.0) * (phis[i + 1] - phis[i]);
    }
    out.front() = 0.0;
    out.back() = phiB;
    return out;
}

// Column j's neck rings: from the cut (ring 0, exactly at y = cutY) up to the first shared ring
// (ring neckRows, angle phiB), at equal arc length along the surface.
std::vector<V3> neckColumn(double theta, double phiB, int neckRows, double cutY) {
    const V3 horiz(std::sin(theta), 0, std::cos(theta));
    const V3 cutOrigin(0, cutY, 0);
    const double rhoCut = outermostHit(cutOrigin, horiz, kRayStart);
    const V3 cutPoint = cutOrigin + rhoCut * horiz;
    const double phiMax = std::atan2(rhoCut, cutY - kLowCentreY);
    const int samples = 96;
    std::vector<V3> pts(samples + 1);
    pts[0] = cutPoint;
    for (int i = 1; i <= samples; ++i) {
        const double phi = phiMax + (phiB - phiMax) * i / samples;
        pts[i] = hitAt(theta, phi);
    }
    std::vector<double> cum(samples + 1, 0.0);
    for (int i = 1; i <= samples; ++i) cum[i] = cum[i - 1] + (pts[i] - pts[i - 1]).norm();
    std::vector<V3> out(neckRows + 1);
    int i = 0;
    for (int k = 0; k <= neckRows; ++k) {
        const double target = cum[samples] * k / neckRows;
        while (i < samples - 1 && cum[i + 1] < target) ++i;
        const double t =
            std::clamp((target - cum[i]) / std::max(1e-12, cum[i + 1] - cum[i]), 0.0, 1.0);
        out[k] = pts[i] + t * (pts[i + 1] - pts[i]);
        // Interpolated points sit on the chord; put them back on the surface along the ray.
        if (k > 0 && k < neckRows) {
            const V3 c(0, kLowCentreY, 0);  // neck rays (φ ≥ 130°) all start here
            const V3 dir = (out[k] - c).normalized();
            out[k] = c + outermostHit(c, dir, kRayStart) * dir;
        }
    }
    out[0] = cutPoint;
    out[0].y() = cutY;
    out[neckRows] = hitAt(theta, phiB);
    return out;
}

}  // namespace

GridMesh generateGrid(const TemplateParams& params) {
    const int n = std::max(8, params.columns + (params.columns & 1));
    const int rings = std::max(params.neckRows + 4, params.rows);
    const int neckRows = std::max(2, params.neckRows);
    const double phiB = 150.0 * kPi / 180.0;
    const int upper = rings - 1 - neckRows;  // shared rings above ring neckRows, excluding pole
    // ringAngles: index 0 = pole, index upper + 1 = phiB.
    const std::vector<double> angles = ringAngles(upper + 1, phiB);

    GridMesh g;
    g.columns = n;
    g.rings = rings;
    g.neckRows = neckRows;
    g.theta.resize(n + 1);
    for (int j = 0; j <= n; ++j) g.theta[j] = columnTheta(j, n);
    g.theta[n / 2] = 0.0;
    g.theta[0] = -kPi;
    g.theta[n] = kPi;
    g.positions.assign(std::size_t(rings) * (n + 1), V3::Zero());
    auto at = [&](int k, int j) -> V3& { return g.positions[std::size_t(k) * (n + 1) + j]; };

    // Columns 0..n/2 (X ≤ 0) are computed; the rest are mirror copies.
    const int half = n / 2;
    auto computeColumn = [&](int j) {
        const double th = g.theta[j];
        const std::vector<V3> neck = neckColumn(th, phiB, neckRows, params.neckCutY);
        for (int k = 0; k <= neckRows; ++k) at(k, j) = neck[k];
        for (int k = neckRows + 1; k < rings; ++k) {
            // Ring k ↔ angle index (rings − k): ring rings−1 is the one just below the pole.
            at(k, j) = hitAt(th, angles[std::size_t(rings - k)]);
        }
        if (j == 0 || j == half)
            for (int k = 0; k < rings; ++k) at(k, j).x() = 0.0;  // on the mid-sagittal plane
    };
    parallelForEach(half + 1, params.threads, computeColumn, 1);
    for (int j = half + 1; j <= n; ++j)
        for (int k = 0; k < rings; ++k) {
            const V3& m = at(k, n - j);
            at(k, j) = V3(-m.x(), m.y(), m.z());
        }
    g.pole = hitAt(0.0, 0.0);
    g.pole.x() = 0.0;
    g.pole.z() = 0.0;
    return g;
}

core::Mesh gridToMesh(const GridMesh& g) {
    const int n = g.columns, rings = g.rings;
    core::Mesh m;
    const std::size_t ringVerts = std::size_t(n) + 1;
    m.positions.reserve(ringVerts * rings + n);
    for (const V3& p : g.positions) m.positions.push_back(p.cast<float>());
    for (int j = 0; j < n; ++j) m.positions.push_back(g.pole.cast<float>());

    // v: cumulative mean distance between consecutive rings (uniform texel density along the
    // meridians on average), 0 at the neck cut, 1 at the pole.
    std::vector<double> v(rings + 1, 0.0);
    for (int k = 1; k <= rings; ++k) {
        double sum = 0;
        for (int j = 0; j < n; ++j) {
            const V3& a = g.positions[std::size_t(k - 1) * ringVerts + j];
            const V3& b = k < rings ? g.positions[std::size_t(k) * ringVerts + j] : g.pole;
            sum += (b - a).norm();
        }
        v[k] = v[k - 1] + sum / n;
    }
    for (double& x : v) x /= v[rings];
    m.uvs.resize(m.positions.size());
    for (int k = 0; k < rings; ++k)
        for (int j = 0; j <= n; ++j) {
            double u = 0.5 + g.theta[j] / (2 * kPi);
            if (j > n / 2) u = 1.0 - (0.5 + g.theta[n - j] / (2 * kPi));  // exact mirror
            m.uvs[std::size_t(k) * ringVerts + j] = Eigen::Vector2f(float(u), float(v[k]));
        }
    for (int j = 0; j < n; ++j) {
        // Pole duplicates sit between their two columns in u.
        const float u = 0.5f * (m.uvs[std::size_t(rings - 1) * ringVerts + j].x() +
                                m.uvs[std::size_t(rings - 1) * ringVerts + j + 1].x());
        m.uvs[ringVerts * rings + j] = Eigen::Vector2f(u, 1.0f);
    }

    auto id = [&](int k, int j) { return std::int32_t(std::size_t(k) * ringVerts + j); };
    m.triangles.reserve(std::size_t(2) * n * (rings - 1) + n);
    for (int k = 0; k + 1 < rings; ++k)
        for (int j = 0; j < n; ++j) {
            // Seen from outside: j runs right, k runs up; CCW = A→B→C. The diagonal is mirrored
            // across the mid-sagittal plane so the triangulation is symmetric too.
            const std::int32_t a = id(k, j), b = id(k, j + 1), c = id(k + 1, j + 1),
                               d = id(k + 1, j);
            if (j < n / 2) {
                m.triangles.push_back({a, b, c});
                m.triangles.push_back({a, c, d});
            } else {
                m.triangles.push_back({a, b, d});
                m.triangles.push_back({b, c, d});
            }
        }
    for (int j = 0; j < n; ++j)
        m.triangles.push_back(
            {id(rings - 1, j), id(rings - 1, j + 1), std::int32_t(ringVerts * rings + j)});
    m.recomputeNormals();
    return m;
}

Eigen::Vector3d castFront(double x, double y) {
    // First crossing along −Z from z = +250 (the surface a front camera sees at (x, y)).
    // Fixed 0.2 mm steps: robust against the field's poor distance bound in thin gaps.
    const V3 o(x, y, 140.0), d(0, 0, -1);
    double r = 0, prev = 0;
    double f = headField(o);
    while (f >= 0 && r < 400) {
        prev = r;
        r += 0.2;
        f = headField(o + r * d);
    }
    double lo = prev, hi = r;  // F(lo) ≥ 0 > F(hi)
    for (int i = 0; i < 40; ++i) {
        const double mid = 0.5 * (lo + hi);
        (headField(o + mid * d) >= 0 ? lo : hi) = mid;
    }
    return o + 0.5 * (lo + hi) * d;
}

}  // namespace headbooth::pipeline::model::detail
