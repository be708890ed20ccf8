// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The layout of make_views() (fishproj/warp/views.hpp): the lens's field sampled on a grid, the
/// centres of the people that fit whole into it, and the panorama and pinhole views of one frame.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <utility>
#include <vector>

#include "fishproj/camera/equidistant_cylindrical.hpp"
#include "fishproj/camera/pinhole.hpp"
#include "fishproj/geometry/look_at.hpp"
#include "fishproj/warp/crop_camera.hpp"

namespace fishproj::detail {

/// The unit rays of the grid points of an image that a camera unprojects, and how far a ray of
/// the field can lie from the nearest of them: half the widest diagonal (in angle) of a grid
/// cell whose four corners unproject.
struct FieldGrid {
  std::vector<Eigen::Vector3d> rays;
  double spacing = 0;
};

template <class InputCamera>
FieldGrid field_grid(const InputCamera& input, const Eigen::Vector2i& image_size, int samples) {
  using T = typename InputCamera::Scalar;
  if (image_size.x() <= 0 || image_size.y() <= 0) {
    throw std::invalid_argument("fishproj::lens_field_rays: the image size must be positive");
  }
  if (samples < 2) throw std::invalid_argument("fishproj::lens_field_rays: samples must be >= 2");
  const std::size_t n = std::size_t(samples);
  std::vector<Eigen::Vector3d> grid(n * n);
  std::vector<bool> valid(n * n, false);
  FieldGrid out;
  out.rays.reserve(n * n);
  for (std::size_t j = 0; j < n; ++j) {
    for (std::size_t i = 0; i < n; ++i) {
      const double u = double(i) * (image_size.x() - 1) / double(n - 1);
      const double v = double(j) * (image_size.y() - 1) / double(n - 1);
      Eigen::Matrix<T, 3, 1> ray;
      if (!input.unproject(Eigen::Matrix<T, 2, 1>(T(u), T(v)), ray)) continue;
      const Eigen::Vector3d r = ray.template cast<double>();
      if (!r.allFinite() || !(r.norm() > 0)) continue;
      grid[j * n + i] = r.normalized();
      valid[j * n + i] = true;
      out.rays.push_back(grid[j * n + i]);
    }
  }
  if (out.rays.empty()) {
    throw std::invalid_argument("fishproj::lens_field_rays: the camera unprojects no pixel");
  }
  for (std::size_t j = 0; j + 1 < n; ++j) {
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const std::size_t a = j * n + i, b = a + 1, c = a + n, d = c + 1;
      if (!valid[a] || !valid[b] || !valid[c] || !valid[d]) continue;
      out.spacing = std::max(
          {out.spacing, angle_between(grid[a], grid[d]) / 2, angle_between(grid[b], grid[c]) / 2});
    }
  }
  return out;
}

/// A ray at angle `radius` from the unit ray `c`, in direction `theta` around it.
inline Eigen::Vector3d ray_around(const Eigen::Vector3d& c, double radius, double theta) {
  const Eigen::Vector3d helper =
      std::abs(c.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d u = c.cross(helper).normalized(), v = c.cross(u);
  return std::cos(radius) * c + std::sin(radius) * (std::cos(theta) * u + std::sin(theta) * v);
}

/// The rays of `rays` around which a disc of angular radius `radius` lies on the sensor: its
/// rim, 32 rays, all project into the image ([-0.5, size - 0.5], pixel centres at integers).
template <class InputCamera>
std::vector<Eigen::Vector3d> deep_rays(const InputCamera& input, const Eigen::Vector2i& image_size,
                                       const std::vector<Eigen::Vector3d>& rays, double radius) {
  using T = typename InputCamera::Scalar;
  constexpr int kRim = 32;
  std::vector<Eigen::Vector3d> out;
  for (const Eigen::Vector3d& c : rays) {
    bool inside = true;
    for (int k = 0; k < kRim && inside; ++k) {
      Eigen::Matrix<T, 2, 1> uv;
      const Eigen::Vector3d p = ray_around(c, radius, 2 * double(EIGEN_PI) * k / kRim);
      inside = input.project(p.cast<T>(), uv) && double(uv.x()) >= -0.5 && double(uv.y()) >= -0.5 &&
               double(uv.x()) <= image_size.x() - 0.5 && double(uv.y()) <= image_size.y() - 0.5;
    }
    if (inside) out.push_back(c);
  }
  return out;
}

/// The pixel count that covers `angle` radians at `ppr`, at least 1.
inline int pixels_for(double angle, double ppr) {
  return std::max(1, int(std::ceil(angle * ppr - 1e-9)));
}

inline double elevation_of(const Eigen::Vector3d& r) {
  return std::atan2(r.y(), std::hypot(r.x(), r.z()));
}
inline double azimuth_of(const Eigen::Vector3d& r) { return std::atan2(r.x(), r.z()); }
/// The unit direction of azimuth a and elevation e (y down).
inline Eigen::Vector3d direction(double a, double e) {
  return {std::sin(a) * std::cos(e), std::sin(e), std::cos(a) * std::cos(e)};
}

/// A roll by `rho` (towards +x: clockwise in the image) of a view or a frame: level_rotation()
/// of the image's up rolled by rho.
inline Eigen::Matrix3d roll_rotation(double rho) {
  return level_rotation(Eigen::Vector3d(std::sin(rho), -std::cos(rho), 0.0));
}

/// A view looking at a pole of the frame (sign +1: down, the nadir; -1: up, the zenith), its
/// image's top towards azimuth 0 (+z) for the nadir and away from it for the zenith: the limit
/// of a view at azimuth 0 tilted down, or up, to the pole.
inline Eigen::Matrix3d pole_rotation(double sign) {
  Eigen::Matrix3d R;
  R.row(0) = Eigen::RowVector3d(1, 0, 0);
  R.row(2) = Eigen::RowVector3d(0, sign, 0);
  R.row(1) = R.row(2).cross(R.row(0));
  return R;
}

/// A square pinhole view of half field `half` (radians) at `ppr` pixels per radian.
template <class T>
CropCamera<T> pinhole_view(double half, double ppr, const Eigen::Matrix3d& R_view_cam) {
  CropCamera<T> view;
  view.projection = Projection::kPinhole;
  view.width = view.height = pixels_for(2 * std::tan(half), ppr);
  const T c = (T(view.width) - T(1)) / T(2);
  view.camera = Pinhole<T>(Eigen::Matrix<T, 4, 1>(T(ppr), T(ppr), c, c));
  view.R_crop_cam = R_view_cam.cast<T>();
  return view;
}

/// What one frame's layout works from (rays in the frame's coordinates).
struct FrameField {
  std::vector<Eigen::Vector3d> rays;  ///< the field (every one must lie in a view)
  std::vector<Eigen::Vector3d> deep;  ///< centres of whole people (each whole in a view)
  double deep_margin = 0;  ///< a whole person's radius r widened by the deep grid's spacing
};

/// The panorama views of one frame (make_views()): EC rows over the field's elevations up to
/// +-max_el; one view with its seam in the field's largest azimuth gap, or two half a turn apart
/// each 180 deg + 2 d wide where no gap is left (d: the widest azimuth half-width of a person
/// whole in the rows); a pinhole view of half field h = pi / 2 - max_el + 2 r at each pole
/// that a ray of the field passes max_el or a whole person's centre max_el - r.
template <class T>
void panorama_views(const FrameField& f, const Eigen::Matrix3d& R_frame_cam, double r,
                    double spacing, double ppr, double max_el,
                    const std::vector<double>& pole_rolls, std::vector<CropCamera<T>>& views) {
  const double pi = double(EIGEN_PI);
  double el_min = 1e300, el_max = -1e300, deep_el = 0;
  bool deep_above = false, deep_below = false;
  std::vector<double> azimuths;
  for (const Eigen::Vector3d& ray : f.rays) {
    const double e = elevation_of(ray);
    el_min = std::min(el_min, e);
    el_max = std::max(el_max, e);
    if (std::abs(e) <= max_el) azimuths.push_back(azimuth_of(ray));
  }
  for (const Eigen::Vector3d& ray : f.deep) {
    const double e = elevation_of(ray);
    deep_el = std::max(deep_el, std::abs(e));
    deep_below = deep_below || e > max_el - f.deep_margin;
    deep_above = deep_above || e < -(max_el - f.deep_margin);
  }
  if (!azimuths.empty()) {
    const double lo = std::max(el_min - spacing, -max_el), hi = std::min(el_max + spacing, max_el);
    // The widest azimuth half-width of a person of radius r whole in the rows.
    const double e_c = std::max(0.0, std::min(max_el - r, deep_el));
    const double d = std::asin(std::min(1.0, std::sin(f.deep_margin) / std::cos(e_c)));
    std::sort(azimuths.begin(), azimuths.end());
    double gap = azimuths.front() + 2 * pi - azimuths.back(), gap_end = azimuths.front();
    for (std::size_t i = 1; i < azimuths.size(); ++i) {
      if (azimuths[i] - azimuths[i - 1] > gap) {
        gap = azimuths[i] - azimuths[i - 1];
        gap_end = azimuths[i];
      }
    }
    // The grid leaves gaps of up to 2 spacing / cos(max_el) between neighbouring rays.
    std::vector<std::pair<double, double>> spans;  // (centre azimuth, width)
    if (gap > 4 * spacing / std::cos(max_el)) {
      const double covered = 2 * pi - gap + 2 * spacing / std::cos(max_el);
      spans.emplace_back(gap_end - spacing / std::cos(max_el) + covered / 2, covered);
    } else {
      spans.emplace_back(0.0, pi + 2 * d);
      spans.emplace_back(pi, pi + 2 * d);
    }
    for (const auto& [centre, width] : spans) {
      CropCamera<T> view;
      view.projection = Projection::kEquidistantCylindrical;
      view.R_crop_cam = (look_at(direction(centre, 0), Eigen::Vector3d(0, -1, 0)) * R_frame_cam)
                            .template cast<T>();
      view.width = pixels_for(width, ppr);
      view.height = pixels_for(hi - lo, ppr);
      // u = f * azimuth + cx, azimuth 0 in the middle; v = -0.5 at elevation lo.
      view.camera = EquidistantCylindrical<T>(
          Eigen::Matrix<T, 4, 1>(T(ppr), T(ppr), T(-0.5 + ppr * width / 2), T(-0.5 - ppr * lo)));
      views.push_back(view);
    }
  }
  const double half = pi / 2 - max_el + 2 * f.deep_margin;
  for (const double sign : {1.0, -1.0}) {
    const bool needed =
        sign > 0 ? (el_max > max_el || deep_below) : (el_min < -max_el || deep_above);
    if (!needed) continue;
    for (const double roll : pole_rolls) {
      views.push_back(
          pinhole_view<T>(half, ppr, roll_rotation(roll) * pole_rotation(sign) * R_frame_cam));
    }
  }
}

/// The pinhole views of one frame (make_views()): from candidate views rolled upright at
/// every 10 deg of elevation and at most 10 deg apart along each ring of elevation, and one at
/// each pole, the greedy cover of the whole people's centres (each time the candidate that
/// holds the most centres not yet held, the first of equals), a centre held where a disc of
/// deep_margin around it lies inside the view; then, for each ray of the field that no chosen
/// view sees, the candidate whose axis lies nearest it. Pole views come at each roll.
template <class T>
void pinhole_views(const FrameField& f, const Eigen::Matrix3d& R_frame_cam, double ppr,
                   double half_fov, const std::vector<double>& pole_rolls,
                   std::vector<CropCamera<T>>& views) {
  const double pi = double(EIGEN_PI), deg = pi / 180;
  struct Candidate {
    Eigen::Matrix3d R_view_frame;
    bool pole = false;
  };
  std::vector<Candidate> candidates;
  for (const double sign : {1.0, -1.0}) candidates.push_back({pole_rotation(sign), true});
  for (int k = -8; k <= 8; ++k) {
    const double e = 10 * k * deg;
    const int n = std::max(1, int(std::ceil(36 * std::cos(e) - 1e-9)));
    for (int i = 0; i < n; ++i) {
      candidates.push_back(
          {look_at(direction(2 * pi * i / n, e), Eigen::Vector3d(0, -1, 0)), false});
    }
  }
  // A disc of radius m around v lies inside the view where v is at least m from each of the
  // four side planes (inward normals (+-cos a, 0, sin a), (0, +-cos a, sin a)).
  const double ca = std::cos(half_fov), sa = std::sin(half_fov), sm = std::sin(f.deep_margin);
  const auto holds = [&](const Candidate& c, const Eigen::Vector3d& ray) {
    const Eigen::Vector3d v = c.R_view_frame * ray;
    return v.z() * sa - std::abs(v.x()) * ca >= sm && v.z() * sa - std::abs(v.y()) * ca >= sm;
  };
  std::vector<std::vector<std::size_t>> held(candidates.size());
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    for (std::size_t i = 0; i < f.deep.size(); ++i) {
      if (holds(candidates[c], f.deep[i])) held[c].push_back(i);
    }
  }
  std::vector<bool> covered(f.deep.size(), false), chosen(candidates.size(), false);
  for (std::size_t left = f.deep.size(); left > 0;) {
    std::size_t best = 0, best_count = 0;
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      if (chosen[c]) continue;
      const std::size_t count = std::size_t(std::count_if(
          held[c].begin(), held[c].end(), [&](std::size_t i) { return !covered[i]; }));
      if (count > best_count) {
        best = c;
        best_count = count;
      }
    }
    if (best_count == 0) break;  // the rest fits no view (cannot happen: checked by the caller)
    chosen[best] = true;
    for (const std::size_t i : held[best]) {
      if (!covered[i]) --left;
      covered[i] = true;
    }
  }
  const double t = std::tan(half_fov);
  const auto sees = [&](std::size_t c, const Eigen::Vector3d& ray) {
    const Eigen::Vector3d v = candidates[c].R_view_frame * ray;
    return v.z() > 0 && std::abs(v.x()) <= t * v.z() && std::abs(v.y()) <= t * v.z();
  };
  for (const Eigen::Vector3d& ray : f.rays) {
    bool seen = false;
    for (std::size_t c = 0; c < candidates.size() && !seen; ++c) seen = chosen[c] && sees(c, ray);
    if (seen) continue;
    std::size_t nearest = 0;
    for (std::size_t c = 1; c < candidates.size(); ++c) {
      if (candidates[c].R_view_frame.row(2).dot(ray) >
          candidates[nearest].R_view_frame.row(2).dot(ray)) {
        nearest = c;
      }
    }
    chosen[nearest] = true;
  }
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    if (!chosen[c]) continue;
    const Eigen::Matrix3d R = candidates[c].R_view_frame * R_frame_cam;
    if (!candidates[c].pole) {
      views.push_back(pinhole_view<T>(half_fov, ppr, R));
      continue;
    }
    for (const double roll : pole_rolls) {
      views.push_back(pinhole_view<T>(half_fov, ppr, roll_rotation(roll) * R));
    }
  }
}

}  // namespace fishproj::detail
