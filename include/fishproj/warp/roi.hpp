// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// A person's region of interest in ray space, and the crop camera aligned to it: MediaPipe's
/// region for its landmark model (centred on the hips, rolled so that the body's axis points
/// up, a square of 2 r x 1.25 around the body's circle of radius r) carried from image pixels
/// onto the rays of the input camera, so that it holds for any lens and any crop projection.
///
/// MediaPipe builds the region of its pose landmark model from two points: the person
/// detector's keypoints 0 (the hips' midpoint) and 1 (a point on the circle around the whole
/// body, centred at the hips), or, when tracking, the auxiliary landmarks 33 and 34 of the
/// previous frame (with 1.5 instead of 1.25). A RayRoi is the same on the sphere: the centre
/// ray, the direction that points up in the crop, and the circle's angular radius. Any source
/// of a centre, an up direction and a size fills one (a track's landmarks, a detector's
/// keypoints), and make_crop_camera() turns it into the crop camera of any of the five
/// projections.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>

#include "fishproj/geometry/look_at.hpp"
#include "fishproj/warp/crop_camera.hpp"

namespace fishproj {

/// A region of interest in ray space (input camera frame).
struct RayRoi {
  Eigen::Vector3d center = Eigen::Vector3d::UnitZ();  ///< the ray the crop looks along (unit)
  /// The direction that points up in the crop (unit, perpendicular to `center`): the tangent at
  /// `center` of the great circle towards the body's up point.
  Eigen::Vector3d up = -Eigen::Vector3d::UnitY();
  double radius = 0;  ///< the angle from `center` to the region's circle, in (0, pi) radians
};

/// \brief The region of two rays: centred on `center`, up towards `toward_up`, of radius the
/// angle between them (MediaPipe's rule: the hips' midpoint and the body's circle point).
/// std::nullopt where a ray is not finite or zero, or the two are parallel or opposite (no
/// direction between them).
inline std::optional<RayRoi> roi_from_rays(const Eigen::Vector3d& center,
                                           const Eigen::Vector3d& toward_up) {
  if (!center.allFinite() || !toward_up.allFinite() || !(center.norm() > 0) ||
      !(toward_up.norm() > 0)) {
    return std::nullopt;
  }
  RayRoi roi;
  roi.center = center.normalized();
  const Eigen::Vector3d u = toward_up.normalized();
  const Eigen::Vector3d tangent = u - u.dot(roi.center) * roi.center;
  roi.radius = angle_between(roi.center, u);
  if (!(tangent.norm() > 1e-9) || !(roi.radius > 0)) return std::nullopt;
  roi.up = tangent.normalized();
  return roi;
}

/// \brief The region of two input pixels (pixel centres at integers): the rays of `center_uv`
/// (a detector's keypoint 0, the hips' midpoint) and `up_uv` (keypoint 1, on the body's
/// circle), as roi_from_rays(). std::nullopt where either cannot be unprojected.
template <class InputCamera>
std::optional<RayRoi> roi_from_keypoints(const InputCamera& input, const Eigen::Vector2d& center_uv,
                                         const Eigen::Vector2d& up_uv) {
  using T = typename InputCamera::Scalar;
  Eigen::Matrix<T, 3, 1> c, u;
  if (!center_uv.allFinite() || !up_uv.allFinite() || !input.unproject(center_uv.cast<T>(), c) ||
      !input.unproject(up_uv.cast<T>(), u)) {
    return std::nullopt;
  }
  return roi_from_rays(c.template cast<double>(), u.template cast<double>());
}

/// \brief The crop camera of `roi` for an input seen by `input`: it looks along roi.center,
/// rolled so that roi.up points up (-y) in the crop, and is zoomed so that the four rays at
/// roi.radius from the centre along the crop's axes land inside the crop at 1 / (1 + margin)
/// of the way from its centre to its border, the nearest one on that line (make_crop_camera()
/// of a box with these rays for the side midpoints). For a square crop of any of the five
/// projections this puts the body's circle point straight above the centre at (H / 2) /
/// (1 + margin): MediaPipe's square of 2 r x 1.25 is margin 0.25, and for a pinhole input and
/// a PH crop centred on the principal point it is MediaPipe's crop exactly. options.up is not
/// used (the region carries its own); DS crops take the input's xi and alpha as for boxes.
/// \throws std::invalid_argument for a region that is not finite, whose up is not
/// perpendicular to its centre, whose radius is not in (0, pi), for a bad output size or
/// margin, and where the output model cannot see the circle (a PH crop of a radius of 90 deg).
template <class InputCamera>
CropCamera<typename InputCamera::Scalar> make_crop_camera(const InputCamera& input,
                                                          const RayRoi& roi, Projection projection,
                                                          const CropOptions& options = {});

// ---------------------------------------------------------------------------------------------

template <class InputCamera>
CropCamera<typename InputCamera::Scalar> make_crop_camera(const InputCamera& input,
                                                          const RayRoi& roi, Projection projection,
                                                          const CropOptions& options) {
  using T = typename InputCamera::Scalar;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("fishproj::make_crop_camera: " + what);
  };
  if (!roi.center.allFinite() || !roi.up.allFinite() || std::abs(roi.center.norm() - 1) > 1e-6 ||
      std::abs(roi.up.norm() - 1) > 1e-6 || std::abs(roi.center.dot(roi.up)) > 1e-6) {
    fail("the region's centre and up must be finite unit vectors, up perpendicular to the centre");
  }
  if (!(roi.radius > 0 && roi.radius < double(EIGEN_PI))) {
    fail("the region's radius must be in (0, pi)");
  }
  if (options.width <= 0 || options.height <= 0) fail("the output size must be positive");
  if (!(options.margin >= 0) || !std::isfinite(options.margin)) {
    fail("the margin must be finite and >= 0");
  }
  const Eigen::Vector2d xi_alpha = options.ds_xi_alpha.value_or(detail::default_xi_alpha(input));
  CropCamera<T> crop;
  crop.width = options.width;
  crop.height = options.height;
  crop.projection = projection;
  crop.R_crop_cam = look_at(Vec3(roi.center.cast<T>()), Vec3(roi.up.cast<T>()));
  // The circle's points on the crop's axes: up, down, right and left of the centre.
  const Eigen::Vector3d right = roi.center.cross(roi.up);  // the crop's +x
  const double c = std::cos(roi.radius), s = std::sin(roi.radius);
  const std::array<Vec3, 4> rays{
      Vec3((c * roi.center + s * roi.up).cast<T>()), Vec3((c * roi.center - s * roi.up).cast<T>()),
      Vec3((c * roi.center + s * right).cast<T>()), Vec3((c * roi.center - s * right).cast<T>())};
  crop.camera = detail::fit_crop_model(crop.R_crop_cam, rays, projection, options, xi_alpha,
                                       "make_crop_camera", "the region's circle");
  return crop;
}

}  // namespace fishproj
