// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Spatial-extent metrics of a person (the paper's "Heuristics for Projection Choice"):
/// MPJA from the joints, MBBA from the bounding box, and CoMD.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "fishproj/camera/common.hpp"
#include "fishproj/geometry/look_at.hpp"
#include "fishproj/warp/crop_camera.hpp"

namespace fishproj {

/// \brief The largest angle between any two of the directions (columns of a 3 x N matrix), in
/// radians, \f$\max_{i<j} \angle(\mathbf{v}_i, \mathbf{v}_j) \in [0, \pi]\f$.
///
/// The pair is found by the smallest cosine of the normalised directions; the angle of every
/// pair whose cosine is within a few ulps of it is then evaluated with angle_between()
/// (atan2(|a x b|, a . b), accurate near 0 and pi where acos is not), so the result is as exact
/// as angle_between() at the cost of one or two atan2.
/// \throws std::invalid_argument for fewer than 2 columns, or a zero or non-finite column.
template <class D>
typename D::Scalar max_pairwise_angle(const Eigen::MatrixBase<D>& directions);

/// \brief Maximum Pairwise Joint Angle: the largest angle between two joints seen from the
/// camera centre (`joints` 3 x N in the camera frame, any unit). Radians.
/// \throws std::invalid_argument as max_pairwise_angle() (a joint at the camera centre has no
/// direction).
template <class D>
typename D::Scalar mpja(const Eigen::MatrixBase<D>& joints) {
  return max_pairwise_angle(joints);
}

/// \brief Maximum Bounding Box Angle: the largest angle between the rays of the box's eight
/// points, its four corners and four side midpoints (Box::corners(), Box::side_midpoints()),
/// unprojected with the input camera. Radians. Computable at inference, it stands in for MPJA.
///
/// The widest pair is usually two opposite corners. The side midpoints are included because
/// the crop's zoom is set by them, and because on a fisheye they can be the wider pair: when a
/// box spans more than 180° of arc, its opposite corners wrap around and end up closer to each
/// other than the midpoints of its long sides.
///
/// The crop (make_crop_camera()) uses only the centre and the side midpoints; the corners stay
/// because they are what the paper's MBBA and its thresholds (110°, 135°) measure: the box's
/// opening angle, which its diagonal sets (without them a square box's MBBA would shrink by up
/// to a factor sqrt(2) in angle). But a corner need not be where the lens sees anything: the box
/// of a person at the rim of a circular fisheye reaches past the image circle, and its corner
/// may lie beyond the input model's domain of unprojection (that of the TUM-VI DS calibration,
/// alpha > 0.5, ends 125° off the axis, its 195° image circle at 97.5°). Such a corner is replaced
/// by the farthest point of the half diagonal from the box centre towards it that the camera
/// unprojects (by bisection, to 1e-9 of the diagonal): the part of the box the lens sees in that
/// direction. A box whose corners all unproject gets the MBBA of its eight points.
///
/// \throws std::invalid_argument when the box is not finite or not of positive size, or the
/// camera cannot unproject its centre or one of its side midpoints (the points the crop needs).
template <class Camera>
typename Camera::Scalar mbba(const Camera& input, const Box& box);

/// \brief Centre-of-Mass Distance: the mean Euclidean distance of the joints (3 x N, camera
/// frame) to the camera centre, in their unit.
/// \throws std::invalid_argument for no joints or a non-finite one.
template <class D>
typename D::Scalar comd(const Eigen::MatrixBase<D>& joints);

// ---------------------------------------------------------------------------------------------

template <class D>
typename D::Scalar max_pairwise_angle(const Eigen::MatrixBase<D>& directions) {
  using T = typename D::Scalar;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  static_assert(D::RowsAtCompileTime == 3, "directions is 3 x N");
  const Eigen::Index n = directions.cols();
  if (n < 2) throw std::invalid_argument("fishproj::max_pairwise_angle: needs 2 directions");
  constexpr int kCols = D::ColsAtCompileTime;
  Eigen::Matrix<T, 3, kCols> unit(3, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const Vec3 v = directions.col(j);
    const T norm = v.norm();
    if (!detail::all_finite(v) || !(norm > T(0))) {
      throw std::invalid_argument(
          "fishproj::max_pairwise_angle: a direction is zero or not finite");
    }
    unit.col(j) = v / norm;
  }
  T min_dot = T(2);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i + 1; j < n; ++j)
      min_dot = std::min(min_dot, unit.col(i).dot(unit.col(j)));
  }
  // Cosines within rounding of the smallest may belong to a slightly larger angle.
  const T tolerance = T(8) * detail::epsilon<T>();
  T best = T(0);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i + 1; j < n; ++j) {
      if (unit.col(i).dot(unit.col(j)) <= min_dot + tolerance) {
        best = std::max(best, angle_between(Vec3(directions.col(i)), Vec3(directions.col(j))));
      }
    }
  }
  return best;
}

namespace detail {

/// The farthest point of the segment from `inside` (which `camera` unprojects) towards
/// `outside` (which it does not) that the camera unprojects, by bisection to 2^-30 of the
/// segment (1e-9 of it): its ray.
template <class Camera>
Eigen::Matrix<typename Camera::Scalar, 3, 1> last_ray_towards(const Camera& camera,
                                                              const Eigen::Vector2d& inside,
                                                              const Eigen::Vector2d& outside) {
  using T = typename Camera::Scalar;
  Eigen::Matrix<T, 3, 1> ray, probe;
  camera.unproject(inside.cast<T>(), ray);
  double lo = 0, hi = 1;
  for (int i = 0; i < 30; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (camera.unproject(Eigen::Vector2d(inside + mid * (outside - inside)).cast<T>(), probe)) {
      lo = mid;
      ray = probe;
    } else {
      hi = mid;
    }
  }
  return ray;
}

}  // namespace detail

template <class Camera>
typename Camera::Scalar mbba(const Camera& input, const Box& box) {
  using T = typename Camera::Scalar;
  if (!std::isfinite(box.x) || !std::isfinite(box.y) || !std::isfinite(box.width) ||
      !std::isfinite(box.height) || !(box.width > 0) || !(box.height > 0)) {
    throw std::invalid_argument("fishproj::mbba: the box must be finite with positive size");
  }
  const std::array<Eigen::Vector2d, 4> corners = box.corners(), sides = box.side_midpoints();
  Eigen::Matrix<T, 3, 8> rays;
  Eigen::Matrix<T, 3, 1> ray;
  if (!input.unproject(box.center().cast<T>(), ray)) {
    throw std::invalid_argument("fishproj::mbba: the camera cannot unproject the box centre");
  }
  for (int k = 0; k < 4; ++k) {
    if (!input.unproject(sides[std::size_t(k)].cast<T>(), ray)) {
      throw std::invalid_argument(
          "fishproj::mbba: the camera cannot unproject a side midpoint of the box");
    }
    rays.col(4 + k) = ray;
  }
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d& corner = corners[std::size_t(k)];
    if (input.unproject(corner.cast<T>(), ray)) {
      rays.col(k) = ray;
    } else {
      rays.col(k) = detail::last_ray_towards(input, box.center(), corner);
    }
  }
  return max_pairwise_angle(rays);
}

template <class D>
typename D::Scalar comd(const Eigen::MatrixBase<D>& joints) {
  using T = typename D::Scalar;
  static_assert(D::RowsAtCompileTime == 3, "joints is 3 x N");
  if (joints.cols() < 1 || !detail::all_finite(joints)) {
    throw std::invalid_argument("fishproj::comd: needs at least one joint, all finite");
  }
  return joints.colwise().norm().sum() / T(joints.cols());
}

}  // namespace fishproj
