#include "headbooth/pipeline/register/registration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>

#include <Eigen/Dense>

namespace headbooth::pipeline::registration {

namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Matrix3d rollAboutOpticalAxis(double theta) {
    Eigen::Matrix3d Rz;
    Rz << std::cos(theta), -std::sin(theta), 0, std::sin(theta), std::cos(theta), 0, 0, 0, 1;
    return Rz;
}

// Angle that rotates the image "up" direction (0, -1) onto unit vector d.
double rollFromUp(const Eigen::Vector2d& d) {
    return std::atan2(d.x(), -d.y());
}

Eigen::Vector2d mean(const std::vector<Eigen::Vector2d>& pts) {
    Eigen::Vector2d m = Eigen::Vector2d::Zero();
    for (const auto& p : pts) m += p;
    return m / static_cast<double>(pts.size());
}

Eigen::Vector2d centroid(const std::array<Eigen::Vector2d, 68>& f, int first, int last) {
    Eigen::Vector2d m = Eigen::Vector2d::Zero();
    for (int i = first; i <= last; ++i) m += f[i];
    return m / (last - first + 1);
}

// Row of the first/last mask pixel along the line p0 + t·dir (t in px), scanning outwards.
std::optional<Eigen::Vector2d> maskExtreme(const core::Image8& mask, const Eigen::Vector2d& p0,
                                           const Eigen::Vector2d& dir) {
    if (mask.empty()) return std::nullopt;
    std::optional<Eigen::Vector2d> last;
    const double maxT = std::hypot(mask.width, mask.height);
    for (double t = 0; t < maxT; t += 0.5) {
        const Eigen::Vector2d p = p0 + t * dir;
        const int x = static_cast<int>(std::lround(p.x())),
                  y = static_cast<int>(std::lround(p.y()));
        if (x < 0 || y < 0 || x >= mask.width || y >= mask.height) break;
        if (mask.at(x, y) > 127) last = p;
    }
    return last;
}

}  // namespace

namespace {

double wendland(double r, double R) {
    if (r >= R) return 0.0;
    const double q = 1.0 - r / R;
    return q * q * q * q * (4.0 * r / R + 1.0);
}

}  // namespace

Eigen::Vector2d CorrectionWarp::offset(const Eigen::Vector2d& px) const {
    Eigen::Vector2d d = Eigen::Vector2d::Zero();
    for (std::size_t k = 0; k < centres.size(); ++k)
        d += wendland((px - centres[k]).norm(), radiusPx) * weights[k];
    return d;
}

double CorrectionWarp::maxOffsetPx() const {
    double m = 0;
    for (const auto& c : centres) m = std::max(m, offset(c).norm());
    return m;
}

CorrectionWarp fitCorrectionWarp(const std::vector<Eigen::Vector2d>& from,
                                 const std::vector<Eigen::Vector2d>& to, double radiusPx,
                                 double smoothing) {
    CorrectionWarp w;
    w.radiusPx = radiusPx;
    if (from.size() != to.size() || from.empty() || !(radiusPx > 0)) return w;
    std::vector<Eigen::Vector2d> sum;
    std::vector<int> count;
    for (std::size_t i = 0; i < from.size(); ++i) {
        if (!from[i].allFinite() || !to[i].allFinite()) continue;
        std::size_t k = 0;
        while (k < w.centres.size() && (w.centres[k] - from[i]).norm() >= 1.0) ++k;
        if (k == w.centres.size()) {
            w.centres.push_back(from[i]);
            sum.push_back(Eigen::Vector2d::Zero());
            count.push_back(0);
        }
        sum[k] += to[i] - from[i];
        ++count[k];
    }
    const int m = w.size();
    if (m == 0) return w;
    Eigen::MatrixXd L(m, m), rhs(m, 2);
    for (int i = 0; i < m; ++i) {
        for (int j = 0; j < m; ++j)
            L(i, j) = wendland((w.centres[i] - w.centres[j]).norm(), radiusPx);
        L(i, i) += std::max(0.0, smoothing);
        rhs.row(i) = (sum[i] / count[i]).transpose();
    }
    const Eigen::MatrixXd W = L.ldlt().solve(rhs);
    if (!W.allFinite()) {
        w.centres.clear();
        return w;
    }
    for (int i = 0; i < m; ++i) w.weights.push_back(W.row(i).transpose());
    return w;
}

const std::vector<MidlinePair>& midlinePairs() {
    static const std::vector<MidlinePair> pairs = {
        {27, "nasion"},  {30, "pronasale"},        {33, "subnasale"}, {51, "labrale_superius"},
        {62, "stomion"}, {57, "labrale_inferius"}, {8, "menton"},
    };
    return pairs;
}

namespace {

/// Viewing ray of pixel `px` in the frame the view maps from (head or rig frame): origin the
/// camera centre, unit direction.
struct Ray {
    Eigen::Vector3d o, d;
};
Ray rayOf(const core::View& v, const Eigen::Vector2d& px) {
    const Eigen::Vector3d dc((px.x() - v.cx) / v.fx, (px.y() - v.cy) / v.fy, 1.0);
    return {v.centre(), (v.R.transpose() * dc).normalized()};
}
/// Intersection of a ray with the plane n·X = c (nullopt when parallel).
std::optional<Eigen::Vector3d> onPlane(const Ray& r, const Eigen::Vector3d& n, double c) {
    const double den = n.dot(r.d);
    if (std::abs(den) < 1e-9) return std::nullopt;
    return r.o + (c - n.dot(r.o)) / den * r.d;
}
/// Mid-point of the closest approach of two rays (triangulation; nullopt when parallel).
std::optional<Eigen::Vector3d> closestApproach(const Ray& a, const Ray& b) {
    const Eigen::Vector3d w = a.o - b.o;
    const double A = a.d.dot(a.d), B = a.d.dot(b.d), C = b.d.dot(b.d), D = a.d.dot(w),
                 E = b.d.dot(w);
    const double den = A * C - B * B;
    if (std::abs(den) < 1e-9) return std::nullopt;
    const double s = (B * E - C * D) / den, t = (A * E - B * D) / den;
    return 0.5 * ((a.o + s * a.d) + (b.o + t * b.d));
}

}  // namespace

Eigen::Vector2d frontPixelToXY(const core::View& v, const Eigen::Vector2d& px, double z) {
    if (v.projection == core::Projection::Pinhole) {
        if (auto p = onPlane(rayOf(v, px), Eigen::Vector3d::UnitZ(), z)) return p->head<2>();
        return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
    }
    const Eigen::Vector2d c = (px - Eigen::Vector2d(v.cx, v.cy)) / v.scale - v.t.head<2>();
    const Eigen::Matrix2d A = v.R.block<2, 2>(0, 0);  // camera xy from head X, Y
    return A.inverse() * c;
}

Eigen::Vector2d profilePixelToYZ(const core::View& v, const Eigen::Vector2d& px, double x) {
    if (v.projection == core::Projection::Pinhole) {
        if (auto p = onPlane(rayOf(v, px), Eigen::Vector3d::UnitX(), x)) return p->tail<2>();
        return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
    }
    const Eigen::Vector2d c = (px - Eigen::Vector2d(v.cx, v.cy)) / v.scale - v.t.head<2>();
    const Eigen::Matrix2d A = v.R.block<2, 2>(0, 1);  // camera xy from head Y, Z
    return A.inverse() * c;
}

namespace {

/// The front symmetry line (PCA of mid-line landmarks and mid-points of symmetric pairs): unit
/// image direction `up` (chin → brow), a point on it, and the pupils' mid-point.
struct Symmetry {
    Eigen::Vector2d up, mean, pupils;
};
Result<Symmetry> frontSymmetry(const std::array<Eigen::Vector2d, 68>& f) {
    std::vector<Eigen::Vector2d> mid = {f[27], f[28], f[29], f[30], f[33], f[51], f[57], f[8]};
    for (auto [a, b] : {std::pair{36, 45}, {39, 42}, {31, 35}, {48, 54}, {17, 26}, {21, 22}})
        mid.push_back(0.5 * (f[a] + f[b]));
    const Eigen::Vector2d m = mean(mid);
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const auto& p : mid) cov += (p - m) * (p - m).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
    Eigen::Vector2d up = es.eigenvectors().col(1);  // largest spread: along the face
    if (up.dot(f[27] - f[8]) < 0) up = -up;
    if (!up.allFinite() || (f[27] - f[8]).norm() < 10)
        return makeError(Errc::RegistrationFailed,
                         "front image: the face landmarks are degenerate");
    return Symmetry{up, m, 0.5 * (centroid(f, 36, 41) + centroid(f, 42, 47))};
}

/// RegistrationParams::minProfileHeightToLength: the profile's vertex → menton height across its
/// glabella → opisthocranion axis, against the length of that axis. Profiles without these four
/// points are left to the mid-line count.
Result<void> checkProfileProportions(const Observations& obs, double minRatio) {
    const auto& p = obs.profile;
    for (const char* name : {"vertex", "menton", "glabella", "opisthocranion"})
        if (!p.count(name)) return {};
    const Eigen::Vector2d axis = p.at("opisthocranion") - p.at("glabella");
    const double length = axis.norm();
    if (!(length > 0)) return {};
    const Eigen::Vector2d u = axis / length, d = p.at("menton") - p.at("vertex");
    const double height = std::abs(u.x() * d.y() - u.y() * d.x());
    if (!std::isfinite(height) || !std::isfinite(length) || height >= minRatio * length) return {};
    char text[400];
    std::snprintf(text, sizeof text,
                  "profile image: the face points sit too high on the head outline: the head they "
                  "give is %.2f times as high (vertex to menton, %.0f px) as it is long (glabella "
                  "to opisthocranion, %.0f px), less than %.2f, so the nose and chin were found "
                  "on the brow or the nose (or long hair at the back was taken for the skull); "
                  "retake with the subject side-on and the face lit",
                  height / length, height, length, minRatio);
    return makeError(Errc::MissingMidline, text);
}

/// Pinhole registration with a calibrated rig (see registration.h).
Result<Registration> registerPinhole(const Observations& obs, const model::HeadTemplate& T,
                                     const RegistrationParams& params, const Rig& rig) {
    auto size = [](int w, int h) { return std::to_string(w) + "x" + std::to_string(h); };
    if (obs.frontWidth != rig.front.width || obs.frontHeight != rig.front.height)
        return makeError(Errc::RigMismatch, "front photograph is " +
                                                size(obs.frontWidth, obs.frontHeight) +
                                                ", the calibrated rig's front camera " +
                                                size(rig.front.width, rig.front.height) +
                                                "; recalibrate (headbooth calibrate rig)");
    if (obs.profileWidth != rig.profile.width || obs.profileHeight != rig.profile.height)
        return makeError(Errc::RigMismatch, "profile photograph is " +
                                                size(obs.profileWidth, obs.profileHeight) +
                                                ", the calibrated rig's profile camera " +
                                                size(rig.profile.width, rig.profile.height) +
                                                "; recalibrate (headbooth calibrate rig)");
    if (obs.side != rig.side)
        return makeError(Errc::RigMismatch, std::string("the profile photograph sees the ") +
                                                core::toString(obs.side) +
                                                " side, the rig was calibrated for the " +
                                                core::toString(rig.side) + " side");
    const auto& f = obs.front;
    auto sym = frontSymmetry(f);
    if (!sym) return sym.error();
    const Eigen::Vector2d up = sym->up;
    // Head axes in the front camera's frame: Y along the symmetry line in the image plane,
    // Z towards the camera, X = Y × Z (the subject's left = image right).
    const core::View& F = rig.front;
    const Eigen::Vector3d Yc = Eigen::Vector3d(up.x() / F.fx, up.y() / F.fy, 0).normalized();
    const Eigen::Vector3d Zc(0, 0, -1);
    const Eigen::Vector3d Xc = Yc.cross(Zc);
    Eigen::Matrix3d Rhr;  // head → rig rotation: columns = head axes in the rig frame
    Rhr.col(0) = F.R.transpose() * Xc;
    Rhr.col(1) = F.R.transpose() * Yc;
    Rhr.col(2) = F.R.transpose() * Zc;
    const Eigen::Vector3d X = Rhr.col(0), Y = Rhr.col(1), Z = Rhr.col(2);
    auto V = [&](std::int32_t i) -> Eigen::Vector3d { return T.mesh.positions[i].cast<double>(); };

    // Symmetry plane X·P = x0 through the triangulated mid-line points.
    double sumX = 0;
    int nTri = 0;
    std::string missing;
    for (const auto& mp : midlinePairs()) {
        auto it = obs.profile.find(mp.profile);
        if (it == obs.profile.end()) {
            missing += std::string(missing.empty() ? "" : ", ") + mp.profile;
            continue;
        }
        if (auto P =
                closestApproach(rayOf(rig.front, f[mp.front]), rayOf(rig.profile, it->second))) {
            sumX += X.dot(*P);
            ++nTri;
        }
    }
    if (nTri < params.minMidlinePairs)
        return makeError(Errc::MissingMidline, "profile image: only " + std::to_string(nTri) +
                                                   " mid-line points found (missing: " + missing +
                                                   "); need at least " +
                                                   std::to_string(params.minMidlinePairs));
    const double x0 = sumX / nTri;
    // Profile rays cross the symmetry plane steeply: a well-conditioned point. Front rays run
    // almost inside it, so a front pixel is taken at a given depth instead (rig-frame plane
    // Z·P = z).
    auto profileOnPlane = [&](const Eigen::Vector2d& px) {
        return onPlane(rayOf(rig.profile, px), X, x0);
    };
    auto frontAtDepth = [&](const Eigen::Vector2d& px, double z) {
        return onPlane(rayOf(rig.front, px), Z, z);
    };
    // Z origin from the pronasale (or, without it, the first mid-line point found).
    std::optional<Eigen::Vector3d> nose;
    double tNoseZ = 0;
    for (const char* name : {"pronasale", "subnasale", "nasion", "labrale_superius"})
        if (auto it = obs.profile.find(name); it != obs.profile.end()) {
            nose = profileOnPlane(it->second);
            tNoseZ = V(T.landmarkVertex(name)).z();
            break;
        }
    if (!nose)
        return makeError(Errc::RegistrationFailed,
                         "the profile rays do not meet the symmetry plane; does the rig file "
                         "belong to this booth?");
    const double z0 = Z.dot(*nose) - tNoseZ;  // rig-frame Z of the head origin
    // Y origin: the pupils, at the template's pupil depth.
    double tPupilZ = 0;
    for (int i = 36; i <= 47; ++i) tPupilZ += V(T.front[i].vertex).z() / 12.0;
    const auto pupils = frontAtDepth(sym->pupils, z0 + tPupilZ);
    if (!pupils)
        return makeError(Errc::RegistrationFailed,
                         "the front camera's rays do not reach the head; does the rig file belong "
                         "to this booth?");
    const Eigen::Vector3d O = x0 * X + Y.dot(*pupils) * Y + z0 * Z;
    // Both cameras in front of the head?
    for (const core::View* c : {&rig.front, &rig.profile})
        if ((c->R * O + c->t).z() <= 0)
            return makeError(Errc::RegistrationFailed, std::string("the head lands behind the ") +
                                                           c->name + " camera of the rig");

    Registration reg;
    reg.frontRollDeg = rollFromUp(up) * 180 / kPi;
    auto headView = [&](const core::View& c, const char* name) {
        core::View v = c;
        v.name = name;
        v.R = c.R * Rhr;
        v.t = c.R * O + c.t;
        return v;
    };
    reg.front = headView(rig.front, "front");
    reg.profile = headView(rig.profile, "profile");
    {
        const Eigen::Vector2d a = reg.profile.project(Eigen::Vector3d::Zero()),
                              b = reg.profile.project(Eigen::Vector3d(0, 50, 0));
        reg.profileRollDeg = rollFromUp((b - a).normalized()) * 180 / kPi;
    }
    // Mid-line heights seen by each view on the symmetry plane (the registration residual).
    double sum = 0;
    int n = 0;
    // The front landmark is taken at the profile point's depth (plus the template's depth
    // difference of the two vertices), its height corrected by their height difference.
    auto addPair = [&](const std::string& name, const Eigen::Vector2d& fp, double offset,
                       double depthOffset, const Eigen::Vector2d& q) {
        const auto b = profileOnPlane(q);
        if (!b) return;
        const auto a = frontAtDepth(fp, Z.dot(*b) + depthOffset);
        if (!a) return;
        const double yf = Y.dot(*a - O) + offset, yp = Y.dot(*b - O);
        reg.midlineY[name] = {yf, yp};
        sum += (yf - yp) * (yf - yp);
        ++n;
    };
    for (const auto& mp : midlinePairs()) {
        auto it = obs.profile.find(mp.profile);
        if (it == obs.profile.end()) continue;
        double offset = 0, depthOffset = 0;
        const std::int32_t vf = T.front[mp.front].vertex, vp = T.landmarkVertex(mp.profile);
        if (vf >= 0 && vp >= 0) {
            offset = V(vp).y() - V(vf).y();
            depthOffset = V(vf).z() - V(vp).z();
        }
        addPair(mp.profile, f[mp.front], offset, depthOffset, it->second);
    }
    const Eigen::Vector2d originPx = sym->mean + up * up.dot(sym->pupils - sym->mean);
    if (auto top = maskExtreme(obs.frontMask, originPx, up); top && obs.profile.count("vertex"))
        addPair("vertex", *top, 0.0, 0.0, obs.profile.at("vertex"));
    reg.residualRmsMm = n ? std::sqrt(sum / n) : 0.0;
    if (reg.residualRmsMm > params.maxResidualMm)
        return makeError(Errc::RegistrationFailed,
                         "front and profile disagree: mid-line heights differ by " +
                             std::to_string(static_cast<int>(std::lround(reg.residualRmsMm))) +
                             " mm RMS (limit " +
                             std::to_string(static_cast<int>(params.maxResidualMm)) +
                             " mm); were both photos taken at the same moment with the "
                             "calibrated rig?");
    return reg;
}

}  // namespace

Result<Registration> registerViews(const Observations& obs, const model::HeadTemplate& tmpl,
                                   const RegistrationParams& params) {
    if (auto ok = checkProfileProportions(obs, params.minProfileHeightToLength); !ok)
        return ok.error();
    if (params.rig) return registerPinhole(obs, tmpl, params, *params.rig);
    const auto& f = obs.front;
    // --- Front: symmetry line from mid-line landmarks and mid-points of symmetric pairs.
    auto sym = frontSymmetry(f);
    if (!sym) return sym.error();
    const Eigen::Vector2d up = sym->up, m = sym->mean, pupils = sym->pupils;
    const double frontRoll = rollFromUp(up);
    const Eigen::Vector2d right(-up.y(), up.x());  // image direction of +X (subject's left)

    // Origin: pupils' mid-point, projected onto the symmetry line.
    const Eigen::Vector2d origin = m + up * up.dot(pupils - m);

    // Scale: calibrated, or the template's forehead width (Kán keeps the model width).
    const double eyeMouthPx = (0.5 * (f[48] + f[54]) - pupils).norm();
    double sFront = obs.frontPxPerMm.value_or(0.0);
    const model::HeadTemplate& T = tmpl;
    auto V = [&](std::int32_t i) -> Eigen::Vector3d { return T.mesh.positions[i].cast<double>(); };
    Eigen::Vector3d tPupils = Eigen::Vector3d::Zero();
    for (int i = 36; i <= 47; ++i) tPupils += V(T.front[i].vertex) / 12.0;
    const Eigen::Vector3d tMouth = 0.5 * (V(T.front[48].vertex) + V(T.front[54].vertex));
    const double tEyeMouth = std::abs(tPupils.y() - tMouth.y());
    if (sFront <= 0) {
        const double bandUpPx = 0.8 * eyeMouthPx;
        const Eigen::Vector2d bandCentre = origin + up * bandUpPx;
        auto l = maskExtreme(obs.frontMask, bandCentre, -right);
        auto r = maskExtreme(obs.frontMask, bandCentre, right);
        const double bandY = tPupils.y() + 0.8 * tEyeMouth;
        float minX = 1e9f, maxX = -1e9f;
        for (const auto& p : T.mesh.positions)
            if (std::abs(p.y() - bandY) < 2.0f) {
                minX = std::min(minX, p.x());
                maxX = std::max(maxX, p.x());
            }
        if (l && r && maxX > minX)
            sFront = (*r - *l).norm() / (maxX - minX);
        else
            sFront = eyeMouthPx / tEyeMouth;  // no usable silhouette: keep face proportions
    }
    if (!(sFront > 0) || !std::isfinite(sFront))
        return makeError(Errc::RegistrationFailed, "front image: cannot determine the image scale");

    Registration reg;
    reg.frontRollDeg = frontRoll * 180 / kPi;
    reg.front =
        core::View::orthographic("front", obs.frontWidth, obs.frontHeight,
                                 rollAboutOpticalAxis(frontRoll) * core::View::frontRotation(),
                                 sFront, Eigen::Vector3d::Zero(), origin.x(), origin.y());

    // --- Profile: synchronise Y direction and scale with the front by least squares.
    struct Pair {
        std::string name;
        double y;           // from the front view, mm
        Eigen::Vector2d q;  // profile pixel
    };
    std::vector<Pair> pairs;
    std::string missing;
    for (const auto& mp : midlinePairs()) {
        auto it = obs.profile.find(mp.profile);
        if (it == obs.profile.end()) {
            missing += std::string(missing.empty() ? "" : ", ") + mp.profile;
            continue;
        }
        Eigen::Vector2d fp = f[mp.front];
        // The front landmark and the profile point may sit on different template vertices (the
        // outline point of the profile vs dlib's point): correct by the template's height
        // difference so the pair compares the same height.
        double offset = 0;
        const std::int32_t vf = T.front[mp.front].vertex, vp = T.landmarkVertex(mp.profile);
        if (vf >= 0 && vp >= 0) offset = V(vp).y() - V(vf).y();
        pairs.push_back({mp.profile, frontPixelToXY(reg.front, fp).y() + offset, it->second});
    }
    // The vertex: top of the front silhouette on the symmetry line.
    if (auto top = maskExtreme(obs.frontMask, origin, up); top && obs.profile.count("vertex"))
        pairs.push_back({"vertex", frontPixelToXY(reg.front, *top).y(), obs.profile.at("vertex")});
    if (static_cast<int>(pairs.size()) < params.minMidlinePairs)
        return makeError(Errc::MissingMidline,
                         "profile image: only " + std::to_string(pairs.size()) +
                             " mid-line points found (missing: " + missing + "); need at least " +
                             std::to_string(params.minMidlinePairs));
    const int n = static_cast<int>(pairs.size());
    Eigen::MatrixXd Q(n, 2), A(n, 2);
    for (int i = 0; i < n; ++i) {
        Q.row(i) = pairs[i].q.transpose();
        A(i, 0) = pairs[i].y;
        A(i, 1) = 1.0;
    }
    // Residual of g·q - (s·Y + k) after eliminating (s, k): (I - H) Q g, H the hat matrix of A.
    const Eigen::MatrixXd H = A * (A.transpose() * A).ldlt().solve(A.transpose());
    const Eigen::MatrixXd Rq = (Eigen::MatrixXd::Identity(n, n) - H) * Q;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es2(Rq.transpose() * Rq);
    Eigen::Vector2d g = es2.eigenvectors().col(0);
    Eigen::Vector2d sk = (A.transpose() * A).ldlt().solve(A.transpose() * (Q * g));
    if (sk(0) < 0) {
        g = -g;
        sk = -sk;
    }
    double sProfile = sk(0), k = sk(1);
    if (obs.profilePxPerMm) {
        // Calibrated scale: best direction for that scale (1-D search around the free solution).
        sProfile = *obs.profilePxPerMm;
        double best = 1e300, bestPhi = 0;
        const double phi0 = std::atan2(g.y(), g.x());
        for (double dphi = -0.35; dphi <= 0.35; dphi += 0.0002) {
            const Eigen::Vector2d gg(std::cos(phi0 + dphi), std::sin(phi0 + dphi));
            const Eigen::VectorXd t = Q * gg - sProfile * A.col(0);
            const double kk = t.mean();
            const double e = (t.array() - kk).square().sum();
            if (e < best) {
                best = e;
                bestPhi = phi0 + dphi;
            }
        }
        g = Eigen::Vector2d(std::cos(bestPhi), std::sin(bestPhi));
        k = (Q * g - sProfile * A.col(0)).mean();
    }
    if (!(sProfile > 0) || !std::isfinite(sProfile))
        return makeError(Errc::RegistrationFailed,
                         "profile image: the mid-line points do not determine a scale");
    const bool left = obs.side == core::ProfileSide::Left;
    const Eigen::Vector2d h =
        left ? Eigen::Vector2d(g.y(), -g.x()) : Eigen::Vector2d(-g.y(), g.x());
    // Z origin: the template's pronasale depth below the observed pronasale.
    const Eigen::Vector2d qNose =
        obs.profile.count("pronasale") ? obs.profile.at("pronasale") : pairs[0].q;
    const double tNoseZ = V(T.landmarkVertex("pronasale")).z();
    const double hOrigin = h.dot(qNose) - sProfile * tNoseZ;
    const Eigen::Vector2d profileOrigin = k * g + hOrigin * h;
    const double profileRoll = rollFromUp(g);
    reg.profileRollDeg = profileRoll * 180 / kPi;
    reg.profile = core::View::orthographic(
        "profile", obs.profileWidth, obs.profileHeight,
        rollAboutOpticalAxis(profileRoll) * core::View::profileRotation(obs.side), sProfile,
        Eigen::Vector3d::Zero(), profileOrigin.x(), profileOrigin.y());

    double sum = 0;
    for (const Pair& p : pairs) {
        const double yProfile = profilePixelToYZ(reg.profile, p.q).x();
        reg.midlineY[p.name] = {p.y, yProfile};
        sum += (p.y - yProfile) * (p.y - yProfile);
    }
    reg.residualRmsMm = std::sqrt(sum / n);
    if (reg.residualRmsMm > params.maxResidualMm)
        return makeError(Errc::RegistrationFailed,
                         "front and profile disagree: mid-line heights differ by " +
                             std::to_string(static_cast<int>(std::lround(reg.residualRmsMm))) +
                             " mm RMS (limit " +
                             std::to_string(static_cast<int>(params.maxResidualMm)) +
                             " mm); were both photos taken at the same moment?");
    return reg;
}

}  // namespace headbooth::pipeline::registration
