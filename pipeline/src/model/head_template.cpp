#include "headbooth/pipeline/model/head_template.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "head_field.h"
#include "head_generator.h"
#include "headbooth/pipeline/core/rasterizer.h"
#include "headbooth/pipeline/core/view.h"

namespace headbooth::pipeline::model {

namespace {

using detail::GridMesh;
using V3 = Eigen::Vector3d;
using V2 = Eigen::Vector2d;

// ---------------------------------------------------------------------------------------------
// Landmark targets of the built-in head, in front-view coordinates (x, y) of the head frame, mm.
// They follow the iBUG-68 annotation habits (dlib's shape predictor): eye points on the lid
// margins, brow points along the brow's upper-middle line, 27–30 evenly from nasion to the nose
// tip, 31–35 along the nostril base, mouth points on the vermilion border and the lip contact
// line. Subject's right is −X (image left in the front view), so 0, 17, 36, 48 have x < 0.

V2 eyeTarget(double t, bool upper, bool subjectLeft) {
    V2 p = detail::eyeMargin(t, upper);
    if (!subjectLeft) p.x() = -p.x();
    return p;
}

// dlib puts the outer canthus (36/45) where the lids visibly meet, well inside the geometric
// end of the fissure, whose last millimetres are a thin shaded slit: t = 0.8 on the fissure,
// midway between the lid margins (x = ±43.5 mm).
V2 eyeOuterCorner(bool subjectLeft) {
    const double t = 0.8;
    V2 p = 0.5 * (detail::eyeMargin(t, true) + detail::eyeMargin(t, false));
    if (!subjectLeft) p.x() = -p.x();
    return p;
}

std::array<V2, kFrontLandmarkCount> frontTargets() {
    std::array<V2, kFrontLandmarkCount> p{};
    // 17–21 right brow outer→inner; 22–26 left brow inner→outer.
    const V2 brow[5] = {{58.5, 10.5}, {47, 19.5}, {36, 21.5}, {25, 20}, {15, 16}};
    for (int i = 0; i < 5; ++i) {
        p[17 + i] = V2(-brow[i].x(), brow[i].y());
        p[26 - i] = brow[i];
    }
    // 27–30 nose bridge (nasion → tip), 31–35 nostril base.
    p[27] = {0, 2.5};
    p[28] = {0, -8};
    p[29] = {0, -18.5};
    p[30] = {0, -29};
    p[31] = {-13, -40};
    p[32] = {-6.5, -42.5};
    p[33] = {0, -43.5};
    p[34] = {6.5, -42.5};
    p[35] = {13, -40};
    // Eyes: t = −1 inner corner, +1 outer corner of the fissure (detail::eyeMargin).
    const double c = 0.96, m = 0.35;
    p[36] = eyeOuterCorner(false);
    p[37] = eyeTarget(m, true, false);
    p[38] = eyeTarget(-m, true, false);
    p[39] = eyeTarget(-c, true, false);
    p[40] = eyeTarget(-m, false, false);
    p[41] = eyeTarget(m, false, false);
    p[42] = eyeTarget(-c, true, true);
    p[43] = eyeTarget(-m, true, true);
    p[44] = eyeTarget(m, true, true);
    p[45] = eyeOuterCorner(true);
    p[46] = eyeTarget(m, false, true);
    p[47] = eyeTarget(-m, false, true);
    // Outer lips 48–59 (from the right corner, over the upper lip, back along the lower lip).
    const double my = detail::kMouthY, mw = detail::kMouthHalfWidth - 0.5;
    p[48] = {-mw, my};
    p[49] = {-16, -60.5};
    p[50] = {-7, -57.5};
    p[51] = {0, -58.5};
    p[52] = {7, -57.5};
    p[53] = {16, -60.5};
    p[54] = {mw, my};
    p[55] = {16, -72};
    p[56] = {7.5, -75};
    p[57] = {0, -76};
    p[58] = {-7.5, -75};
    p[59] = {-16, -72};
    // Inner lips 60–67 on the contact line (closed mouth).
    p[60] = {-(mw - 2), my};
    p[61] = {-7.5, my + 0.5};
    p[62] = {0, my + 0.5};
    p[63] = {7.5, my + 0.5};
    p[64] = {mw - 2, my};
    p[65] = {7.5, my - 0.5};
    p[66] = {0, my - 0.5};
    p[67] = {-7.5, my - 0.5};
    return p;
}

struct FeatureDef {
    const char* name;
    const char* parent;
    V3 centre;
    V3 extent;
    std::vector<std::string> landmarks;
};

std::vector<std::string> range(int a, int b) {
    std::vector<std::string> out;
    for (int i = a; i <= b; ++i) out.push_back(std::to_string(i));
    return out;
}

// Kán's hierarchical tree (Fig. 4): the head centre as root, main features as children and
// their parts below them. Regions: full weight inside the `extent` ellipsoid, smooth falloff to
// zero at twice the extent.
std::vector<FeatureDef> featureDefs() {
    const double ex = detail::kEyeX;
    std::vector<FeatureDef> f = {
        {"head", "", {0, 0, 0}, {0, 0, 0}, {}},
        {"forehead", "head", {0, 55, 72}, {50, 22, 30}, {}},
        {"right_brow", "head", {-33, 19, 86}, {21, 6, 12}, range(17, 21)},
        {"left_brow", "head", {33, 19, 86}, {21, 6, 12}, range(22, 26)},
        {"right_eye", "head", {-ex, 0, 70}, {17, 8, 14}, range(36, 41)},
        {"right_eye.upper_lid", "right_eye", {-ex, 4, 74}, {15, 3, 7}, {"37", "38"}},
        {"right_eye.lower_lid", "right_eye", {-ex, -4, 74}, {15, 3, 7}, {"40", "41"}},
        {"right_eye.inner_corner", "right_eye", {-16.5, 0, 72}, {4, 4, 7}, {"39"}},
        {"right_eye.outer_corner", "right_eye", {-46.5, 1, 66}, {4, 4, 8}, {"36"}},
        {"left_eye", "head", {ex, 0, 70}, {17, 8, 14}, range(42, 47)},
        {"left_eye.upper_lid", "left_eye", {ex, 4, 74}, {15, 3, 7}, {"43", "44"}},
        {"left_eye.lower_lid", "left_eye", {ex, -4, 74}, {15, 3, 7}, {"46", "47"}},
        {"left_eye.inner_corner", "left_eye", {16.5, 0, 72}, {4, 4, 7}, {"42"}},
        {"left_eye.outer_corner", "left_eye", {46.5, 1, 66}, {4, 4, 8}, {"45"}},
        {"nose", "head", {0, -18, 98}, {15, 27, 18}, range(27, 35)},
        {"nose.bridge", "nose", {0, -3, 95}, {8, 14, 10}, {"27", "28", "29", "nasion"}},
        {"nose.tip", "nose", {0, -30, 108}, {10, 8, 10}, {"30", "pronasale"}},
        {"nose.right_ala", "nose", {-12, -38, 90}, {7, 6, 8}, {"31", "32"}},
        {"nose.left_ala", "nose", {12, -38, 90}, {7, 6, 8}, {"34", "35"}},
        {"mouth", "head", {0, -66, 90}, {27, 12, 12}, range(48, 67)},
        {"mouth.upper_lip", "mouth", {0, -59, 92}, {25, 6, 8}, {"labrale_superius"}},
        {"mouth.lower_lip", "mouth", {0, -72, 91}, {23, 6, 8}, {"labrale_inferius"}},
        {"mouth.right_corner", "mouth", {-25, -66, 86}, {4, 4, 6}, {"48", "60"}},
        {"mouth.left_corner", "mouth", {25, -66, 86}, {4, 4, 6}, {"54", "64"}},
        {"chin", "head", {0, -102, 78}, {22, 14, 18}, {"8", "pogonion", "menton"}},
        {"jaw", "head", {0, -88, 25}, {60, 22, 60}, range(0, 16)},
        {"jaw.right", "jaw", {-48, -85, 15}, {14, 22, 35}, range(0, 7)},
        {"jaw.left", "jaw", {48, -85, 15}, {14, 22, 35}, range(9, 16)},
        {"right_ear", "head", {-74, -14, -18}, {12, 32, 20}, {"tragus_right"}},
        {"right_ear.helix", "right_ear", {-74, 10, -24}, {10, 10, 14}, {}},
        {"right_ear.lobe", "right_ear", {-72, -40, -14}, {8, 8, 9}, {}},
        {"right_ear.tragus", "right_ear", {-74, -14, -2}, {5, 5, 5}, {"tragus_right"}},
        {"left_ear", "head", {74, -14, -18}, {12, 32, 20}, {"tragus_left"}},
        {"left_ear.helix", "left_ear", {74, 10, -24}, {10, 10, 14}, {}},
        {"left_ear.lobe", "left_ear", {72, -40, -14}, {8, 8, 9}, {}},
        {"left_ear.tragus", "left_ear", {74, -14, -2}, {5, 5, 5}, {"tragus_left"}},
        {"right_cheek", "head", {-44, -28, 58}, {18, 22, 22}, {}},
        {"left_cheek", "head", {44, -28, 58}, {18, 22, 22}, {}},
    };
    return f;
}

float falloff(const V3& p, const V3& c, const V3& extent) {
    const double e = ((p - c).array() / extent.array()).matrix().norm();
    if (e <= 1) return 1.0f;
    if (e >= 2) return 0.0f;
    const double t = e - 1;
    return float(1 - t * t * (3 - 2 * t));
}

// Nearest canonical (welded) vertex to a point.
std::int32_t nearestVertex(const core::Mesh& m, const std::vector<std::int32_t>& welded,
                           const V3& p) {
    std::int32_t best = -1;
    double bestD = std::numeric_limits<double>::infinity();
    const bool midline = p.x() == 0;  // keep midline targets on the mid-sagittal column
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
        if (welded[i] != std::int32_t(i) || (midline && m.positions[i].x() != 0)) continue;
        const double d = (m.positions[i].cast<double>() - p).squaredNorm();
        if (d < bestD) {
            bestD = d;
            best = std::int32_t(i);
        }
    }
    return best;
}

std::int32_t frontVertex(const core::Mesh& m, const std::vector<std::int32_t>& welded,
                         const V2& xy) {
    return nearestVertex(m, welded, detail::castFront(xy.x(), xy.y()));
}

// Ordered vertex chain through 2D front-view targets (sampled every ~0.7 mm), deduplicated.
std::vector<std::int32_t> frontChain(const core::Mesh& m, const std::vector<std::int32_t>& welded,
                                     const std::vector<V2>& pts, bool closed) {
    std::vector<std::int32_t> out;
    const std::size_t n = pts.size();
    const std::size_t segs = closed ? n : n - 1;
    for (std::size_t s = 0; s < segs; ++s) {
        const V2& a = pts[s];
        const V2& b = pts[(s + 1) % n];
        const int steps = std::max(1, int(std::ceil((b - a).norm() / 0.7)));
        for (int k = 0; k < steps; ++k) {
            const std::int32_t v = frontVertex(m, welded, a + (b - a) * (double(k) / steps));
            if (out.empty() || out.back() != v) out.push_back(v);
        }
    }
    if (!closed) {
        const std::int32_t v = frontVertex(m, welded, pts.back());
        if (out.empty() || out.back() != v) out.push_back(v);
    }
    if (closed && out.size() > 1 && out.front() == out.back()) out.pop_back();
    return out;
}

// The jaw line as dlib's annotators draw it: the occluding outline of the face in a front view —
// against the background at the temples and cheeks, against the neck below the mandible (a depth
// step), never on the ears (they lie far behind the cheek: another depth step). Traced on a
// front rasterisation along image rays from the upper lip, sweeping from the subject's right at
// eye level through the chin to the left; returns 3D outline points in that order.
std::vector<V3> traceJawOutline(const core::Mesh& m) {
    const double s = 4.0;  // px per mm
    const core::View v = core::View::orthographic("front", 800, 1000, core::View::frontRotation(),
                                                  s, V3(0, -40, 0), 400, 500);
    const core::ViewBuffer buf = core::rasterizeView(m, v);
    const V3 centre3(0, -60, 0);
    const V2 c = v.project(centre3);
    // Start towards (−68, 6) in (x, y-up) head coordinates: dlib's point 0 is at about the height
    // of the outer eye corner.
    const double a0 = std::atan2(66.0, -68.0);
    const int samples = 240;
    const double jump = 8.0;  // mm of depth between neighbouring samples = an occluding edge
    const float kOutlineFacing = 0.3f;  // n·(towards camera) below which the outline starts
    std::vector<V3> out;
    for (int i = 0; i <= samples; ++i) {
        const double alpha = a0 + (3 * M_PI - 2 * a0) * double(i) / samples;
        const V2 dir(std::cos(alpha), -std::sin(alpha));  // image y points down
        V2 last = c;
        float lastDepth = std::numeric_limits<float>::quiet_NaN();
        for (double r = 0; r < 600; r += 0.5) {
            const V2 p = c + r * dir;
            const int x = int(std::lround(p.x())), y = int(std::lround(p.y()));
            if (x < 0 || y < 0 || x >= v.width || y >= v.height) break;
            const float d = buf.depthAt(x, y);
            if (!std::isfinite(d)) break;
            if (std::isfinite(lastDepth) && d > lastDepth + jump) break;
            // Where the surface turns away from the camera (jaw underside, side of the cheek)
            // shading darkens into the outline annotators follow.
            const core::Triangle& tri = m.triangles[buf.triangleAt(x, y)];
            const Eigen::Vector2f& w = buf.baryAt(x, y);
            const core::Vec3f n = ((1 - w.x() - w.y()) * m.normals[tri[0]] +
                                   w.x() * m.normals[tri[1]] + w.y() * m.normals[tri[2]])
                                      .normalized();
            if (r > 20 && n.z() < kOutlineFacing) break;
            last = V2(x, y);
            lastDepth = d;
        }
        if (!std::isfinite(lastDepth)) continue;
        const V3 cam((last.x() - v.cx) / s, (last.y() - v.cy) / s, lastDepth);
        out.push_back(v.R.transpose() * (cam - v.t));
    }
    return out;
}

// `count` points at equal arc length along a polyline.
std::vector<V3> resample(const std::vector<V3>& pts, int count) {
    std::vector<double> cum(pts.size(), 0.0);
    for (std::size_t i = 1; i < pts.size(); ++i) cum[i] = cum[i - 1] + (pts[i] - pts[i - 1]).norm();
    std::vector<V3> out;
    std::size_t k = 0;
    for (int i = 0; i < count; ++i) {
        const double target = cum.back() * i / (count - 1);
        while (k + 2 < pts.size() && cum[k + 1] < target) ++k;
        const double t =
            std::clamp((target - cum[k]) / std::max(1e-9, cum[k + 1] - cum[k]), 0.0, 1.0);
        out.push_back(pts[k] + t * (pts[k + 1] - pts[k]));
    }
    return out;
}

// Builds all annotations of the built-in head on its grid.
void annotate(HeadTemplate& t, const GridMesh& g) {
    core::Mesh& m = t.mesh;
    const std::vector<std::int32_t> welded = m.weldedIds();
    const int n = g.columns, rings = g.rings;

    // Features and per-vertex weights.
    for (const FeatureDef& d : featureDefs()) {
        Feature f;
        f.name = d.name;
        f.parent = d.parent;
        f.centre = d.centre.cast<float>();
        f.extent = d.extent.cast<float>();
        f.landmarks = d.landmarks;
        std::vector<float> w(m.vertexCount(), 1.0f);
        if (!f.parent.empty())
            for (std::size_t i = 0; i < w.size(); ++i)
                w[i] = falloff(m.positions[i].cast<double>(), d.centre, d.extent);
        m.vertexAttributes[f.weightAttribute()] = std::move(w);
        t.features.push_back(std::move(f));
    }

    // Mid-sagittal columns: n/2 (front, X = 0, Z > 0) and 0 (back).
    const int front = n / 2;
    auto frontRing = [&](int k) { return g.vertex(k, front); };
    auto pickFront = [&](double y0, double y1, auto better) {
        std::int32_t best = -1;
        for (int k = 0; k < rings; ++k) {
            const std::int32_t v = frontRing(k);
            const core::Vec3f& p = m.positions[v];
            if (p.y() < y0 || p.y() > y1) continue;
            if (best < 0 || better(p, m.positions[best])) best = v;
        }
        return best;
    };
    auto maxZ = [](const core::Vec3f& a, const core::Vec3f& b) { return a.z() > b.z(); };
    auto minZ = [](const core::Vec3f& a, const core::Vec3f& b) { return a.z() < b.z(); };
    const std::int32_t glabella = pickFront(12, 40, maxZ);
    const std::int32_t nasion = pickFront(0, m.positions[glabella].y(), minZ);
    const std::int32_t pronasale = pickFront(-45, 0, maxZ);
    // The deepest midline point under the nose bounds the search for the labrale superius; it
    // lies in a notch behind the columella that the alae hide in a side view, so the subnasale
    // proper is chosen below on the visible outline.
    const std::int32_t noseNotch = pickFront(-50, m.positions[pronasale].y() - 5, minZ);
    const std::int32_t stomion = pickFront(detail::kMouthY - 3, detail::kMouthY + 3, minZ);
    const std::int32_t labSup =
        pickFront(m.positions[stomion].y(), m.positions[noseNotch].y() - 4, maxZ);
    // Subnasale as a profile detector sees it (docs/detection.md): the nose–lip junction, the
    // midline vertex deepest behind the chord pronasale → labrale superius among those that lie
    // on the side-view outline (within 1.5 mm of the most forward surface point at their height).
    std::int32_t subnasale = noseNotch;
    {
        const core::Vec3f& a = m.positions[pronasale];
        const core::Vec3f& b = m.positions[labSup];
        const V2 chord = V2(b.z() - a.z(), b.y() - a.y()).normalized();
        double deepest = -std::numeric_limits<double>::infinity();
        for (int k = 0; k < rings; ++k) {
            const std::int32_t v = frontRing(k);
            const core::Vec3f& p = m.positions[v];
            if (p.z() <= 0 || p.y() >= a.y() - 5 || p.y() <= b.y() + 2) continue;
            float outlineZ = -std::numeric_limits<float>::max();
            for (const core::Vec3f& q : m.positions)
                if (std::abs(q.y() - p.y()) < 0.4f) outlineZ = std::max(outlineZ, q.z());
            if (p.z() < outlineZ - 1.5f) continue;  // hidden behind the alae in profile
            const V2 d(p.z() - a.z(), p.y() - a.y());
            const double depth = chord.y() * d.x() - chord.x() * d.y();  // > 0 behind the chord
            if (depth > deepest) {
                deepest = depth;
                subnasale = v;
            }
        }
    }
    const std::int32_t labInf = pickFront(-84, m.positions[stomion].y(), maxZ);
    const std::int32_t pogonion = pickFront(-112, -88, maxZ);
    std::int32_t menton = -1;
    {
        // Lowest point of the chin, taken as a profile detector finds it (docs/detection.md):
        // the extreme in the direction 15° from "down" towards anterior, within 25 mm behind the
        // pogonion (the submental line may keep descending towards the neck further back).
        const double tilt = 15.0 * 3.14159265358979 / 180.0;
        auto key = [&](const core::Vec3f& p) {
            return -p.y() * std::cos(tilt) + p.z() * std::sin(tilt);
        };
        for (int k = 0; k < rings; ++k) {
            const std::int32_t v = frontRing(k);
            const core::Vec3f& p = m.positions[v];
            if (p.z() > m.positions[pogonion].z() - 25 && p.y() < -80 &&
                (menton < 0 || key(p) > key(m.positions[menton])))
                menton = v;
        }
    }
    std::int32_t opisthocranion = -1;
    for (int k = 0; k < rings; ++k) {
        const std::int32_t v = g.vertex(k, 0);
        const core::Vec3f& p = m.positions[v];
        if (p.y() > -40 && (opisthocranion < 0 || p.z() < m.positions[opisthocranion].z()))
            opisthocranion = v;
    }
    const std::int32_t tragusLeft = nearestVertex(m, welded, V3(77, -14, -3));
    const std::int32_t tragusRight = nearestVertex(m, welded, V3(-77, -14, -3));
    t.profile = {{"vertex", g.poleVertex(front)},
                 {"glabella", glabella},
                 {"nasion", nasion},
                 {"pronasale", pronasale},
                 {"subnasale", subnasale},
                 {"labrale_superius", labSup},
                 {"stomion", stomion},
                 {"labrale_inferius", labInf},
                 {"pogonion", pogonion},
                 {"menton", menton},
                 {"opisthocranion", opisthocranion},
                 {"tragus_left", tragusLeft},
                 {"tragus_right", tragusRight}};
    for (auto& [name, v] : t.profile) v = welded[v];

    // Front landmarks: inner points by ray casting the targets; jaw 0–16 on the outline.
    const auto targets = frontTargets();
    for (int i = 17; i < kFrontLandmarkCount; ++i)
        t.front[i].vertex = frontVertex(m, welded, targets[i]);
    const std::vector<V3> outline = traceJawOutline(m);
    {
        const std::vector<V3> jawPts = resample(outline, 17);
        for (int i = 0; i <= 8; ++i) {
            // Trace the right half and mirror it, so the pairs are exact mirror vertices.
            const std::int32_t v = nearestVertex(m, welded, jawPts[i]);
            t.front[i] = {v, true};
            const core::Vec3f& p = m.positions[v];
            t.front[16 - i] = {nearestVertex(m, welded, V3(-p.x(), p.y(), p.z())), true};
        }
        if (m.positions[t.front[8].vertex].x() != 0)  // the chin point belongs on the midline
            t.front[8].vertex = nearestVertex(m, welded, V3(0, jawPts[8].y(), jawPts[8].z()));
    }

    // Contours.
    {
        Contour c{"profile_line", {}, false};  // front column up, over the crown, back column down
        for (int k = 0; k < rings; ++k) c.vertices.push_back(g.vertex(k, front));
        c.vertices.push_back(g.poleVertex(front));
        for (int k = rings - 1; k >= 0; --k) c.vertices.push_back(g.vertex(k, 0));
        t.contours.push_back(std::move(c));
    }
    auto ringExtreme = [&](int k, auto key) {
        std::int32_t best = g.vertex(k, 0);
        for (int j = 0; j < n; ++j)
            if (key(m.positions[g.vertex(k, j)]) > key(m.positions[best])) best = g.vertex(k, j);
        return best;
    };
    {
        // Silhouettes seen by the front (extreme ±X per ring) and profile (extreme ±Z) cameras,
        // from the neck on one side over the crown to the neck on the other.
        Contour fs{"front_silhouette", {}, false}, ps{"profile_silhouette", {}, false};
        for (int k = 0; k < rings; ++k) {
            fs.vertices.push_back(ringExtreme(k, [](const core::Vec3f& p) { return -p.x(); }));
            ps.vertices.push_back(ringExtreme(k, [](const core::Vec3f& p) { return p.z(); }));
        }
        fs.vertices.push_back(g.poleVertex(front));
        ps.vertices.push_back(g.poleVertex(front));
        for (int k = rings - 1; k >= 0; --k) {
            fs.vertices.push_back(ringExtreme(k, [](const core::Vec3f& p) { return p.x(); }));
            ps.vertices.push_back(ringExtreme(k, [](const core::Vec3f& p) { return -p.z(); }));
        }
        for (auto& v : fs.vertices) v = welded[v];
        for (auto& v : ps.vertices) v = welded[v];
        t.contours.push_back(std::move(fs));
        t.contours.push_back(std::move(ps));
    }
    {
        // Jaw line: the face outline from the right ear level through the menton to the left.
        Contour jaw{"jaw", {}, false};
        auto add = [&](std::int32_t v) {
            if (v >= 0 && (jaw.vertices.empty() || jaw.vertices.back() != v))
                jaw.vertices.push_back(v);
        };
        for (const V3& p : outline) add(nearestVertex(m, welded, p));
        t.contours.push_back(std::move(jaw));
    }
    auto eyeLoop = [&](bool left) {
        std::vector<V2> pts;
        for (int i = 0; i <= 16; ++i) pts.push_back(eyeTarget(-0.97 + 1.94 * i / 16, true, left));
        for (int i = 15; i >= 1; --i) pts.push_back(eyeTarget(-0.97 + 1.94 * i / 16, false, left));
        return frontChain(m, welded, pts, true);
    };
    t.contours.push_back({"right_eye", eyeLoop(false), true});
    t.contours.push_back({"left_eye", eyeLoop(true), true});
    auto chain = [&](int a, int b, bool closed) {
        std::vector<V2> pts;
        for (int i = a; i <= b; ++i) pts.push_back(targets[i]);
        return frontChain(m, welded, pts, closed);
    };
    t.contours.push_back({"outer_lips", chain(48, 59, true), true});
    t.contours.push_back({"inner_lips", chain(60, 67, true), true});
    t.contours.push_back({"right_brow", chain(17, 21, false), false});
    t.contours.push_back({"left_brow", chain(22, 26, false), false});
    t.contours.push_back({"nose_bridge", chain(27, 30, false), false});
    t.contours.push_back({"nostrils", chain(31, 35, false), false});
}

}  // namespace

const std::vector<std::string>& profileLandmarkNames() {
    static const std::vector<std::string> names = {
        "vertex",           "glabella",    "nasion",           "pronasale", "subnasale",
        "labrale_superius", "stomion",     "labrale_inferius", "pogonion",  "menton",
        "opisthocranion",   "tragus_left", "tragus_right"};
    return names;
}

std::string frontLandmarkMeaning(int i) {
    if (i < 0 || i >= kFrontLandmarkCount) return {};
    if (i < 8) return "jaw line, right side (" + std::to_string(i) + " of 0-7 from ear level down)";
    if (i == 8) return "jaw line, menton (bottom of the chin)";
    if (i <= 16)
        return "jaw line, left side (" + std::to_string(16 - i) + " of 0-7 from ear level down)";
    static const char* const names[] = {"right brow, outer end",
                                        "right brow",
                                        "right brow, middle",
                                        "right brow",
                                        "right brow, inner end",
                                        "left brow, inner end",
                                        "left brow",
                                        "left brow, middle",
                                        "left brow",
                                        "left brow, outer end",
                                        "nose bridge, top (nasion)",
                                        "nose bridge",
                                        "nose bridge",
                                        "nose tip (pronasale)",
                                        "right alar base",
                                        "right nostril",
                                        "subnasale (columella base)",
                                        "left nostril",
                                        "left alar base",
                                        "right eye, outer corner",
                                        "right eye, upper lid outer",
                                        "right eye, upper lid inner",
                                        "right eye, inner corner",
                                        "right eye, lower lid inner",
                                        "right eye, lower lid outer",
                                        "left eye, inner corner",
                                        "left eye, upper lid inner",
                                        "left eye, upper lid outer",
                                        "left eye, outer corner",
                                        "left eye, lower lid outer",
                                        "left eye, lower lid inner",
                                        "mouth, right corner",
                                        "upper lip, right",
                                        "upper lip, right peak of the bow",
                                        "upper lip, centre",
                                        "upper lip, left peak of the bow",
                                        "upper lip, left",
                                        "mouth, left corner",
                                        "lower lip, left",
                                        "lower lip, left of centre",
                                        "lower lip, centre",
                                        "lower lip, right of centre",
                                        "lower lip, right",
                                        "inner lips, right corner",
                                        "upper inner lip, right",
                                        "upper inner lip, centre",
                                        "upper inner lip, left",
                                        "inner lips, left corner",
                                        "lower inner lip, left",
                                        "lower inner lip, centre",
                                        "lower inner lip, right"};
    return names[i - 17];
}

std::int32_t HeadTemplate::landmarkVertex(std::string_view name) const {
    if (!name.empty() &&
        std::all_of(name.begin(), name.end(), [](char c) { return c >= '0' && c <= '9'; })) {
        const int i = std::stoi(std::string(name));
        return i < kFrontLandmarkCount ? front[i].vertex : -1;
    }
    for (const auto& [n, v] : profile)
        if (n == name) return v;
    return -1;
}

const Contour* HeadTemplate::contour(std::string_view name) const {
    for (const Contour& c : contours)
        if (c.name == name) return &c;
    return nullptr;
}

const Feature* HeadTemplate::feature(std::string_view name) const {
    for (const Feature& f : features)
        if (f.name == name) return &f;
    return nullptr;
}

const std::vector<float>* HeadTemplate::weights(std::string_view name) const {
    auto it = mesh.vertexAttributes.find("weight." + std::string(name));
    return it == mesh.vertexAttributes.end() ? nullptr : &it->second;
}

HeadTemplate generateTemplate(const TemplateParams& params) {
    HeadTemplate t;
    const detail::GridMesh grid = detail::generateGrid(params);
    t.mesh = detail::gridToMesh(grid);
    annotate(t, grid);
    return t;
}

const HeadTemplate& builtinTemplate() {
    static const HeadTemplate tmpl = generateTemplate();
    return tmpl;
}

}  // namespace headbooth::pipeline::model
