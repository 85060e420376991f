#pragma once
// A camera that projects head-frame points (mm, docs/architecture.md §3) to image pixels (origin
// top-left, x right, y down, integer coordinates at pixel centres as in OpenCV and dlib).
//
// Camera frame follows OpenCV: x right, y down, z forward (into the scene). A head-frame point X
// maps to camera coordinates Xc = R·X + t, then
//   orthographic: pixel = (s·Xc.x + cx, s·Xc.y + cy)          (s in px/mm)
//   pinhole:      pixel = (fx·Xc.x/Xc.z + cx, fy·Xc.y/Xc.z + cy)
// and depth(X) = Xc.z grows away from the camera in both models. projectionMatrix() gives the
// 3×4 P with [x y w]ᵀ = P·[X Y Z 1]ᵀ (last row 0 0 0 1 when orthographic), as in report.json.

#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace headbooth::pipeline::core {

enum class Projection { Orthographic, Pinhole };
enum class ProfileSide { Left, Right };  ///< which side of the subject the profile camera sees

const char* toString(Projection p);
const char* toString(ProfileSide s);

struct View {
    std::string name;  ///< "front", "profile", "profile_alt"
    int width = 0;
    int height = 0;
    Projection projection = Projection::Orthographic;
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  ///< head frame -> camera frame rotation
    Eigen::Vector3d t = Eigen::Vector3d::Zero();      ///< mm
    double scale = 1.0;                               ///< orthographic px per mm
    double fx = 1.0, fy = 1.0;                        ///< pinhole focal lengths in px
    double cx = 0.0, cy = 0.0;                        ///< principal point in px

    Eigen::Vector3d toCamera(const Eigen::Vector3d& X) const { return R * X + t; }
    /// Pixel position of a head-frame point. For pinhole, points with depth <= 0 are invalid.
    Eigen::Vector2d project(const Eigen::Vector3d& X) const;
    /// Camera-space depth (mm); larger is farther.
    double depth(const Eigen::Vector3d& X) const { return toCamera(X).z(); }
    /// Unit vector from X towards the camera (constant for orthographic views).
    Eigen::Vector3d directionToCamera(const Eigen::Vector3d& X) const;
    /// Camera centre in the head frame (pinhole only; meaningless for orthographic).
    Eigen::Vector3d centre() const { return -R.transpose() * t; }
    /// 3×4 projection matrix, row-major meaning as in the header comment.
    Eigen::Matrix<double, 3, 4> projectionMatrix() const;

    /// Rotation of the standard booth cameras (docs/architecture.md §3): the front camera looks
    /// along −Z; the left-profile camera sits on +X looking along −X (nose towards image-left); the
    /// right-profile camera sits on −X looking along +X (nose towards image-right).
    static Eigen::Matrix3d frontRotation();
    static Eigen::Matrix3d profileRotation(ProfileSide side);

    /// Orthographic view with the head-frame point `lookAt` at pixel (cx, cy).
    static View orthographic(std::string name, int width, int height, const Eigen::Matrix3d& R,
                             double pxPerMm, const Eigen::Vector3d& lookAt, double cx, double cy);
    /// Pinhole view at `distanceMm` from `lookAt` along the rotation's optical axis, principal
    /// point at the image centre.
    static View pinhole(std::string name, int width, int height, const Eigen::Matrix3d& R,
                        double focalPx, const Eigen::Vector3d& lookAt, double distanceMm);
};

}  // namespace headbooth::pipeline::core
