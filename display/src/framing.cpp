#include "framing.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

namespace headbooth::display::detail {

using pipeline::core::Mesh;
using pipeline::core::View;

namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

TurningEnvelope turningEnvelope(const std::vector<const Mesh*>& meshes, const Eigen::Vector3f& axis,
                                int slabs, int sides) {
    TurningEnvelope env;
    slabs = std::max(1, slabs);
    sides = std::max(3, sides);
    double y0 = std::numeric_limits<double>::infinity(), y1 = -y0;
    for (const Mesh* m : meshes)
        for (const auto& p : m->positions) {
            y0 = std::min(y0, double(p.y()));
            y1 = std::max(y1, double(p.y()));
        }
    if (!(y1 >= y0)) return env;
    const double dh = std::max((y1 - y0) / slabs, 1e-6);
    auto slabOf = [&](double y) { return std::clamp(int((y - y0) / dh), 0, slabs - 1); };
    auto radius = [&](const Eigen::Vector3f& p) {
        return std::hypot(double(p.x() - axis.x()), double(p.z() - axis.z()));
    };
    std::vector<double> r(std::size_t(slabs), -1.0);
    for (const Mesh* m : meshes) {
        for (const auto& p : m->positions) {  // also covers meshes without triangles
            double& s = r[std::size_t(slabOf(p.y()))];
            s = std::max(s, radius(p));
        }
        for (const auto& t : m->triangles) {
            const auto &a = m->positions[t[0]], &b = m->positions[t[1]], &c = m->positions[t[2]];
            const double rm = std::max({radius(a), radius(b), radius(c)});
            const int s0 = slabOf(std::min({a.y(), b.y(), c.y()}));
            const int s1 = slabOf(std::max({a.y(), b.y(), c.y()}));
            for (int s = s0; s <= s1; ++s) r[std::size_t(s)] = std::max(r[std::size_t(s)], rm);
        }
    }
    env.centre = Eigen::Vector3d(axis.x(), 0.5 * (y0 + y1), axis.z());
    const double grow = 1.0 / std::cos(kPi / sides);  // the polygon circumscribes the circle
    for (int s = 0; s < slabs; ++s) {
        if (r[std::size_t(s)] < 0) continue;
        const double rr = r[std::size_t(s)] * grow;
        for (const double y : {y0 + s * dh, s + 1 == slabs ? y1 : y0 + (s + 1) * dh})
            for (int k = 0; k < sides; ++k) {
                const double a = 2 * kPi * k / sides;
                env.corners.emplace_back(rr * std::cos(a), y - env.centre.y(), rr * std::sin(a));
                env.radius = std::max(env.radius, env.corners.back().norm());
            }
    }
    return env;
}

Eigen::Matrix3d turntableRotation(double tiltDegrees, double angleDegrees) {
    // Tilt: camera raised above the centre, looking down (rotation about head +X).
    // Turntable: rotation about the head's +Y through the centre; positive turns +Z towards +X.
    const double tilt = tiltDegrees * kPi / 180.0, a = angleDegrees * kPi / 180.0;
    const Eigen::Matrix3d rx = Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()).toRotationMatrix();
    const Eigen::Matrix3d ry = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();
    return View::frontRotation() * rx * ry;
}

Framing frameEnvelope(const TurningEnvelope& env, const TurntableOptions& o, int width,
                      int height) {
    Framing f;
    f.width = width;
    f.height = height;
    const double fov = std::clamp(o.fovYDegrees, 1.0, 120.0) * kPi / 180.0;
    f.focal = 0.5 * height / std::tan(0.5 * fov);
    f.cx = 0.5 * width;
    f.cy = 0.5 * height;
    f.distance = o.distanceMm > 0 ? o.distanceMm : 1000.0;
    if (env.empty() || width < 1 || height < 1) return f;
    const double fill = std::clamp(o.fill, 0.05, 1.0);
    // The envelope is the same at every turn angle: frame it once, un-turned.
    const Eigen::Matrix3d R = turntableRotation(o.tiltDegrees, 0.0);
    std::vector<Eigen::Vector3d> q;
    q.reserve(env.corners.size());
    double nearest = 0;  // smallest distance that keeps every corner 1 mm in front of the camera
    for (const auto& c : env.corners) {
        q.push_back(R * c);
        nearest = std::max(nearest, 1.0 - q.back().z());
    }
    struct Extent {
        double u0, u1, v0, v1;
    };
    auto extent = [&](double d) {
        Extent e{1e300, -1e300, 1e300, -1e300};
        for (const auto& p : q) {
            const double iz = 1.0 / (p.z() + d), u = p.x() * iz, v = p.y() * iz;
            e.u0 = std::min(e.u0, u);
            e.u1 = std::max(e.u1, u);
            e.v0 = std::min(e.v0, v);
            e.v1 = std::max(e.v1, v);
        }
        return e;
    };
    auto fits = [&](double d) {
        const Extent e = extent(d);
        return f.focal * (e.u1 - e.u0) <= fill * width && f.focal * (e.v1 - e.v0) <= fill * height;
    };
    // The projection shrinks as the camera moves back: bisect for the closest distance that fits.
    double lo = nearest, hi = std::max(2.0 * nearest, 100.0);
    while (!fits(hi) && hi < 1e8) hi *= 2;
    if (fits(lo)) hi = lo;
    for (int i = 0; i < 60 && hi - lo > 1e-3; ++i) {
        const double mid = 0.5 * (lo + hi);
        (fits(mid) ? hi : lo) = mid;
    }
    f.distance = std::max(hi, o.distanceMm);
    const Extent e = extent(f.distance);
    f.cx = 0.5 * width - f.focal * 0.5 * (e.u0 + e.u1);
    f.cy = 0.5 * height - f.focal * 0.5 * (e.v0 + e.v1);
    return f;
}

View turntableView(const TurningEnvelope& env, const Framing& f, double tiltDegrees,
                   double angleDegrees) {
    View v =
        View::pinhole("turntable", f.width, f.height, turntableRotation(tiltDegrees, angleDegrees),
                      f.focal, env.centre, f.distance);
    v.cx = f.cx;
    v.cy = f.cy;
    return v;
}

}  // namespace headbooth::display::detail
