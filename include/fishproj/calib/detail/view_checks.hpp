// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Input checks of target calibration: the first problem with the observations, as a message
/// naming the view and the point, found before anything is solved.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace fishproj {

namespace detail::calib {

inline constexpr std::size_t kMinPointsPerView = 6;

inline std::string view_name(std::size_t v) { return "view " + std::to_string(v); }

inline std::string format_point(const Eigen::Vector2d& p) {
  char buffer[96];
  std::snprintf(buffer, sizeof buffer, "(%g, %g)", p.x(), p.y());
  return buffer;
}

/// sqrt(smallest / largest eigenvalue) of the points' scatter matrix: 0 for points on a line,
/// 1 for an isotropic spread.
inline double spread_ratio(const std::vector<Eigen::Vector2d>& points) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points) mean += p;
  mean /= double(points.size());
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (const auto& p : points) scatter += (p - mean) * (p - mean).transpose();
  // The eigenvalues of the symmetric 2x2 in closed form.
  const double mean_ev = 0.5 * (scatter(0, 0) + scatter(1, 1));
  const double half_gap = std::hypot(0.5 * (scatter(0, 0) - scatter(1, 1)), scatter(0, 1));
  const double large = mean_ev + half_gap, small = std::max(mean_ev - half_gap, 0.0);
  return large > 0 ? std::sqrt(small / large) : 0.0;
}

/// The first problem found, or an empty string: fewer than min_views views, a view with
/// mismatched sizes or fewer than kMinPointsPerView points, a non-finite value, board points off
/// the z = 0 plane, or board points or image corners (nearly) on one line (spread ratio below
/// 1e-3: no pose or focal length can be told from such a view). View: anything with members
/// board_points (3-vectors) and corners (2-vectors).
template <class View>
std::string find_view_problem(const std::vector<View>& views, int width, int height,
                              int min_views) {
  if (width <= 0 || height <= 0)
    return "image size " + std::to_string(width) + "x" + std::to_string(height) + " is not valid";
  if (views.size() < std::size_t(std::max(min_views, 1)))
    return "too few views: " + std::to_string(views.size()) + " given, at least " +
           std::to_string(min_views) + " needed";
  constexpr double kMinSpread = 1e-3;
  std::vector<Eigen::Vector2d> board_xy, corners;
  for (std::size_t v = 0; v < views.size(); ++v) {
    const auto& view = views[v];
    const std::string name = view_name(v);
    if (view.board_points.size() != view.corners.size())
      return name + ": " + std::to_string(view.board_points.size()) + " board points but " +
             std::to_string(view.corners.size()) + " corners";
    if (view.corners.size() < kMinPointsPerView)
      return name + ": " + std::to_string(view.corners.size()) + " points, at least " +
             std::to_string(kMinPointsPerView) + " needed";
    double extent = 0;
    for (const Eigen::Vector3d& b : view.board_points)
      extent = std::max(extent, b.head<2>().norm());
    board_xy.clear();
    corners.clear();
    for (std::size_t i = 0; i < view.corners.size(); ++i) {
      const Eigen::Vector3d& b = view.board_points[i];
      if (!b.allFinite()) return name + ": board point " + std::to_string(i) + " is not finite";
      if (!view.corners[i].allFinite())
        return name + ": corner " + std::to_string(i) + " is not finite " +
               format_point(view.corners[i]);
      if (std::abs(b.z()) > 1e-9 * (1 + extent))
        return name + ": board point " + std::to_string(i) +
               " is off the z = 0 plane (the target must be planar, z = " + std::to_string(b.z()) +
               ")";
      board_xy.push_back(b.head<2>());
      corners.push_back(view.corners[i]);
    }
    if (spread_ratio(board_xy) < kMinSpread) return name + ": the board points are collinear";
    if (spread_ratio(corners) < kMinSpread)
      return name + ": the image corners are collinear (the board seen edge-on?)";
  }
  return std::string();
}

}  // namespace detail::calib
}  // namespace fishproj
