#include "head_field.h"

#include <algorithm>
#include <cmath>

namespace headbooth::pipeline::model::detail {

namespace {

// Distance bound for an axis-aligned ellipsoid (Quilez's k0·(k0 − 1)/k1 estimate).
double ellipsoid(const V3& p, const V3& r) {
    const double k0 = (p.array() / r.array()).matrix().norm();
    const double k1 = (p.array() / (r.array() * r.array())).matrix().norm();
    return k1 > 0 ? k0 * (k0 - 1.0) / k1 : -r.minCoeff();
}

double sphere(const V3& p, double r) {
    return p.norm() - r;
}

double capsule(const V3& p, const V3& a, const V3& b, double r) {
    const V3 pa = p - a, ba = b - a;
    const double h = std::clamp(pa.dot(ba) / ba.squaredNorm(), 0.0, 1.0);
    return (pa - ba * h).norm() - r;
}

// Capsule whose radius varies linearly from ra (at a) to rb (at b).
double taperedCapsule(const V3& p, const V3& a, const V3& b, double ra, double rb) {
    const V3 pa = p - a, ba = b - a;
    const double h = std::clamp(pa.dot(ba) / ba.squaredNorm(), 0.0, 1.0);
    return (pa - ba * h).norm() - (ra + (rb - ra) * h);
}

// Polynomial smooth minimum / maximum with blend width k (mm).
double smin(double a, double b, double k) {
    const double h = std::max(k - std::abs(a - b), 0.0) / k;
    return std::min(a, b) - h * h * k * 0.25;
}
double smax(double a, double b, double k) {
    return -smin(-a, -b, k);
}

// Rotation about the x axis by `a` radians applied to p (y→z positive).
V3 rotX(const V3& p, double a) {
    const double c = std::cos(a), s = std::sin(a);
    return {p.x(), c * p.y() - s * p.z(), s * p.y() + c * p.z()};
}

// Eye fissure as a 2D region (negative inside the opening) for the eye at +x.
double eyeOpening(double ax, double y) {
    const double ex = ax - kEyeX;
    const double t = ex / kEyeHalfWidth;
    const double ey = y - kEyeY - kEyeTilt * ex;
    const double f = std::pow(std::max(0.0, 1.0 - t * t), 0.7);
    const double up = ey - kEyeUpper * f, down = -ey - kEyeLower * f;
    return std::max({std::abs(ex) - kEyeHalfWidth, up, down});
}

}  // namespace

Eigen::Vector2d eyeMargin(double t, bool upper) {
    const double ex = t * kEyeHalfWidth;
    const double f = std::pow(std::max(0.0, 1.0 - t * t), 0.7);
    const double ey = upper ? kEyeUpper * f : -kEyeLower * f;
    return {kEyeX + ex, kEyeY + kEyeTilt * ex + ey};
}

double headField(const V3& p) {
    const V3 q(std::abs(p.x()), p.y(), p.z());  // bilateral features use |x|

    // Cranium, forehead and occiput.
    double d = ellipsoid(q - V3(0, 28, -1), V3(74, 88, 92));
    d = smin(d, ellipsoid(q - V3(0, 44, 30), V3(64, 60, 61)), 20);
    d = smin(d, ellipsoid(q - V3(0, 14, -33), V3(64, 62, 60)), 20);
    // Temples are slightly flatter than the ellipsoid: a gentle cut-in above the cheekbones.
    d = smax(d, -ellipsoid(q - V3(86, 26, 40), V3(20, 28, 30)), 14);

    // Midface (maxilla), cheekbones, cheeks.
    d = smin(d, ellipsoid(q - V3(0, -24, 30), V3(58, 44, 58)), 18);
    d = smin(d, ellipsoid(q - V3(50, -7, 50), V3(17, 12, 22)), 18);
    d = smin(d, ellipsoid(q - V3(34, -36, 52), V3(20, 20, 23)), 20);

    // Mandible: bodies from gonion to chin, rami up to the ear, and the chin.
    d = smin(d, taperedCapsule(q, V3(50, -82, -6), V3(16, -103, 64), 11, 11), 22);
    d = smin(d, capsule(q, V3(51, -82, -6), V3(56, -30, -10), 12), 18);
    // Symphysis: fills the lower face between the lower lip and the chin.
    d = smin(d, ellipsoid(q - V3(0, -86, 60), V3(34, 22, 21)), 16);
    // Lower cheeks (buccal soft tissue) between cheek, jaw and chin.
    d = smin(d, ellipsoid(q - V3(38, -70, 42), V3(20, 24, 30)), 18);
    d = smin(d, ellipsoid(q - V3(0, -99, 72), V3(21, 15, 18)), 14);

    // Neck: elliptic cylinder capped softly inside the head; a short blend keeps the jaw line.
    {
        const double ex = q.x() / 54.0, ez = (q.z() + 12.0) / 52.0;
        const double cyl = (std::sqrt(ex * ex + ez * ez) - 1.0) * 52.0;
        const double neck = smax(cyl, q.y() + 30.0, 20);
        d = smin(d, neck, 14);
    }

    // Brow ridge.
    d = smin(d, ellipsoid(q - V3(0, 22, 80), V3(56, 11, 16)), 16);
    d = smin(d, ellipsoid(q - V3(30, 18, 74), V3(24, 8, 13)), 14);

    // Eye sockets.
    d = smax(d, -ellipsoid(q - V3(kEyeX, 0, 86), V3(18, 10, 15)), 7);

    // Nose: dorsum from nasion to tip, tip, alae, nostrils.
    {
        double nose = taperedCapsule(q, V3(0, 12, 82), V3(0, -25, 99), 7.5, 9.0);
        nose = smin(nose, sphere(q - V3(0, -30, 100.5), 10.5), 5);
        nose = smin(nose, ellipsoid(q - V3(11, -37, 91), V3(7, 6.5, 8)), 4);
        d = smin(d, nose, 5);
        d = smax(d, -ellipsoid(q - V3(6.5, -41.5, 99), V3(3.5, 2.2, 5.5)), 1.5);
    }

    // Perioral mass (orbicularis oris) under the lips: fills the mouth corners.
    d = smin(d, ellipsoid(q - V3(0, -63, 68), V3(36, 22, 22)), 12);
    // Upper-lip skin and vermilion, lower lip, mouth slit.
    d = smin(d, ellipsoid(q - V3(0, -51, 82), V3(27, 12, 13.5)), 8);
    d = smin(d, ellipsoid(q - V3(0, -59, 87), V3(23, 5, 9)), 4);
    d = smin(d, ellipsoid(q - V3(0, -71.5, 84), V3(22, 7.5, 11)), 7);
    d = smax(d, -ellipsoid(q - V3(0, kMouthY, 97), V3(kMouthHalfWidth - 0.5, 0.7, 6)), 1.0);

    // Ears: tilted shell, lobe, concha bowl, tragus.
    {
        double ear = ellipsoid(rotX(q - V3(71, -12, -18), 0.26), V3(9, 31, 18));
        ear = smin(ear, ellipsoid(q - V3(72, -40, -14), V3(6, 8, 8)), 4);
        ear = smax(ear, -ellipsoid(rotX(q - V3(81, -16, -15), 0.26), V3(6, 12, 8.5)), 2);
        ear = smin(ear, ellipsoid(q - V3(73, -14, -3), V3(4, 5, 4)), 2);
        d = smin(d, ear, 9);
    }

    // Eyes: eyeball with cornea, and an eyelid shell with the fissure cut out.
    {
        const V3 e = q - V3(kEyeX, kEyeY, kEyeZ);
        double eye = smin(sphere(e, kEyeballR), sphere(q - V3(kEyeX, kEyeY, kEyeZ + 7.5), 7), 1);
        const double lid = smax(sphere(e, kLidR), -eyeOpening(q.x(), q.y()), 0.8);
        eye = std::min(eye, lid);
        d = smin(d, eye, 1.5);
    }
    return d;
}

}  // namespace headbooth::pipeline::model::detail
