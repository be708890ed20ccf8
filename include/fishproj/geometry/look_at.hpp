// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Rotations of virtual cameras: a roll-free look-at, the level frame of a camera whose world up
/// is known, and the angle between two rays.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

#include "fishproj/camera/common.hpp"

namespace fishproj {

/// The image-up direction of a camera in its own frame (x right, y down, z forward).
template <class T>
Eigen::Matrix<T, 3, 1> image_up() {
  return Eigen::Matrix<T, 3, 1>(T(0), T(-1), T(0));
}

/// \brief Rotation `R_virt_cam` of a virtual camera that looks along `forward` with no roll.
///
/// The rows of the result are the virtual camera's axes expressed in the input camera's frame:
/// \f$z' = \hat f\f$, \f$x' = \widehat{z' \times u}\f$, \f$y' = z' \times x'\f$, where \f$u\f$ is
/// `up` (the direction that should point up in the virtual image, by default the input camera's
/// image-up (0, -1, 0); pass `R_cam_world * world_up` to keep the world's vertical upright).
/// So `p_virt = R * p_cam`, the optical axis of the virtual camera is `forward`, and `up`
/// projects onto the virtual image's upward (-y) half-plane.
///
/// Fallback when `forward` is (anti)parallel to `up` (within sqrt(eps) in sine), where no
/// roll-free choice exists: `up` is replaced by the input camera's optical axis, pointing so
/// that the result is the limit of looking ever closer to `up` from the optical axis (looking up
/// at the zenith from a level camera: the virtual image's top points away from the original
/// view); if the optical axis is itself parallel to `up`, the camera's y axis is used.
///
/// \pre `forward` and `up` are finite and non-zero (otherwise the result contains NaN);
///      check with is_rotation() where that is not known.
template <class T>
Eigen::Matrix<T, 3, 3> look_at(const Eigen::Matrix<T, 3, 1>& forward,
                               const Eigen::Matrix<T, 3, 1>& up = image_up<T>()) {
  using std::abs;
  using std::sqrt;
  const Eigen::Matrix<T, 3, 1> z = forward.normalized();
  Eigen::Matrix<T, 3, 1> u = up.normalized();
  const T threshold = sqrt(detail::epsilon<T>());
  if (z.cross(u).norm() < threshold) {
    // Looking along +up: the view's top should be the camera's -z (away from where it looked
    // before); along -up: +z. Same sign rule with the y axis as a last resort.
    const T sign = z.dot(u) > T(0) ? T(-1) : T(1);
    const Eigen::Matrix<T, 3, 1> axis_z(T(0), T(0), T(1)), axis_y(T(0), T(1), T(0));
    u = z.cross(axis_z).norm() >= threshold ? Eigen::Matrix<T, 3, 1>(sign * axis_z)
                                            : Eigen::Matrix<T, 3, 1>(sign * axis_y);
  }
  const Eigen::Matrix<T, 3, 1> x = z.cross(u).normalized();
  const Eigen::Matrix<T, 3, 1> y = z.cross(x);
  Eigen::Matrix<T, 3, 3> R;
  R.row(0) = x.transpose();
  R.row(1) = y.transpose();
  R.row(2) = z.transpose();
  return R;
}

/// \brief The world's up direction in the frame of a camera whose optical axis points `tilt`
/// radians below the horizon, without roll: (0, -cos tilt, -sin tilt). tilt = 0 is a level
/// camera (up is the image's up, (0, -1, 0)), pi / 2 one looking straight down (up is -z),
/// -pi / 2 one looking straight up.
template <class T>
Eigen::Matrix<T, 3, 1> up_for_tilt(T tilt) {
  using std::cos;
  using std::sin;
  return Eigen::Matrix<T, 3, 1>(T(0), -cos(tilt), -sin(tilt));
}

/// \brief Rotation `R_level_cam` from a camera's frame into its level frame, given the world's
/// up direction `up` in the camera's frame (any non-zero length): p_level = R_level_cam * p_cam.
///
/// The level frame has y along the world's down (-up), z along the horizontal direction the
/// camera looks (the optical axis projected onto the horizontal plane) and x = y x z. For a
/// camera looking straight down or up (its axis within sqrt(eps) in sine of the vertical) the
/// horizontal direction is the limit of tilting towards the vertical without roll: the image's
/// up (-y) for a camera looking down, its down (+y) for one looking up. For up = (0, -1, 0) the
/// result is the identity; for up_for_tilt(t) it is the rotation by t about the camera's x axis.
/// \pre `up` is finite and non-zero (otherwise the result contains NaN).
template <class T>
Eigen::Matrix<T, 3, 3> level_rotation(const Eigen::Matrix<T, 3, 1>& up) {
  using std::sqrt;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  const Vec3 down = -up.normalized();
  const auto horizontal = [&](const Vec3& v) { return Vec3(v - v.dot(down) * down); };
  const T threshold = sqrt(detail::epsilon<T>());
  const Vec3 axis(T(0), T(0), T(1));
  Vec3 heading = horizontal(axis);
  if (heading.norm() < threshold) {
    // Looking down (the axis along `down`): the image's up leans forward; looking up: its down.
    const Vec3 image_y(T(0), T(1), T(0));
    heading = horizontal(axis.dot(down) > T(0) ? Vec3(-image_y) : image_y);
  }
  const Vec3 z = heading.normalized();
  Eigen::Matrix<T, 3, 3> R;
  R.row(0) = down.cross(z).transpose();
  R.row(1) = down.transpose();
  R.row(2) = z.transpose();
  return R;
}

/// True when R is a proper rotation to within `tolerance` (orthonormal, determinant +1, finite).
template <class T>
bool is_rotation(const Eigen::Matrix<T, 3, 3>& R, T tolerance = T(1e-5)) {
  using std::abs;
  return detail::all_finite(R) &&
         (R * R.transpose() - Eigen::Matrix<T, 3, 3>::Identity()).cwiseAbs().maxCoeff() <=
             tolerance &&
         abs(R.determinant() - T(1)) <= tolerance;
}

/// The angle between two non-zero vectors in radians, in [0, pi]: atan2(|a x b|, a . b), which
/// is accurate for nearly (anti)parallel vectors where acos(a . b) is not. |a x b| is taken
/// after scaling by its largest component, so that tiny angles do not underflow in the square.
template <class T>
T angle_between(const Eigen::Matrix<T, 3, 1>& a, const Eigen::Matrix<T, 3, 1>& b) {
  using std::atan2;
  const Eigen::Matrix<T, 3, 1> c = a.cross(b);
  const T scale = c.cwiseAbs().maxCoeff();
  const T sine = scale > T(0) ? T(scale * (c / scale).norm()) : T(0);
  return atan2(sine, a.dot(b));
}

}  // namespace fishproj
