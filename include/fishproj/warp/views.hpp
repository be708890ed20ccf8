// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Views for detection on wide-angle images: an equidistant-cylindrical panorama of the whole
/// lens, or a row of pinhole views spread over the lens's horizontal field of view, each a
/// CropCamera that warp_crop() renders from the input image; and boxes and points found in a
/// view mapped back into input pixels through the two models.
///
/// A detector trained on ordinary photos expects upright, unbent people. Seen by a fisheye, a
/// person near the rim is tilted and curved; in the panorama (EC: columns are azimuth, rows
/// elevation, both in angle) vertical lines of the world stay vertical and straight, and in a
/// pinhole view straight lines stay straight. Both hold for a camera whose image y axis is the
/// world's down; for a tilted camera pass its rotation into such a level frame.
///
/// Pixel convention: pixel centres at integer coordinates (OpenCV's), in the views and in the
/// input image alike; an image covers [-0.5, W - 0.5] x [-0.5, H - 0.5].
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>  // determinant()
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "fishproj/camera/equidistant_cylindrical.hpp"
#include "fishproj/camera/pinhole.hpp"
#include "fishproj/geometry/look_at.hpp"
#include "fishproj/warp/crop_camera.hpp"

namespace fishproj {

/// The kinds of view set.
enum class ViewSet {
  kPanorama,  ///< one equidistant-cylindrical (EC) view of the whole lens
  kPinhole,   ///< pinhole (PH) views side by side, level, at spread azimuths
};

/// Parses "panorama" or "pinhole". \throws std::invalid_argument.
inline ViewSet parse_view_set(std::string_view name) {
  if (name == "panorama") return ViewSet::kPanorama;
  if (name == "pinhole") return ViewSet::kPinhole;
  throw std::invalid_argument("fishproj: unknown view set '" + std::string(name) +
                              "' (known: panorama, pinhole)");
}

/// Options of make_views().
struct ViewOptions {
  ViewSet set = ViewSet::kPanorama;
  /// Rotation from the input camera into the level frame (y = the world's down, z = the
  /// horizontal direction the views are centred on): p_level = R_level_cam * p_cam. Identity
  /// for a camera whose optical axis is horizontal and whose image is not rolled.
  Eigen::Matrix3d R_level_cam = Eigen::Matrix3d::Identity();
  /// Angular resolution of the views at their centres in pixels per radian; 0 takes the
  /// input's own on its optical axis (lens_pixels_per_radian()), so nothing is magnified or
  /// shrunk there.
  double pixels_per_radian = 0;
  /// Panorama: rows reach at most this far above and below the horizon (EC stretches the
  /// rows near the poles without limit).
  double max_elevation_deg = 80;
  /// Pinhole: each view's horizontal and vertical field of view, in (0, 170] degrees.
  double pinhole_fov_deg = 90;
  /// Pinhole: the least share of a view's width that its neighbour also sees, in [0, 0.9]
  /// (a person cut by one view's border is whole in the next).
  double pinhole_overlap = 0.25;
  /// The lens extent is measured on a grid of about this many pixels per side.
  int extent_samples = 256;
};

/// The directions a lens sees, in the level frame: azimuth atan2(x, z) and elevation
/// atan2(y, sqrt(x^2 + z^2)) (y down, as EquidistantCylindrical has them), in radians.
struct LensExtent {
  double azimuth_min = 0, azimuth_max = 0, elevation_min = 0, elevation_max = 0;
};

/// \brief The azimuth and elevation ranges of the rays of the input image's pixels on a grid
/// of `samples` x `samples` points over the whole image (pixel centres, corners included),
/// rotated by R_level_cam. Azimuths wrap at +-pi, so a lens that sees straight behind itself
/// gets the full circle.
/// \throws std::invalid_argument when the size or `samples` (>= 2) is bad or no grid point
/// can be unprojected.
template <class InputCamera>
LensExtent lens_extent(const InputCamera& input, const Eigen::Vector2i& image_size,
                       const Eigen::Matrix3d& R_level_cam = Eigen::Matrix3d::Identity(),
                       int samples = 256);

/// The input's pixels per radian on its optical axis: the image distance between the
/// projections of two rays +-delta off the axis in x, over 2 delta (delta = 1e-4 rad, or the
/// cube root of T's epsilon where that is larger).
/// \throws std::invalid_argument when the input cannot project its own axis.
template <class InputCamera>
double lens_pixels_per_radian(const InputCamera& input);

/// \brief The views of `options.set` for an input image of `image_size` seen by `input`.
///
/// Panorama: one EC camera, fx = fy = pixels_per_radian, covering the lens's azimuth range
/// and its elevation range clipped to +-max_elevation_deg, its columns and rows laid out so
/// that pixel -0.5 is the smallest angle. Pinhole: n square PH views of pinhole_fov_deg with
/// f = pixels_per_radian, looking level at azimuths spread evenly over the lens's range, n the
/// least count whose neighbours overlap by at least pinhole_overlap (one view centred in the
/// range when the lens is narrower than a view).
/// \throws std::invalid_argument for options out of range and where lens_extent() throws.
template <class InputCamera>
std::vector<CropCamera<typename InputCamera::Scalar>> make_views(const InputCamera& input,
                                                                 const Eigen::Vector2i& image_size,
                                                                 const ViewOptions& options = {});

/// \brief A box found in `view` as a box in the input image: the bounding rectangle of
/// `samples_per_side` points along each of its sides carried through crop_to_input(), clipped
/// to the input image.
///
/// The mapping is continuous and one-to-one, so the image of the box's outline bounds the
/// image of the box; between sample points a side's image may bulge slightly further out
/// (2e-4 px for person boxes in the views of a 195 deg lens, tests/test_views.cpp). Points the
/// models cannot map (outside the lens) are left out; std::nullopt when fewer than half of them
/// map, or the clipped box is empty.
template <class T, class InputCamera>
std::optional<Box> view_box_to_input(const CropCamera<T>& view, const InputCamera& input,
                                     const Eigen::Vector2i& image_size, const Box& box,
                                     int samples_per_side = 16);

/// A view point (a keypoint) in input pixels; std::nullopt where the models cannot map it.
template <class T, class InputCamera>
std::optional<Eigen::Vector2d> view_point_to_input(const CropCamera<T>& view,
                                                   const InputCamera& input,
                                                   const Eigen::Vector2d& uv_view);

/// The intersection over union of two boxes (0 when either is empty).
inline double box_iou(const Box& a, const Box& b) {
  const double w = std::min(a.x + a.width, b.x + b.width) - std::max(a.x, b.x);
  const double h = std::min(a.y + a.height, b.y + b.height) - std::max(a.y, b.y);
  if (!(w > 0) || !(h > 0)) return 0;
  const double inter = w * h;
  return inter / (a.width * a.height + b.width * b.height - inter);
}

// ---------------------------------------------------------------------------------------------

namespace detail {

inline void check_view_options(const ViewOptions& o) {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("fishproj::make_views: " + what);
  };
  if (!o.R_level_cam.allFinite() ||
      (o.R_level_cam * o.R_level_cam.transpose() - Eigen::Matrix3d::Identity())
              .cwiseAbs()
              .maxCoeff() > 1e-6 ||
      std::abs(o.R_level_cam.determinant() - 1) > 1e-6) {
    fail("R_level_cam must be a rotation");
  }
  if (!std::isfinite(o.pixels_per_radian) || o.pixels_per_radian < 0) {
    fail("pixels_per_radian must be finite and >= 0");
  }
  if (!(o.max_elevation_deg > 0 && o.max_elevation_deg < 90)) {
    fail("max_elevation_deg must be in (0, 90)");
  }
  if (!(o.pinhole_fov_deg > 0 && o.pinhole_fov_deg <= 170)) {
    fail("pinhole_fov_deg must be in (0, 170]");
  }
  if (!(o.pinhole_overlap >= 0 && o.pinhole_overlap <= 0.9)) {
    fail("pinhole_overlap must be in [0, 0.9]");
  }
  if (o.extent_samples < 2) fail("extent_samples must be >= 2");
}

/// The pixel count that covers `angle` radians at `ppr`, at least 1.
inline int pixels_for(double angle, double ppr) {
  return std::max(1, int(std::ceil(angle * ppr - 1e-9)));
}

}  // namespace detail

template <class InputCamera>
LensExtent lens_extent(const InputCamera& input, const Eigen::Vector2i& image_size,
                       const Eigen::Matrix3d& R_level_cam, int samples) {
  using T = typename InputCamera::Scalar;
  if (image_size.x() <= 0 || image_size.y() <= 0) {
    throw std::invalid_argument("fishproj::lens_extent: the image size must be positive");
  }
  if (samples < 2) throw std::invalid_argument("fishproj::lens_extent: samples must be >= 2");
  LensExtent e{1e300, -1e300, 1e300, -1e300};
  bool any = false;
  for (int j = 0; j < samples; ++j) {
    for (int i = 0; i < samples; ++i) {
      const double u = double(i) * (image_size.x() - 1) / (samples - 1);
      const double v = double(j) * (image_size.y() - 1) / (samples - 1);
      Eigen::Matrix<T, 3, 1> ray;
      if (!input.unproject(Eigen::Matrix<T, 2, 1>(T(u), T(v)), ray)) continue;
      const Eigen::Vector3d r = R_level_cam * ray.template cast<double>();
      const double azimuth = std::atan2(r.x(), r.z());
      const double elevation = std::atan2(r.y(), std::hypot(r.x(), r.z()));
      e.azimuth_min = std::min(e.azimuth_min, azimuth);
      e.azimuth_max = std::max(e.azimuth_max, azimuth);
      e.elevation_min = std::min(e.elevation_min, elevation);
      e.elevation_max = std::max(e.elevation_max, elevation);
      any = true;
    }
  }
  if (!any) {
    throw std::invalid_argument("fishproj::lens_extent: the camera unprojects no pixel");
  }
  return e;
}

template <class InputCamera>
double lens_pixels_per_radian(const InputCamera& input) {
  using T = typename InputCamera::Scalar;
  // Central differences over +-delta: the truncation error is O(delta^2) relative, the
  // rounding error O(eps / delta) relative; delta = cbrt(eps) balances them (5e-3 rad for
  // float), but at least 1e-4 rad.
  double delta = 1e-4;
  if constexpr (std::is_floating_point_v<T>) {
    delta = std::max(delta, std::cbrt(double(std::numeric_limits<T>::epsilon())));
  }
  Eigen::Matrix<T, 2, 1> uv0, uv1;
  if (!input.project(Eigen::Matrix<T, 3, 1>(T(-std::sin(delta)), T(0), T(std::cos(delta))), uv0) ||
      !input.project(Eigen::Matrix<T, 3, 1>(T(std::sin(delta)), T(0), T(std::cos(delta))), uv1)) {
    throw std::invalid_argument(
        "fishproj::lens_pixels_per_radian: the camera cannot project "
        "its optical axis");
  }
  return (uv1 - uv0).template cast<double>().norm() / (2 * delta);
}

template <class InputCamera>
std::vector<CropCamera<typename InputCamera::Scalar>> make_views(const InputCamera& input,
                                                                 const Eigen::Vector2i& image_size,
                                                                 const ViewOptions& options) {
  using T = typename InputCamera::Scalar;
  detail::check_view_options(options);
  const double pi = double(EIGEN_PI), deg = pi / 180;
  const LensExtent e = lens_extent(input, image_size, options.R_level_cam, options.extent_samples);
  const double ppr =
      options.pixels_per_radian > 0 ? options.pixels_per_radian : lens_pixels_per_radian(input);
  std::vector<CropCamera<T>> views;
  if (options.set == ViewSet::kPanorama) {
    const double max_el = options.max_elevation_deg * deg;
    const double el_min = std::max(e.elevation_min, -max_el);
    const double el_max = std::min(e.elevation_max, max_el);
    CropCamera<T> view;
    view.projection = Projection::kEquidistantCylindrical;
    view.R_crop_cam = options.R_level_cam.cast<T>();
    view.width = detail::pixels_for(e.azimuth_max - e.azimuth_min, ppr);
    view.height = detail::pixels_for(el_max - el_min, ppr);
    // u = f * azimuth + cx with u = -0.5 at the smallest azimuth; the same for the rows.
    view.camera = EquidistantCylindrical<T>(Eigen::Matrix<T, 4, 1>(
        T(ppr), T(ppr), T(-0.5 - ppr * e.azimuth_min), T(-0.5 - ppr * el_min)));
    views.push_back(view);
    return views;
  }
  const double fov = options.pinhole_fov_deg * deg;
  const double span = e.azimuth_max - e.azimuth_min;
  const double step = fov * (1 - options.pinhole_overlap);
  const int n = span <= fov ? 1 : int(std::ceil((span - fov) / step - 1e-9)) + 1;
  const double spacing = n > 1 ? (span - fov) / (n - 1) : 0.0;
  const double first = n > 1 ? e.azimuth_min + fov / 2 : (e.azimuth_min + e.azimuth_max) / 2;
  const int size = detail::pixels_for(2 * std::tan(fov / 2), ppr);
  const T c = (T(size) - T(1)) / T(2);
  for (int i = 0; i < n; ++i) {
    const double azimuth = first + i * spacing;
    CropCamera<T> view;
    view.projection = Projection::kPinhole;
    view.width = view.height = size;
    view.camera = Pinhole<T>(Eigen::Matrix<T, 4, 1>(T(ppr), T(ppr), c, c));
    const Eigen::Matrix3d R_view_level =
        look_at(Eigen::Vector3d(std::sin(azimuth), 0, std::cos(azimuth)));
    view.R_crop_cam = (R_view_level * options.R_level_cam).cast<T>();
    views.push_back(view);
  }
  return views;
}

template <class T, class InputCamera>
std::optional<Eigen::Vector2d> view_point_to_input(const CropCamera<T>& view,
                                                   const InputCamera& input,
                                                   const Eigen::Vector2d& uv_view) {
  Eigen::Matrix<T, 2, 1> uv;
  if (!uv_view.allFinite() || !crop_to_input(view, input, uv_view.cast<T>(), uv)) {
    return std::nullopt;
  }
  return uv.template cast<double>();
}

template <class T, class InputCamera>
std::optional<Box> view_box_to_input(const CropCamera<T>& view, const InputCamera& input,
                                     const Eigen::Vector2i& image_size, const Box& box,
                                     int samples_per_side) {
  if (samples_per_side < 1) {
    throw std::invalid_argument("fishproj::view_box_to_input: samples_per_side must be >= 1");
  }
  if (!std::isfinite(box.x) || !std::isfinite(box.y) || !std::isfinite(box.width) ||
      !std::isfinite(box.height) || !(box.width > 0) || !(box.height > 0)) {
    return std::nullopt;
  }
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
  int mapped = 0;
  const auto corners = box.corners();
  for (std::size_t s = 0; s < 4; ++s) {
    for (int i = 0; i < samples_per_side; ++i) {
      const double t = double(i) / samples_per_side;
      const auto q =
          view_point_to_input(view, input, (1 - t) * corners[s] + t * corners[(s + 1) % 4]);
      if (!q) continue;
      lo = lo.cwiseMin(*q);
      hi = hi.cwiseMax(*q);
      ++mapped;
    }
  }
  if (2 * mapped < 4 * samples_per_side) return std::nullopt;
  lo = lo.cwiseMax(Eigen::Vector2d(-0.5, -0.5));
  hi = hi.cwiseMin(Eigen::Vector2d(image_size.x() - 0.5, image_size.y() - 0.5));
  if (!(hi.x() > lo.x()) || !(hi.y() > lo.y())) return std::nullopt;
  return Box{lo.x(), lo.y(), hi.x() - lo.x(), hi.y() - lo.y()};
}

}  // namespace fishproj
