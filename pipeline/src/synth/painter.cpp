#include "headbooth/pipeline/synth/painter.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "headbooth/pipeline/core/rasterizer.h"
#include "headbooth/pipeline/core/view.h"
#include "headbooth/pipeline/synth/random.h"
#include "headbooth/parallel.h"

namespace headbooth::pipeline::synth {

namespace {

using Vec2 = Eigen::Vector2f;
using Vec3 = Eigen::Vector3f;

float smoothstep(float e0, float e1, float x) {
    const float t = std::clamp((x - e0) / (e1 - e0), 0.0f, 1.0f);
    return t * t * (3 - 2 * t);
}
/// 1 inside (d < 0), 0 outside, soft over `soft` mm around d = 0.
float inside(float d, float soft) {
    return 1.0f - smoothstep(-soft, soft, d);
}
Rgb mix(const Rgb& a, const Rgb& b, float t) {
    return a + (b - a) * t;
}

Vec2 catmull(const Vec2& p0, const Vec2& p1, const Vec2& p2, const Vec2& p3, float t) {
    const float t2 = t * t, t3 = t2 * t;
    return 0.5f * ((2 * p1) + (-p0 + p2) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t2 +
                   (-p0 + 3 * p1 - 3 * p2 + p3) * t3);
}

/// Dense Catmull–Rom curve through `pts` (open: end tangents from mirrored neighbours).
std::vector<Vec2> smoothOpen(const std::vector<Vec2>& pts, int sub = 8) {
    std::vector<Vec2> out;
    const int n = static_cast<int>(pts.size());
    for (int i = 0; i + 1 < n; ++i) {
        const Vec2 p0 = i > 0 ? pts[i - 1] : 2 * pts[0] - pts[1];
        const Vec2 p3 = i + 2 < n ? pts[i + 2] : 2 * pts[n - 1] - pts[n - 2];
        for (int k = 0; k < sub; ++k)
            out.push_back(catmull(p0, pts[i], pts[i + 1], p3, static_cast<float>(k) / sub));
    }
    out.push_back(pts.back());
    return out;
}
std::vector<Vec2> smoothClosed(const std::vector<Vec2>& pts, int sub = 8) {
    std::vector<Vec2> out;
    const int n = static_cast<int>(pts.size());
    for (int i = 0; i < n; ++i)
        for (int k = 0; k < sub; ++k)
            out.push_back(catmull(pts[(i + n - 1) % n], pts[i], pts[(i + 1) % n], pts[(i + 2) % n],
                                  static_cast<float>(k) / sub));
    return out;
}

struct Box {
    Vec2 lo{std::numeric_limits<float>::max(), std::numeric_limits<float>::max()};
    Vec2 hi{-std::numeric_limits<float>::max(), -std::numeric_limits<float>::max()};
    void add(const Vec2& p) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    bool contains(const Vec2& p, float margin) const {
        return p.x() >= lo.x() - margin && p.x() <= hi.x() + margin && p.y() >= lo.y() - margin &&
               p.y() <= hi.y() + margin;
    }
};

/// A polyline (open) or polygon (closed) in the frontal plane, mm.
struct Curve {
    std::vector<Vec2> p;
    std::vector<float> arc;  ///< normalised arc length at each point, 0..1
    bool closed = false;
    Box box;

    Curve() = default;
    Curve(std::vector<Vec2> pts, bool isClosed) : p(std::move(pts)), closed(isClosed) {
        arc.resize(p.size(), 0.0f);
        for (std::size_t i = 1; i < p.size(); ++i) arc[i] = arc[i - 1] + (p[i] - p[i - 1]).norm();
        const float total = closed ? arc.back() + (p.front() - p.back()).norm() : arc.back();
        for (auto& a : arc) a /= std::max(total, 1e-6f);
        for (const auto& q : p) box.add(q);
    }

    struct Hit {
        float dist;
        float s;  ///< arc parameter of the closest point
        Vec2 point;
    };
    Hit closest(const Vec2& q) const {
        Hit best{std::numeric_limits<float>::max(), 0, p.front()};
        const std::size_t n = p.size(), segs = closed ? n : n - 1;
        for (std::size_t i = 0; i < segs; ++i) {
            const Vec2& a = p[i];
            const Vec2& b = p[(i + 1) % n];
            const Vec2 ab = b - a;
            const float len2 = std::max(ab.squaredNorm(), 1e-12f);
            const float t = std::clamp((q - a).dot(ab) / len2, 0.0f, 1.0f);
            const Vec2 c = a + t * ab;
            const float d = (q - c).norm();
            if (d < best.dist) {
                const float a1 = arc[i], a2 = (i + 1 < n) ? arc[i + 1] : 1.0f;
                best = {d, a1 + t * (a2 - a1), c};
            }
        }
        return best;
    }
    /// Signed distance, negative inside (closed curves only).
    float sdf(const Vec2& q) const {
        bool in = false;
        const std::size_t n = p.size();
        for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
            if (((p[i].y() > q.y()) != (p[j].y() > q.y())) &&
                (q.x() <
                 (p[j].x() - p[i].x()) * (q.y() - p[i].y()) / (p[j].y() - p[i].y()) + p[i].x()))
                in = !in;
        }
        const float d = closest(q).dist;
        return in ? -d : d;
    }
};

struct Eye {
    Curve upper;    ///< corner → 37/38 (or 43/44) → corner
    Curve lower;    ///< the lower lid, corner to corner
    Curve opening;  ///< closed outline
    Vec2 centre;
    float irisRadius = 6;
    float width = 30;
    bool outerAtStart = true;  ///< the first corner (36) is the outer one; false for 42
};

struct Layout {
    std::array<Vec2, 68> lm{};  ///< frontal (X, Y) of the template's landmark vertices (mm)
    Eye eyes[2];
    Curve brows[2];  ///< arc 0 at the inner end
    Curve lipsOuter, mouthLine;
    Vec2 nostrils[2];
    Vec2 alae[2];
    Curve folds[2];  ///< nasolabial folds
    float browTopY = 0, tragusY = 0, tragusZ = 0, mentonY = 0;
    Box face;
};

Vec2 xy(const Vec3& v) {
    return {v.x(), v.y()};
}

Eye makeEye(const std::array<Vec2, 68>& lm, int first) {
    // iBUG order per eye: corner, two upper-lid points, corner, two lower-lid points.
    Eye e;
    const Vec2 c0 = lm[first], u1 = lm[first + 1], u2 = lm[first + 2], c1 = lm[first + 3],
               l1 = lm[first + 4], l2 = lm[first + 5];
    std::vector<Vec2> up = smoothOpen({c0, u1, u2, c1});
    std::vector<Vec2> lo = smoothOpen({c1, l1, l2, c0});
    e.upper = Curve(up, false);
    e.lower = Curve(lo, false);
    std::vector<Vec2> ring = up;
    ring.insert(ring.end(), lo.begin() + 1, lo.end() - 1);
    e.opening = Curve(ring, true);
    e.width = (c1 - c0).norm();
    e.outerAtStart = first == 36;
    // The iris sits a little high in the opening (the upper lid covers its top).
    e.centre = 0.5f * (c0 + c1) * 0.5f + 0.25f * (u1 + u2) * 0.5f + 0.25f * (l1 + l2) * 0.5f;
    e.centre.y() += 0.03f * e.width;
    e.irisRadius = 0.205f * e.width;
    return e;
}

Layout makeLayout(const TemplateSource& src) {
    Layout L;
    for (int i = 0; i < 68; ++i) {
        const std::int32_t v = src.front[static_cast<std::size_t>(i)];
        if (v >= 0)
            L.lm[static_cast<std::size_t>(i)] = xy(src.mesh.positions[static_cast<std::size_t>(v)]);
    }
    const auto& lm = L.lm;
    L.eyes[0] = makeEye(lm, 36);
    L.eyes[1] = makeEye(lm, 42);
    L.brows[0] = Curve(smoothOpen({lm[21], lm[20], lm[19], lm[18], lm[17]}), false);
    L.brows[1] = Curve(smoothOpen({lm[22], lm[23], lm[24], lm[25], lm[26]}), false);
    std::vector<Vec2> outer(lm.begin() + 48, lm.begin() + 60);
    L.lipsOuter = Curve(smoothClosed(outer), true);
    std::vector<Vec2> inner(lm.begin() + 60, lm.begin() + 68);
    L.mouthLine = Curve(smoothClosed(inner), true);
    for (int s = 0; s < 2; ++s) {
        const Vec2 wing = s == 0 ? lm[31] : lm[35];
        const Vec2 mid = s == 0 ? lm[32] : lm[34];
        L.nostrils[s] = 0.5f * (wing + mid) + Vec2(0, 1.2f);
        const float out = s == 0 ? -1.0f : 1.0f;
        L.alae[s] = wing + Vec2(-out * 1.5f, 3.5f);
        const Vec2 corner = s == 0 ? lm[48] : lm[54];
        L.folds[s] =
            Curve(smoothOpen({wing + Vec2(out * 3.5f, 3.0f), wing + Vec2(out * 7.0f, -6.0f),
                              corner + Vec2(out * 6.0f, -4.0f)}),
                  false);
    }
    L.browTopY = -std::numeric_limits<float>::max();
    for (int i = 17; i <= 26; ++i)
        L.browTopY = std::max(L.browTopY, lm[static_cast<std::size_t>(i)].y());
    for (int i = 17; i < 68; ++i) L.face.add(lm[static_cast<std::size_t>(i)]);
    const Vec3 tragus = src.named.count("tragus_left") ? src.namedPoint("tragus_left")
                                                       : src.namedPoint("tragus_right");
    L.tragusY = tragus.y();
    L.tragusZ = tragus.z();
    L.mentonY = src.namedPoint("menton").y();
    return L;
}

/// Piecewise-linear table lookup.
float table(const std::vector<std::pair<float, float>>& t, float x) {
    if (x <= t.front().first) return t.front().second;
    for (std::size_t i = 1; i < t.size(); ++i)
        if (x <= t[i].first) {
            const float a = (x - t[i - 1].first) / (t[i].first - t[i - 1].first);
            return t[i - 1].second + a * (t[i].second - t[i - 1].second);
        }
    return t.back().second;
}

/// Front-most surface depth of the neutral template, to paint facial features only on the
/// surface the front camera sees (not on what lies behind the nose, for instance).
struct FrontDepth {
    core::View view;
    core::ViewBuffer buffer;
    bool visible(const Vec3& p, float toleranceMm) const {
        const Eigen::Vector2d px = view.project(p.cast<double>());
        const int x = static_cast<int>(std::lround(px.x())),
                  y = static_cast<int>(std::lround(px.y()));
        if (x < 0 || y < 0 || x >= buffer.width || y >= buffer.height) return false;
        const float d = buffer.depthAt(x, y);
        return std::isfinite(d) && view.depth(p.cast<double>()) <= d + toleranceMm;
    }
};

FrontDepth frontDepth(const core::Mesh& mesh) {
    const core::Bounds3 b = core::bounds(mesh);
    constexpr double kPxPerMm = 3.0;
    const int w = static_cast<int>(std::ceil(b.size().x() * kPxPerMm)) + 8;
    const int h = static_cast<int>(std::ceil(b.size().y() * kPxPerMm)) + 8;
    FrontDepth f;
    f.view = core::View::orthographic("paint-front", w, h, core::View::frontRotation(), kPxPerMm,
                                      b.centre().cast<double>(), w * 0.5, h * 0.5);
    f.buffer = core::rasterizeView(mesh, f.view);
    return f;
}

struct Painter {
    const TemplateSource& src;
    const Person& person;
    const Appearance& look;
    Layout L;
    FrontDepth front;
    std::vector<const TemplateFeature*> ears;
    std::uint64_t seed;

    float earWeight(const core::Triangle& tri, const Eigen::Vector2f& b) const {
        float w = 0;
        for (const TemplateFeature* f : ears) {
            const float wa = f->weights[static_cast<std::size_t>(tri[0])],
                        wb = f->weights[static_cast<std::size_t>(tri[1])],
                        wc = f->weights[static_cast<std::size_t>(tri[2])];
            w = std::max(w, (1 - b.x() - b.y()) * wa + b.x() * wb + b.y() * wc);
        }
        return w;
    }

    Rgb skin(int i, int j, const Vec3& p) const {
        // Low- and mid-frequency blotches in texel space, then texel-scale pores: the fine detail
        // whose retention the texture stage measures.
        const double x = i, y = j;
        const float low = static_cast<float>(fbm(seed + 11, x / 90.0, y / 90.0, 2) - 0.5);
        const float mid = static_cast<float>(fbm(seed + 12, x / 9.0, y / 9.0, 1) - 0.5);
        const float fine = static_cast<float>(hashUnit(seed + 13, i, j) - 0.5);
        float m = 1.0f + look.blotchiness * 2.0f * low + look.poreContrast * (mid + 1.4f * fine);
        if (hashUnit(seed + 14, i, j) < 0.015) m -= 0.08f;  // pores
        Rgb c = look.skin * m;
        // A redder, slightly darker tint over low-frequency patches (capillaries, sun).
        const float red = static_cast<float>(fbm(seed + 15, x / 40.0, y / 40.0, 1));
        c = c.cwiseProduct(Rgb(1.0f, 1.0f - 0.06f * red, 1.0f - 0.06f * red));
        if (look.freckles > 0 && p.z() > L.tragusZ + 40 && p.y() > L.lm[33].y() - 10 &&
            p.y() < L.browTopY + 20) {
            const double f = hashUnit(seed + 16, i / 3, j / 3);
            if (f < 0.02 * look.freckles) c = c.cwiseProduct(Rgb(0.82f, 0.72f, 0.66f));
        }
        return c;
    }

    Rgb face(Rgb c, int i, int j, const Vec3& p, const Vec3& n) const {
        const Vec2 q = xy(p);
        if (!L.face.contains(q, 40.0f) || p.z() < L.tragusZ) return c;
        const bool seen = front.visible(p, 1.5f);
        // Nostrils: also on the nose underside, which the front camera sees at a grazing angle.
        for (int s = 0; s < 2; ++s) {
            const Vec2 d = q - L.nostrils[s];
            const float e = std::sqrt(sq(d.x() / 3.0f) + sq(d.y() / 1.7f));
            if (e < 1.6f && (seen || (front.visible(p, 9.0f) && n.y() < 0.2f)))
                c = mix(c, look.skin * 0.12f, 0.92f * (1.0f - smoothstep(0.75f, 1.15f, e)));
        }
        if (!seen) return c;
        // Cheek flush.
        for (int s = 0; s < 2; ++s) {
            const float cx = 0.5f * (L.lm[s == 0 ? 36 : 45].x() + L.lm[s == 0 ? 48 : 54].x());
            const Vec2 cc(cx, 0.5f * (L.lm[30].y() + L.lm[s == 0 ? 48 : 54].y()));
            const float g = std::exp(-(q - cc).squaredNorm() / (2 * 16.0f * 16.0f));
            c = c.cwiseProduct(
                Rgb(1.0f, 1.0f - look.cheekFlush * g * 1.6f, 1.0f - look.cheekFlush * g * 1.4f));
        }
        // Eye sockets: darker skin around each eye, a lid crease above it, shadow below.
        for (const Eye& e : L.eyes) {
            const float r = (q - e.centre).norm();
            c *= 1.0f - 0.10f * std::exp(-sq(r / (0.55f * e.width)));
            const Curve::Hit up = e.upper.closest(q);
            const bool above = q.y() > up.point.y();
            if (above) {
                const float crease =
                    std::exp(-sq((up.dist - 5.5f) / 1.6f)) * std::sin(3.1416f * up.s);
                c *= 1.0f - 0.22f * crease;
            }
            const Curve::Hit lo = e.lower.closest(q);
            if (q.y() < lo.point.y() && lo.dist < 9.0f)
                c *= 1.0f -
                     0.08f * std::exp(-sq((lo.dist - 3.5f) / 2.5f)) * std::sin(3.1416f * lo.s);
        }
        // Nose: alar creases, shadow under the tip, nasolabial folds.
        for (int s = 0; s < 2; ++s) {
            const float r = (q - L.alae[s]).norm();
            const bool lateral =
                (s == 0) ? q.x() < L.alae[s].x() + 1.0f : q.x() > L.alae[s].x() - 1.0f;
            if (lateral) c *= 1.0f - 0.25f * std::exp(-sq((r - 4.8f) / 0.9f));
            const Curve::Hit f = L.folds[s].closest(q);
            c *= 1.0f - 0.12f * std::exp(-sq(f.dist / 1.6f)) *
                            std::sin(3.1416f * std::clamp(f.s, 0.0f, 1.0f));
        }
        {
            const float dy = L.lm[33].y() - q.y();
            const float halfW = 0.5f * (L.lm[35].x() - L.lm[31].x());
            if (dy > -0.5f && dy < 7.0f && std::abs(q.x() - L.lm[33].x()) < halfW + 2.0f)
                c *= 1.0f - 0.18f * std::exp(-sq((dy - 1.5f) / 2.2f)) *
                                (1.0f - smoothstep(halfW - 2.0f, halfW + 2.0f,
                                                   std::abs(q.x() - L.lm[33].x())));
        }
        // Lips: vermilion inside the outer contour, a dark line where they meet, shaded corners.
        if (L.lipsOuter.box.contains(q, 3.0f)) {
            const float d = L.lipsOuter.sdf(q);
            const bool upperLip = q.y() > L.lm[62].y();
            Rgb lip = look.lips * (upperLip ? 0.86f : 1.0f);
            lip *= 1.0f + look.poreContrast * static_cast<float>(hashUnit(seed + 21, i, j) - 0.5);
            c = mix(c, lip, inside(d, 0.5f));
            const float m = L.mouthLine.closest(q).dist;
            c = mix(c, look.lips * 0.18f, 0.95f * (1.0f - smoothstep(0.45f, 1.1f, m)));
            for (int k : {48, 54}) {
                const float r = (q - L.lm[static_cast<std::size_t>(k)]).norm();
                c *= 1.0f - 0.35f * std::exp(-sq(r / 2.0f));
            }
        }
        // Brows: a band hanging below the landmark line (iBUG brow points follow the upper
        // half of the brow), thick at the inner end, tapering outwards, with hair strokes.
        // The band is a union of discs along a centre line below the landmark line.
        for (const Curve& b : L.brows) {
            if (!b.box.contains(q, 14.0f)) continue;
            float field = std::numeric_limits<float>::max();
            for (std::size_t k = 0; k < b.p.size(); ++k) {
                const float thick = look.browThicknessMm * (1.0f - 0.55f * b.arc[k]);
                const Vec2 centre = b.p[k] - Vec2(0, 0.35f * thick);
                field = std::min(field, (q - centre).norm() - 0.5f * thick);
            }
            float m = 1.0f - smoothstep(-0.7f, 0.5f, field);
            const float strokes =
                static_cast<float>(fbm(seed + 31, i / 1.2, j / 5.0, 2));  // strands run sideways
            m *= 0.72f + 0.45f * strokes;
            c = mix(c, look.brows, std::clamp(m, 0.0f, 0.97f));
        }
        // Eyes: sclera, iris, pupil inside the lid opening; lashes along the upper lid.
        for (const Eye& e : L.eyes) {
            if (!e.opening.box.contains(q, 6.0f)) continue;
            const float d = e.opening.sdf(q);
            if (d < 0.8f) {
                const float r = (q - e.centre).norm();
                // Sclera: white up to both corners (dlib places the corners where the white
                // ends), a pink caruncle at the inner corner only.
                Rgb eye = Rgb(0.82f, 0.79f, 0.75f);
                const float towardInner =
                    (q.x() - e.centre.x()) * (e.outerAtStart ? 1.0f : -1.0f) / (0.5f * e.width);
                const float caruncle = smoothstep(0.7f, 0.95f, towardInner);
                eye = mix(eye, Rgb(0.72f, 0.45f, 0.42f), 0.8f * caruncle);
                if (r < e.irisRadius) {
                    const float ang = std::atan2(q.y() - e.centre.y(), q.x() - e.centre.x());
                    const float streak =
                        static_cast<float>(valueNoise(seed + 41, ang * 9.0, r * 0.8) * 0.5 + 0.75);
                    Rgb iris = look.iris * streak;
                    iris *= 1.0f - 0.55f * smoothstep(0.75f * e.irisRadius, e.irisRadius, r);
                    eye = mix(eye, iris, 1.0f - smoothstep(0.93f * e.irisRadius, e.irisRadius, r));
                    const float pupil = 0.42f * e.irisRadius;
                    eye = mix(eye, Rgb(0.025f, 0.02f, 0.02f),
                              1.0f - smoothstep(pupil - 0.3f, pupil + 0.3f, r));
                }
                // The upper lid shades the top of the eyeball.
                const float lidGap = e.upper.closest(q).dist;
                eye *= 0.7f + 0.3f * smoothstep(0.0f, 2.0f, lidGap);
                c = mix(c, eye, inside(d, 0.35f));
            }
            const Curve::Hit up = e.upper.closest(q);
            // Lash line: thin at the inner corner, thickest past the middle, carried to the
            // outer corner.
            const float sOut = e.outerAtStart ? 1.0f - up.s : up.s;  // 0 inner, 1 outer
            const float lash = 0.5f + 1.0f * std::sin(3.1416f * std::clamp(sOut, 0.0f, 1.0f)) +
                               0.5f * std::clamp(sOut, 0.0f, 1.0f);
            if (up.dist < lash + 0.6f && (q.y() >= up.point.y() - 0.4f))
                c = mix(c, Rgb(0.03f, 0.025f, 0.02f),
                        0.95f * (1.0f - smoothstep(lash - 0.4f, lash + 0.4f, up.dist)));
            const Curve::Hit lo = e.lower.closest(q);
            if (lo.dist < 1.2f && q.y() <= lo.point.y() + 0.3f)
                c = mix(c, c * 0.55f, 1.0f - smoothstep(0.4f, 1.0f, lo.dist));
        }
        return c;
    }

    Rgb hair(Rgb c, int i, int j, const Vec3& p, float earW) const {
        if (earW > 0.25f) return c;
        const float theta = std::abs(std::atan2(p.x(), p.z() - L.tragusZ)) * 57.29578f;
        const float fore = L.browTopY + look.foreheadMm;
        const float line = table({{0.0f, fore},
                                  {25.0f, fore - 1.0f},
                                  {50.0f, fore - 7.0f},
                                  {66.0f, fore - 16.0f},
                                  {76.0f, L.tragusY + look.sideburnMm},
                                  {84.0f, L.tragusY + look.sideburnMm},
                                  {92.0f, L.tragusY + 34.0f},
                                  {106.0f, L.tragusY + 28.0f},
                                  {130.0f, L.tragusY - 0.8f * look.napeMm},
                                  {180.0f, L.tragusY - look.napeMm}},
                                 theta);
        if (p.y() < line - 4.0f) return c;  // below the hairline even with the jitter
        const float jitter =
            3.0f * static_cast<float>(fbm(seed + 51, theta / 2.5, p.y() / 3.0, 3) - 0.5);
        const float m = smoothstep(line - 2.5f, line + 2.5f, p.y() + jitter);
        if (m <= 0.0f) return c;
        const float strands = static_cast<float>(fbm(seed + 52, i / 1.5, j / 14.0, 3));
        const float clumps = static_cast<float>(fbm(seed + 53, i / 20.0, j / 40.0, 2));
        Rgb h = look.hair * (0.55f + 0.7f * strands) * (0.8f + 0.4f * clumps);
        // Thin hair at the hairline lets skin through.
        const float density = smoothstep(line - 2.5f, line + 6.0f, p.y() + jitter);
        return mix(c, h, m * (0.55f + 0.45f * density));
    }

    static float sq(float x) { return x * x; }

    Rgb texel(int i, int j, const Vec3& p, const Vec3& n, float earW) const {
        Rgb c = skin(i, j, p);
        // Neck below the jaw: a little darker and less saturated than the face.
        if (p.y() < L.mentonY + 5.0f) {
            const float k = smoothstep(L.mentonY + 5.0f, L.mentonY - 25.0f, p.y());
            c = mix(c, c * 0.9f, k);
        }
        if (earW > 0.0f)
            c = mix(c, c.cwiseProduct(Rgb(0.94f, 0.84f, 0.82f)), std::min(1.0f, earW * 1.5f));
        c = face(c, i, j, p, n);
        c = hair(c, i, j, p, earW);
        return c.cwiseMax(0.0f).cwiseMin(1.0f);
    }
};

}  // namespace

core::Image8 paintTexture(const TemplateSource& source, const Person& person,
                          const PainterOptions& options) {
    const int size = options.size;
    Painter P{source,
              person,
              person.look,
              makeLayout(source),
              frontDepth(source.mesh),
              {},
              hash64(person.seed, 0x7E47)};
    for (const auto& f : source.features)
        if ((f.name == "left_ear" || f.name == "right_ear") &&
            f.weights.size() == source.mesh.vertexCount())
            P.ears.push_back(&f);

    core::RasterOptions ro;
    ro.threads = options.threads;
    const core::UvBuffer uv = core::rasterizeUv(source.mesh, size, size, ro);
    const core::Mesh& mesh = source.mesh;
    core::Image8 out(size, size, 3);
    std::vector<std::uint8_t> covered(static_cast<std::size_t>(size) * size, 0);
    parallelForEach(size, options.threads, [&](int j) {
        for (int i = 0; i < size; ++i) {
            const std::int32_t t = uv.triangleAt(i, j);
            if (t == core::kNoTriangle) continue;
            const core::Triangle& tri = mesh.triangles[static_cast<std::size_t>(t)];
            const Eigen::Vector2f& b = uv.baryAt(i, j);
            const float b0 = 1 - b.x() - b.y();
            const Vec3 p = b0 * mesh.positions[static_cast<std::size_t>(tri[0])] +
                           b.x() * mesh.positions[static_cast<std::size_t>(tri[1])] +
                           b.y() * mesh.positions[static_cast<std::size_t>(tri[2])];
            Vec3 n = Vec3::UnitZ();
            if (!mesh.normals.empty())
                n = (b0 * mesh.normals[static_cast<std::size_t>(tri[0])] +
                     b.x() * mesh.normals[static_cast<std::size_t>(tri[1])] +
                     b.y() * mesh.normals[static_cast<std::size_t>(tri[2])])
                        .normalized();
            const Rgb c = P.texel(i, j, p, n, P.earWeight(tri, b));
            for (int k = 0; k < 3; ++k)
                out.at(i, j, k) = static_cast<std::uint8_t>(std::lround(255.0f * c[k]));
            covered[static_cast<std::size_t>(j) * size + i] = 1;
        }
    }, 1);
    // Grow the painted islands into the empty texels (a few rings), so bilinear lookups near
    // island borders never mix in unpainted black; whatever stays empty gets the skin tone.
    for (int ring = 0; ring < 4; ++ring) {
        std::vector<std::uint8_t> next = covered;
        for (int j = 0; j < size; ++j)
            for (int i = 0; i < size; ++i) {
                if (covered[static_cast<std::size_t>(j) * size + i]) continue;
                int sum[3] = {0, 0, 0}, cnt = 0;
                for (int dj = -1; dj <= 1; ++dj)
                    for (int di = -1; di <= 1; ++di) {
                        const int x = i + di, y = j + dj;
                        if (x < 0 || y < 0 || x >= size || y >= size) continue;
                        if (!covered[static_cast<std::size_t>(y) * size + x]) continue;
                        for (int k = 0; k < 3; ++k) sum[k] += out.at(x, y, k);
                        ++cnt;
                    }
                if (cnt == 0) continue;
                for (int k = 0; k < 3; ++k)
                    out.at(i, j, k) = static_cast<std::uint8_t>((sum[k] + cnt / 2) / cnt);
                next[static_cast<std::size_t>(j) * size + i] = 1;
            }
        covered.swap(next);
    }
    for (int j = 0; j < size; ++j)
        for (int i = 0; i < size; ++i)
            if (!covered[static_cast<std::size_t>(j) * size + i])
                for (int k = 0; k < 3; ++k)
                    out.at(i, j, k) =
                        static_cast<std::uint8_t>(std::lround(255.0f * person.look.skin[k]));
    return out;
}

}  // namespace headbooth::pipeline::synth
