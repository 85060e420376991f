#include "headbooth/pipeline/core/view.h"

namespace headbooth::pipeline::core {

const char* toString(Projection p) {
    return p == Projection::Orthographic ? "orthographic" : "pinhole";
}
const char* toString(ProfileSide s) { return s == ProfileSide::Left ? "left" : "right"; }

Eigen::Vector2d View::project(const Eigen::Vector3d& X) const {
    const Eigen::Vector3d c = toCamera(X);
    if (projection == Projection::Orthographic)
        return {scale * c.x() + cx, scale * c.y() + cy};
    return {fx * c.x() / c.z() + cx, fy * c.y() / c.z() + cy};
}

Eigen::Vector3d View::directionToCamera(const Eigen::Vector3d& X) const {
    if (projection == Projection::Orthographic)
        return -R.transpose().col(2);  // camera looks along +z_c, so towards it is −z_c in head frame
    return (centre() - X).normalized();
}

Eigen::Matrix<double, 3, 4> View::projectionMatrix() const {
    Eigen::Matrix<double, 3, 4> P = Eigen::Matrix<double, 3, 4>::Zero();
    if (projection == Projection::Orthographic) {
        P.block<2, 3>(0, 0) = scale * R.topRows<2>();
        P(0, 3) = scale * t.x() + cx;
        P(1, 3) = scale * t.y() + cy;
        P(2, 3) = 1.0;
    } else {
        Eigen::Matrix3d K;
        K << fx, 0, cx, 0, fy, cy, 0, 0, 1;
        P.block<3, 3>(0, 0) = K * R;
        P.col(3) = K * t;
    }
    return P;
}

Eigen::Matrix3d View::frontRotation() {
    Eigen::Matrix3d R;
    R << 1, 0, 0,   //
        0, -1, 0,   //
        0, 0, -1;
    return R;
}

Eigen::Matrix3d View::profileRotation(ProfileSide side) {
    Eigen::Matrix3d R;
    if (side == ProfileSide::Left)
        R << 0, 0, -1,  //
            0, -1, 0,   //
            -1, 0, 0;
    else
        R << 0, 0, 1,  //
            0, -1, 0,  //
            1, 0, 0;
    return R;
}

View View::orthographic(std::string name, int width, int height, const Eigen::Matrix3d& R,
                        double pxPerMm, const Eigen::Vector3d& lookAt, double cx, double cy) {
    View v;
    v.name = std::move(name);
    v.width = width;
    v.height = height;
    v.projection = Projection::Orthographic;
    v.R = R;
    // Put lookAt at the camera-frame origin in x/y, 1 m in front in z (depth stays positive).
    v.t = -(R * lookAt) + Eigen::Vector3d(0, 0, 1000.0);
    v.scale = pxPerMm;
    v.cx = cx;
    v.cy = cy;
    return v;
}

View View::pinhole(std::string name, int width, int height, const Eigen::Matrix3d& R,
                   double focalPx, const Eigen::Vector3d& lookAt, double distanceMm) {
    View v;
    v.name = std::move(name);
    v.width = width;
    v.height = height;
    v.projection = Projection::Pinhole;
    v.R = R;
    v.t = -(R * lookAt) + Eigen::Vector3d(0, 0, distanceMm);
    v.fx = v.fy = focalPx;
    v.cx = width * 0.5;
    v.cy = height * 0.5;
    return v;
}

}  // namespace headbooth::pipeline::core
