// Fit stage, step c: multi-stage RBF (Lempitsky et al. §2.2) and the local re-pin after the
// contours.
#include <algorithm>
#include <string>
#include <vector>

#include "fit_internal.h"

namespace headbooth::pipeline::fit::detail {

namespace {

/// Control points (current positions, head frame mm), their displacements onto the targets and
/// which axes they constrain. Targets on coincident vertices (within 0.5 mm) merge into one
/// control point so the system stays regular; each axis takes the weighted mean (Target::weight)
/// of only the targets that constrain it (the subnasale's depth from the profile must not be
/// halved by a front landmark on the next vertex that says nothing about depth).
struct Controls {
    std::vector<Vector3d> P, D;
    std::vector<Eigen::Vector3i> constrained;  ///< 1 where some target constrains the axis
    int size() const { return static_cast<int>(P.size()); }
};

Controls controlPoints(const core::Mesh& mesh, const std::vector<Target>& targets) {
    Controls c;
    std::vector<Vector3d> sum, wsum;
    for (const Target& t : targets) {
        const Vector3d p = pos(mesh, t.vertex);
        std::size_t k = 0;
        while (k < c.P.size() && (c.P[k] - p).norm() >= 0.5) ++k;
        if (k == c.P.size()) {
            c.P.push_back(p);
            sum.push_back(Vector3d::Zero());
            wsum.push_back(Vector3d::Zero());
        }
        for (int a = 0; a < 3; ++a)
            if (t.axes[a]) {
                const double w = t.weight[a] > 0 ? t.weight[a] : 1.0;
                sum[k][a] += w * (t.position[a] - p[a]);
                wsum[k][a] += w;
            }
    }
    c.D.assign(c.P.size(), Vector3d::Zero());
    c.constrained.assign(c.P.size(), Eigen::Vector3i::Zero());
    for (std::size_t k = 0; k < c.P.size(); ++k)
        for (int a = 0; a < 3; ++a)
            if (wsum[k][a] > 0) {
                c.D[k][a] = sum[k][a] / wsum[k][a];
                c.constrained[k][a] = 1;
            }
    return c;
}

/// The control points that take part in axis `a`'s interpolation: those that constrain it, or
/// all of them (the unconstrained ones with displacement 0) when `freeAxes` is off.
std::vector<int> axisControls(const Controls& c, int a, bool freeAxes) {
    std::vector<int> idx;
    for (int k = 0; k < c.size(); ++k)
        if (!freeAxes || c.constrained[k][a]) idx.push_back(k);
    return idx;
}

}  // namespace

Result<void> applyRbfStage(core::Mesh& mesh, const std::vector<Target>& targets,
                           const FitParams& params) {
    const Controls c = controlPoints(mesh, targets);
    const int m = c.size();
    if (m < 4) return {};
    Eigen::MatrixXd W = Eigen::MatrixXd::Zero(m, 3);  // kernel weights, column per axis
    Eigen::Matrix<double, 4, 3> A = Eigen::Matrix<double, 4, 3>::Zero();  // rows: 1, x, y, z
    for (int a = 0; a < 3; ++a) {
        const std::vector<int> idx = axisControls(c, a, params.freeAxes);
        const int n = static_cast<int>(idx.size());
        if (n == 0) continue;
        std::vector<int> cols = {0};
        for (int b = 0; b < 3; ++b) {
            double lo = 1e300, hi = -1e300;
            for (int k : idx) {
                lo = std::min(lo, c.P[k][b]);
                hi = std::max(hi, c.P[k][b]);
            }
            if (hi - lo >= 5.0) cols.push_back(b + 1);
        }
        const int q = static_cast<int>(cols.size());
        Eigen::MatrixXd L = Eigen::MatrixXd::Zero(n + q, n + q);
        Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n + q);
        for (int i = 0; i < n; ++i) {
            const Vector3d& Pi = c.P[idx[i]];
            for (int j = 0; j < n; ++j) L(i, j) = (Pi - c.P[idx[j]]).norm();  // φ(r) = r
            L(i, i) += params.rbfRegularisation;
            for (int j = 0; j < q; ++j) {
                const double basis = cols[j] == 0 ? 1.0 : Pi[cols[j] - 1];
                L(i, n + j) = basis;
                L(n + j, i) = basis;
            }
            rhs[i] = c.D[idx[i]][a];
        }
        Eigen::FullPivLU<Eigen::MatrixXd> lu(L);
        if (lu.rank() < n + q)
            return makeError(Errc::DegenerateFit,
                             std::string("RBF: the feature points constraining ") + "xyz"[a] +
                                 " are coincident or collinear (rank " + std::to_string(lu.rank()) +
                                 " of " + std::to_string(n + q) + ")");
        const Eigen::VectorXd w = lu.solve(rhs);
        if (!w.allFinite())
            return makeError(Errc::DegenerateFit,
                             "RBF: the interpolation system has no finite solution");
        for (int i = 0; i < n; ++i) W(idx[i], a) = w[i];
        for (int j = 0; j < q; ++j) A(cols[j], a) = w[n + j];
    }
    forEachVertex(static_cast<int>(mesh.positions.size()), params.threads, [&](int i) {
        const Vector3d v = mesh.positions[i].cast<double>();
        Vector3d d = A.row(0).transpose() + A.bottomRows<3>().transpose() * v;
        for (int k = 0; k < m; ++k) d += W.row(k).transpose() * (v - c.P[k]).norm();
        mesh.positions[i] = (v + d).cast<float>();
    });
    return {};
}

void applyLocalRepin(core::Mesh& mesh, const std::vector<Target>& targets,
                     const FitParams& params) {
    const double R = params.repinRadiusMm;
    const Controls c = controlPoints(mesh, targets);
    const int m = c.size();
    if (m == 0) return;
    auto phi = [R](double r) {
        if (r >= R) return 0.0;
        const double q = 1.0 - r / R;
        return q * q * q * q * (4.0 * r / R + 1.0);
    };
    Eigen::MatrixXd K(m, m);
    for (int i = 0; i < m; ++i)
        for (int j = 0; j < m; ++j) K(i, j) = phi((c.P[i] - c.P[j]).norm());
    Eigen::MatrixXd W = Eigen::MatrixXd::Zero(m, 3);
    for (int a = 0; a < 3; ++a) {
        const std::vector<int> idx = axisControls(c, a, params.freeAxes);
        const int n = static_cast<int>(idx.size());
        if (n == 0) continue;
        Eigen::MatrixXd L(n, n);
        Eigen::VectorXd rhs(n);
        for (int i = 0; i < n; ++i) {
            for (int j = 0; j < n; ++j) L(i, j) = K(idx[i], idx[j]);
            rhs[i] = c.D[idx[i]][a];
        }
        const Eigen::VectorXd w = L.ldlt().solve(rhs);
        if (!w.allFinite()) continue;
        for (int i = 0; i < n; ++i) W(idx[i], a) = w[i];
    }
    forEachVertex(static_cast<int>(mesh.positions.size()), params.threads, [&](int i) {
        const Vector3d v = mesh.positions[i].cast<double>();
        Vector3d d = Vector3d::Zero();
        for (int k = 0; k < m; ++k) {
            const double w = phi((v - c.P[k]).norm());
            if (w > 0) d += w * W.row(k).transpose();
        }
        mesh.positions[i] = (v + d).cast<float>();
    });
}

Result<void> applyRbf(core::Mesh& mesh, const std::vector<Target>& targets,
                      const FitParams& params) {
    // Stage 1: a sparse, roughly regular frame of the head; stage 2: every feature point.
    static const std::vector<std::string> sparse = {"vertex",      "menton",       "opisthocranion",
                                                    "tragus_left", "tragus_right", "36",
                                                    "45",          "48",           "54",
                                                    "30",          "27",           "8"};
    std::vector<Target> first;
    for (const Target& t : targets)
        if (std::find(sparse.begin(), sparse.end(), t.name) != sparse.end()) first.push_back(t);
    if (auto r = applyRbfStage(mesh, first, params); !r) return r;
    return applyRbfStage(mesh, targets, params);
}

}  // namespace headbooth::pipeline::fit::detail
