// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The next frame's region of interest of a tracked person, from the person's landmarks, in ray
/// space: MediaPipe's tracking rule (pose_landmarks_to_roi: centred on the hips, rolled so that
/// the body's axis points up, the body's extent times 1.5) on the rays from the camera centre,
/// so that it holds anywhere on a fisheye, and for any crop projection.
///
/// From the landmarks' directions \f$d_j\f$ (columns; unit rays, or the 3D joints themselves:
/// only directions and angles are used, and for 3D joints the centre is the ray of the hips'
/// midpoint):
/// - the centre ray \f$c = \widehat{\sum_{j \in \text{hips}} d_j}\f$;
/// - the up direction, the tangent at \f$c\f$ of the great circle towards the shoulders'
///   centre \f$s = \widehat{\sum_{j \in \text{shoulders}} d_j}\f$:
///   \f$u = \widehat{s - (s \cdot c)\, c}\f$ (the body's axis, hips to shoulders);
/// - the angular radius \f$r = k \max_j \angle(c, d_j)\f$ over every finite landmark, with
///   MediaPipe's tracking scale k = 1.5 (its detector's region uses 1.25).
///
/// MediaPipe draws its square around a circle of the body (its auxiliary landmarks 33, the hips'
/// midpoint, and 34, a point on the circle): here the circle is the landmarks' own widest angle
/// from the hips. The region is the centre, the up direction and the radius a crop camera is
/// made of: a crop that looks along `center`, rolled so that `up` points up (-y), zoomed so that
/// the rays at `radius` from the centre along its axes touch its border.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <vector>

#include "fishproj/geometry/look_at.hpp"

namespace fishproj {

/// A person's region of interest in ray space (input camera frame).
struct LandmarkRoi {
  Eigen::Vector3d center = Eigen::Vector3d::UnitZ();  ///< the ray the crop looks along (unit)
  Eigen::Vector3d up =
      -Eigen::Vector3d::UnitY();  ///< up in the crop (unit, perpendicular to center)
  double radius = 0;  ///< the angle from `center` to the crop's border along its axes, radians
};

/// Options of roi_from_landmarks(): which landmarks are the hips and the shoulders, the scale.
struct LandmarkRoiOptions {
  std::vector<int> hips;       ///< their rays' sum is the centre
  std::vector<int> shoulders;  ///< their rays' sum sets the body's axis
  double scale = 1.5;          ///< the extent's factor (MediaPipe's tracking margin)
  /// The up direction where the body's axis lies along the centre ray (a person seen from
  /// straight above or below), e.g. the last frame's; unset: no region then.
  std::optional<Eigen::Vector3d> fallback_up;

  /// BlazePose's 33 landmarks: hips 23 and 24, shoulders 11 and 12.
  static LandmarkRoiOptions blazepose() { return {{23, 24}, {11, 12}, 1.5, std::nullopt}; }
  /// Human3.6M's 17 joints: hips 1 and 4, shoulders 11 and 14.
  static LandmarkRoiOptions h36m() { return {{1, 4}, {11, 14}, 1.5, std::nullopt}; }
};

/// \brief The region of interest of the landmarks `directions` (3 x N, input camera frame, see
/// the file's documentation). A column that is not finite or zero is left out.
///
/// std::nullopt where no region can be made: no usable hip or shoulder landmark (an index out
/// of range counts as unusable), the centre or the axis has no direction (opposite rays), the
/// axis lies along the centre ray without a usable fallback_up, the landmarks have no extent,
/// or the scaled radius reaches pi (a person around the camera). \throws
/// std::invalid_argument for a scale that is not finite and > 0.
std::optional<LandmarkRoi> roi_from_landmarks(const Eigen::Matrix3Xd& directions,
                                              const LandmarkRoiOptions& options);

// ---------------------------------------------------------------------------------------------

namespace detail {

/// The unit direction of the sum of the usable columns `which` of `d`; std::nullopt when none
/// is usable or the sum vanishes.
inline std::optional<Eigen::Vector3d> mean_direction(const Eigen::Matrix3Xd& d,
                                                     const std::vector<int>& which) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  bool any = false;
  for (const int j : which) {
    if (j < 0 || j >= d.cols() || !d.col(j).allFinite() || !(d.col(j).norm() > 0)) continue;
    sum += d.col(j);
    any = true;
  }
  const double norm = sum.norm();
  if (!any || !(norm > 0) || !std::isfinite(norm)) return std::nullopt;
  return Eigen::Vector3d(sum / norm);
}

/// The unit tangent at `c` (unit) towards `v`, std::nullopt where `v` lies along `c`.
inline std::optional<Eigen::Vector3d> tangent_towards(const Eigen::Vector3d& c,
                                                      const Eigen::Vector3d& v) {
  const Eigen::Vector3d t = v - v.dot(c) * c;
  const double norm = t.norm();
  // Relative to |v|: below this the direction is rounding noise.
  if (!std::isfinite(norm) || !(norm > 1e-9 * v.norm())) return std::nullopt;
  return Eigen::Vector3d(t / norm);
}

}  // namespace detail

inline std::optional<LandmarkRoi> roi_from_landmarks(const Eigen::Matrix3Xd& directions,
                                                     const LandmarkRoiOptions& options) {
  if (!(std::isfinite(options.scale) && options.scale > 0)) {
    throw std::invalid_argument("fishproj::roi_from_landmarks: the scale must be finite and > 0");
  }
  const auto center = detail::mean_direction(directions, options.hips);
  if (!center) return std::nullopt;
  std::optional<Eigen::Vector3d> up;
  if (const auto shoulders = detail::mean_direction(directions, options.shoulders)) {
    up = detail::tangent_towards(*center, *shoulders);
  } else {
    return std::nullopt;
  }
  if (!up && options.fallback_up && options.fallback_up->allFinite()) {
    up = detail::tangent_towards(*center, *options.fallback_up);
  }
  if (!up) return std::nullopt;
  double extent = 0;
  for (Eigen::Index j = 0; j < directions.cols(); ++j) {
    const Eigen::Vector3d d = directions.col(j);
    if (!d.allFinite() || !(d.norm() > 0)) continue;
    extent = std::max(extent, angle_between(*center, d));
  }
  const double radius = options.scale * extent;
  if (!(radius > 0) || !(radius < double(EIGEN_PI))) return std::nullopt;
  return LandmarkRoi{*center, *up, radius};
}

}  // namespace fishproj
