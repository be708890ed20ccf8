// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Views for detection on wide-angle images, for any orientation of the camera: equidistant-
/// cylindrical panoramas of the whole lens (with pinhole views of the poles where it sees them),
/// or pinhole views covering it, each a CropCamera that warp_crop() renders from the input
/// image; and boxes and points found in a view mapped back into input pixels through the two
/// models.
///
/// A detector trained on ordinary photos expects upright, unbent people. Seen by a fisheye, a
/// person near the rim is tilted and curved, and a camera looking down or up sees its people
/// rolled about the image centre; in the panorama (EC: columns are azimuth, rows elevation,
/// both in angle, in the world's level frame) vertical lines of the world stay vertical and
/// straight, and in a pinhole view rolled upright straight lines stay straight and the world's
/// up points up. Where the world's up is not known, the views are laid out for the image's up
/// rolled by each of a few angles.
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
#include "fishproj/warp/detail/view_layout.hpp"

namespace fishproj {

/// The kinds of view set.
enum class ViewSet {
  kPanorama,  ///< equidistant-cylindrical (EC) views of the whole lens, and pinhole views of
              ///< the poles where the lens sees them
  kPinhole,   ///< pinhole (PH) views on rings of elevation covering the whole lens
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
  /// The world's up direction in the input camera's frame (any non-zero length), where it is
  /// known: the views are laid out in the level frame it defines (level_rotation()) and each is
  /// rolled so that up points up in it (a pole view, where no direction is up, at each of
  /// `rolls_deg`). Unset, the orientation is unknown: the view set is laid out once for each
  /// of `rolls_deg`, with up taken as the image's up (0, -1, 0) rolled by that angle about the
  /// optical axis (towards +x: clockwise in the image), so that a person at roll rho in the
  /// image is upright in the views of roll rho.
  std::optional<Eigen::Vector3d> up;
  /// The rolls in degrees (see `up`): {0} for a detector that finds people at any roll, every
  /// 2 x its tolerance otherwise.
  std::vector<double> rolls_deg{0.0};
  /// Angular resolution of the views at their centres in pixels per radian; 0 takes the
  /// input's own on its optical axis (lens_pixels_per_radian()), so nothing is magnified or
  /// shrunk there.
  double pixels_per_radian = 0;
  /// Panorama: its rows reach at most this far above and below the horizon, in (0, 90) (EC
  /// stretches the rows near the poles without limit); the lens's field beyond it is seen by a
  /// pinhole view of each pole.
  double max_elevation_deg = 80;
  /// Pinhole: each view's horizontal and vertical field of view, in (0, 170] degrees.
  double pinhole_fov_deg = 90;
  /// The angular size of a person that must fit whole into at least one view, degrees; 0 takes
  /// a quarter of the lens's field (lens_field_angle()).
  double whole_deg = 0;
  /// The lens's field is sampled on a grid of about this many pixels per side.
  int extent_samples = 256;
};

/// The directions a lens sees, in a frame R * camera: azimuth atan2(x, z) and elevation
/// atan2(y, sqrt(x^2 + z^2)) (y down, as EquidistantCylindrical has them), in radians.
struct LensExtent {
  double azimuth_min = 0, azimuth_max = 0, elevation_min = 0, elevation_max = 0;
};

/// \brief The unit rays (input camera frame) of the input image's pixels on a grid of
/// `samples` x `samples` points over the whole image (pixel centres, corners included) that the
/// camera can unproject: the lens's field as far as the sensor holds it.
/// \throws std::invalid_argument when the size or `samples` (>= 2) is bad or no grid point
/// can be unprojected.
template <class InputCamera>
std::vector<Eigen::Vector3d> lens_field_rays(const InputCamera& input,
                                             const Eigen::Vector2i& image_size, int samples = 256);

/// The lens's field of view in radians: twice the largest angle between the optical axis and
/// a ray of lens_field_rays() (the 195 deg lens on its 1920 x 1200 sensor: 183 deg, at the
/// corners). \throws std::invalid_argument as lens_field_rays().
template <class InputCamera>
double lens_field_angle(const InputCamera& input, const Eigen::Vector2i& image_size,
                        int samples = 256);

/// \brief The azimuth and elevation ranges of the rays of lens_field_rays() rotated by
/// R_level_cam. Azimuths wrap at +-pi, so a lens that sees straight behind itself gets the
/// full circle.
/// \throws std::invalid_argument as lens_field_rays().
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

/// \brief The views of `options.set` for an input image of `image_size` seen by `input`, for
/// any orientation of the camera: every ray of the lens's field (lens_field_rays(), and the
/// rays between its grid points) lies in at least one view, and every person of angular size
/// w = whole_deg that lies whole on the sensor (a disc of rays of radius r = w / 2) lies whole
/// in at least one view. Each view is a camera with square pixels, f = pixels_per_radian.
///
/// Per frame (the level frame of `up`, or one per roll where up is unknown), with elevation e
/// and azimuth about the frame's vertical axis. The people's centres are the rays of a grid of
/// half the density (spacing s) whose disc of r - s lies on the sensor; a view holds one where
/// its disc of r + s lies inside the view, which holds every person within s of it.
///  - Panorama: EC views whose columns are azimuth and rows elevation, so that vertical lines
///    of the world stay vertical and straight. The rows span the field's elevations, clipped to
///    +-max_elevation_deg (E). Where the field leaves a gap in azimuth, one view covers the
///    field's azimuths, its seam in the gap; where it does not (a lens that sees all around),
///    two views centred half a turn apart, each 180 deg + 2 d wide, d = asin(sin(r + s) /
///    cos e_c) the widest azimuth half-width of a person whole in the rows (e_c: the largest
///    |e| of a centre, at most E - r). Where the field passes E, or a centre E - r - s, a
///    pinhole view of that pole, of half field 90 deg - E + 2 (r + s), sees the rest.
///  - Pinhole: square PH views of pinhole_fov_deg, chosen from candidates rolled upright
///    (look_at() with the frame's up) at every 10 deg of elevation, at most 10 deg apart along
///    each ring, and one at each pole: a greedy cover of the centres (each time the candidate
///    that holds the most centres not yet held, the first of equals), then for each ray of the
///    field that no chosen view sees, the candidate whose axis lies nearest it.
/// Pole views, in which no direction is up, come at each of `rolls_deg` (known up); their
/// image's top points towards azimuth 0 (the frame's z) at roll 0, the limit of a view at
/// azimuth 0 tilted to the pole.
///
/// The layout costs tens of milliseconds (the sensor's rim is tested around every centre):
/// make the views once per camera, not per frame.
/// \throws std::invalid_argument for options out of range (a zero or non-finite up, w so large
/// that the pole view would exceed 170 deg or the person would not fit into a pinhole view) and
/// where lens_field_rays() throws.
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
/// (up to 0.04 px for person boxes in the views of a 195 deg lens, tests/test_views.cpp). Points
/// the models cannot map (outside the lens) are left out; std::nullopt when fewer than half of them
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
  if (o.up && (!o.up->allFinite() || !(o.up->norm() > 0))) {
    fail("up must be finite and non-zero");
  }
  if (o.rolls_deg.empty() || std::any_of(o.rolls_deg.begin(), o.rolls_deg.end(),
                                         [](double r) { return !std::isfinite(r); })) {
    fail("rolls_deg must hold at least one finite roll");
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
  if (!(o.whole_deg >= 0 && o.whole_deg < 180)) fail("whole_deg must be in [0, 180)");
  if (o.extent_samples < 4) fail("extent_samples must be >= 4");
}

}  // namespace detail

template <class InputCamera>
std::vector<Eigen::Vector3d> lens_field_rays(const InputCamera& input,
                                             const Eigen::Vector2i& image_size, int samples) {
  return detail::field_grid(input, image_size, samples).rays;
}

template <class InputCamera>
double lens_field_angle(const InputCamera& input, const Eigen::Vector2i& image_size, int samples) {
  double widest = 0;
  for (const Eigen::Vector3d& r : lens_field_rays(input, image_size, samples)) {
    widest = std::max(widest, std::atan2(std::hypot(r.x(), r.y()), r.z()));
  }
  return 2 * widest;
}

template <class InputCamera>
LensExtent lens_extent(const InputCamera& input, const Eigen::Vector2i& image_size,
                       const Eigen::Matrix3d& R_level_cam, int samples) {
  LensExtent e{1e300, -1e300, 1e300, -1e300};
  for (const Eigen::Vector3d& ray : lens_field_rays(input, image_size, samples)) {
    const Eigen::Vector3d r = R_level_cam * ray;
    e.azimuth_min = std::min(e.azimuth_min, detail::azimuth_of(r));
    e.azimuth_max = std::max(e.azimuth_max, detail::azimuth_of(r));
    e.elevation_min = std::min(e.elevation_min, detail::elevation_of(r));
    e.elevation_max = std::max(e.elevation_max, detail::elevation_of(r));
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
  const detail::FieldGrid field = detail::field_grid(input, image_size, options.extent_samples);
  double widest = 0;  // off the axis
  for (const Eigen::Vector3d& ray : field.rays) {
    widest = std::max(widest, std::atan2(std::hypot(ray.x(), ray.y()), ray.z()));
  }
  const double whole = options.whole_deg > 0 ? options.whole_deg * deg : widest / 2;
  const double r = whole / 2;
  const double max_el = options.max_elevation_deg * deg;
  const double half_fov = options.pinhole_fov_deg * deg / 2;
  // The centres of whole people, from a coarser grid: a person whole in the field has a grid
  // ray within the grid's spacing s of its centre whose disc of r - s is on the sensor, and a
  // view that holds that ray's disc of r + s holds the person.
  const detail::FieldGrid coarse =
      detail::field_grid(input, image_size, std::max(2, options.extent_samples / 2));
  const double margin = r + coarse.spacing;
  if (options.set == ViewSet::kPanorama && pi / 2 - max_el + 2 * margin > 85 * deg) {
    throw std::invalid_argument(
        "fishproj::make_views: whole_deg is too large for max_elevation_deg (the pole views "
        "would exceed 170 deg)");
  }
  if (options.set == ViewSet::kPinhole && !(half_fov > margin)) {
    throw std::invalid_argument(
        "fishproj::make_views: pinhole_fov_deg must exceed whole_deg (the person must fit "
        "into a view)");
  }
  const std::vector<Eigen::Vector3d> deep =
      detail::deep_rays(input, image_size, coarse.rays, std::max(0.0, r - coarse.spacing));
  const double ppr =
      options.pixels_per_radian > 0 ? options.pixels_per_radian : lens_pixels_per_radian(input);
  // Each frame with the rolls of its pole views.
  std::vector<std::pair<Eigen::Matrix3d, std::vector<double>>> frames;
  std::vector<double> rolls;
  for (const double roll : options.rolls_deg) rolls.push_back(roll * deg);
  if (options.up) {
    frames.emplace_back(level_rotation(*options.up), rolls);
  } else {
    for (const double roll : rolls) {
      frames.emplace_back(detail::roll_rotation(roll), std::vector<double>{0.0});
    }
  }
  std::vector<CropCamera<T>> views;
  for (const auto& [R, pole_rolls] : frames) {
    detail::FrameField f;
    f.deep_margin = margin;
    for (const Eigen::Vector3d& ray : field.rays) f.rays.push_back(R * ray);
    for (const Eigen::Vector3d& ray : deep) f.deep.push_back(R * ray);
    if (options.set == ViewSet::kPanorama) {
      detail::panorama_views<T>(f, R, r, field.spacing, ppr, max_el, pole_rolls, views);
    } else {
      detail::pinhole_views<T>(f, R, ppr, half_fov, pole_rolls, views);
    }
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
