// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Initial values for target calibration that need no guess from the user:
///  - per model, the parameter names, bounds and a starting camera for a focal length f with
///    the principal point at the image centre (ModelTraits);
///  - the pose of a planar board from the unit rays through its corners (pose_from_rays): a
///    ray-to-plane homography H = [r1 r2 t] solved by DLT from d_i x (H b_i) = 0. Rays rather
///    than x/z, so that corners more than 90 degrees off the axis count like any other;
///  - a search over a log-spaced grid of focal lengths: for each, every view's pose from the
///    rays of the starting camera, scored by the truncated reprojection error; the best wins.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "fishproj/calib/detail/reprojection_cost.hpp"
#include "fishproj/camera/double_sphere.hpp"
#include "fishproj/camera/equidistant.hpp"
#include "fishproj/camera/extended_unified.hpp"
#include "fishproj/camera/field_of_view.hpp"
#include "fishproj/camera/kannala_brandt4.hpp"
#include "fishproj/camera/omnidirectional.hpp"
#include "fishproj/camera/pinhole.hpp"
#include "fishproj/camera/pinhole_radtan.hpp"
#include "fishproj/camera/unified.hpp"

namespace fishproj {

/// What calibrate() needs to know about a model beyond its camera contract. Specialised for the
/// models calibrate() supports; the primary template is left undefined.
///  - names(): the parameters' names in storage order;
///  - start(f, cx, cy): the starting camera of the focal-length search;
///  - bounds(): {index, lower, upper} of the parameters beyond fx, fy, cx, cy that have a
///    bounded range: the model's params_valid() range (its own bounds, such as
///    KannalaBrandt4::max_coefficient()), an open end moved 1e-6 inside. The one table of
///    these ranges: model conversion (convert.hpp) takes it too;
///  - kProfileIndex, profile(), move_to(k, value), preference(k): a parameter along which the
///    cost can have several minima, the values calibrate() starts from, how to move a camera
///    there while keeping its focal length at the image centre, and which of two equally good
///    minima to report (the smaller preference; kProfileIndex = -1: none of this).
template <template <class> class ModelT>
struct CalibrationModelTraits;

namespace detail::calib {
/// The traits of a model whose cost has no known second minimum.
struct NoProfile {
  static constexpr int kProfileIndex = -1;
  static std::vector<double> profile() { return {}; }
  template <class Params>
  static void move_to(Params&, double) {}
  template <class Params>
  static double preference(const Params&) {
    return 0;
  }
};
}  // namespace detail::calib

template <>
struct CalibrationModelTraits<Pinhole> : detail::calib::NoProfile {
  static std::vector<const char*> names() { return {"fx", "fy", "cx", "cy"}; }
  static Eigen::Vector4d start(double f, double cx, double cy) { return {f, f, cx, cy}; }
  static std::vector<std::array<double, 3>> bounds() { return {}; }
};

template <>
struct CalibrationModelTraits<Equidistant> : CalibrationModelTraits<Pinhole> {};

template <>
struct CalibrationModelTraits<KannalaBrandt4> : detail::calib::NoProfile {
  static std::vector<const char*> names() {
    return {"fx", "fy", "cx", "cy", "k1", "k2", "k3", "k4"};
  }
  /// k = 0: the equidistant model.
  static Eigen::Matrix<double, 8, 1> start(double f, double cx, double cy) {
    return (Eigen::Matrix<double, 8, 1>() << f, f, cx, cy, 0, 0, 0, 0).finished();
  }
  static std::vector<std::array<double, 3>> bounds() {
    const double k = KannalaBrandt4<double>::max_coefficient();
    return {{4, -k, k}, {5, -k, k}, {6, -k, k}, {7, -k, k}};
  }
};

template <>
struct CalibrationModelTraits<DoubleSphere> {
  static std::vector<const char*> names() { return {"fx", "fy", "cx", "cy", "xi", "alpha"}; }
  /// xi = 0, alpha = 0.5: the stereographic projection r = 2 f tan(theta / 2), which is f theta
  /// near the centre and reaches every ray up to 180 degrees off the axis.
  static Eigen::Matrix<double, 6, 1> start(double f, double cx, double cy) {
    return (Eigen::Matrix<double, 6, 1>() << f, f, cx, cy, 0.0, 0.5).finished();
  }
  static std::vector<std::array<double, 3>> bounds() { return {{4, -1, 1}, {5, 0, 1}}; }
  /// Along xi, with the other parameters fitted, the cost is a long, flat valley (f grows with
  /// 1 + xi, alpha follows). At xi = 0 the Jacobian is rank deficient — to first order a change
  /// of xi is a change of f and alpha — so xi = 0 is a stationary point of the valley for any
  /// data, a solve started there may not leave it, and the valley often holds one minimum on
  /// each side (for a 195 degree lens with xi = -0.17, a second one near xi = +0.26 that fits
  /// almost as well). calibrate() therefore starts once on each side, at xi = -0.2 and +0.2
  /// (first fitting the rest with xi held), and keeps the lower cost — or, when the two fit
  /// equally well (CalibrationOptions::tie_delta_chi2), the smaller xi: the side on which
  /// published fisheye calibrations lie (basalt's and Kalibr's DS lenses up to 200 degrees
  /// have xi < 0 and alpha > 0.5), so that equal data give the parameters users compare with.
  static constexpr int kProfileIndex = 4;
  static std::vector<double> profile() { return {-0.2, 0.2}; }
  /// xi = value, f scaled by (1 + value) / (1 + xi): near the centre the DS focal length is
  /// f / (1 + xi).
  template <class Params>
  static void move_to(Params& k, double value) {
    const double scale = (1 + value) / (1 + k[4]);
    k[0] *= scale;
    k[1] *= scale;
    k[4] = value;
  }
  template <class Params>
  static double preference(const Params& k) {
    return k[4];
  }
};

// The models below start at a projection that is f theta near the centre, as the others, and
// that reaches rays beyond 90 degrees where the model can: their focal-length search is then
// the same. Their costs have no known second minimum (no profile).

template <>
struct CalibrationModelTraits<UnifiedCamera> : detail::calib::NoProfile {
  static std::vector<const char*> names() { return {"fx", "fy", "cx", "cy", "alpha"}; }
  /// alpha = 0.5: the stereographic projection r = 2 f tan(theta / 2) (as DS's start).
  static Eigen::Matrix<double, 5, 1> start(double f, double cx, double cy) {
    return (Eigen::Matrix<double, 5, 1>() << f, f, cx, cy, 0.5).finished();
  }
  static std::vector<std::array<double, 3>> bounds() { return {{4, 0, 1}}; }
};

template <>
struct CalibrationModelTraits<ExtendedUnifiedCamera> : detail::calib::NoProfile {
  static std::vector<const char*> names() { return {"fx", "fy", "cx", "cy", "alpha", "beta"}; }
  /// alpha = 0.5, beta = 1: the stereographic projection.
  static Eigen::Matrix<double, 6, 1> start(double f, double cx, double cy) {
    return (Eigen::Matrix<double, 6, 1>() << f, f, cx, cy, 0.5, 1.0).finished();
  }
  static std::vector<std::array<double, 3>> bounds() {
    return {
        {4, 0, 1},
        {5, ExtendedUnifiedCamera<double>::min_beta(), ExtendedUnifiedCamera<double>::max_beta()}};
  }
};

template <>
struct CalibrationModelTraits<FieldOfView> : detail::calib::NoProfile {
  static std::vector<const char*> names() { return {"fx", "fy", "cx", "cy", "w"}; }
  /// w = 1 (near the lenses' values), fx = f w / (2 tan(w / 2)): r = f theta near the centre.
  static Eigen::Matrix<double, 5, 1> start(double f, double cx, double cy) {
    const double w = 1.0, fw = f * w / (2 * std::tan(w / 2));
    return (Eigen::Matrix<double, 5, 1>() << fw, fw, cx, cy, w).finished();
  }
  /// w < pi, open: up to pi - 1e-6.
  static std::vector<std::array<double, 3>> bounds() {
    return {{4, FieldOfView<double>::min_w(), M_PI - 1e-6}};
  }
};

template <>
struct CalibrationModelTraits<PinholeRadTan> : detail::calib::NoProfile {
  static std::vector<const char*> names() {
    return {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  }
  /// No distortion: the pinhole (corners 90 degrees or more off the axis cannot be used).
  static Eigen::Matrix<double, 9, 1> start(double f, double cx, double cy) {
    return (Eigen::Matrix<double, 9, 1>() << f, f, cx, cy, 0, 0, 0, 0, 0).finished();
  }
  static std::vector<std::array<double, 3>> bounds() {
    const double k = PinholeRadTan<double>::max_coefficient();
    return {{4, -k, k}, {5, -k, k}, {6, -k, k}, {7, -k, k}, {8, -k, k}};
  }
};

template <>
struct CalibrationModelTraits<Omnidirectional> : detail::calib::NoProfile {
  static std::vector<const char*> names() {
    return {"fx", "fy", "cx", "cy", "xi", "k1", "k2", "p1", "p2"};
  }
  /// xi = 1 without distortion, fx = 2 f: the stereographic projection, f theta near the centre.
  static Eigen::Matrix<double, 9, 1> start(double f, double cx, double cy) {
    return (Eigen::Matrix<double, 9, 1>() << 2 * f, 2 * f, cx, cy, 1, 0, 0, 0, 0).finished();
  }
  static std::vector<std::array<double, 3>> bounds() {
    const double k = Omnidirectional<double>::max_coefficient();
    return {
        {4, 0, Omnidirectional<double>::max_xi()}, {5, -k, k}, {6, -k, k}, {7, -k, k}, {8, -k, k}};
  }
};

namespace detail::calib {

/// Pose [qx qy qz qw tx ty tz] of a board in the z = 0 plane from its points' (x, y) and the
/// unit rays towards them. False when the homography is degenerate.
inline bool pose_from_rays(const std::vector<Eigen::Vector3d>& board,
                           const std::vector<Eigen::Vector3d>& rays, double* pose) {
  const std::size_t n = board.size();
  // Hartley normalisation of the board coordinates: centroid at 0, mean distance sqrt(2).
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const auto& b : board) centroid += b.head<2>();
  centroid /= double(n);
  double spread = 0;
  for (const auto& b : board) spread += (b.head<2>() - centroid).norm();
  const double scale = std::sqrt(2.0) * double(n) / spread;
  Eigen::Matrix3d N;
  N << scale, 0, -scale * centroid.x(), 0, scale, -scale * centroid.y(), 0, 0, 1;

  // d x (H b) = A vec(H) with A = b^T kron [d]x: three rows per point (rank two). The normal
  // equations sum A^T A = (b b^T) kron ([d]x^T [d]x) = (b b^T) kron (I - d d^T) for a unit d;
  // vec(H) is their singular vector of the smallest singular value.
  Eigen::Matrix<double, 9, 9> ata = Eigen::Matrix<double, 9, 9>::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d b = N * Eigen::Vector3d(board[i].x(), board[i].y(), 1.0);
    const Eigen::Vector3d& d = rays[i];
    const Eigen::Matrix3d p = Eigen::Matrix3d::Identity() - d * d.transpose();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c <= r; ++c) ata.block<3, 3>(3 * r, 3 * c) += (b[r] * b[c]) * p;
  }
  // The loop filled the lower triangle. (JacobiSVD rather than SelfAdjointEigenSolver: the
  // latter's tridiagonalisation trips GCC 12's -Wmaybe-uninitialized inside Eigen at -O3
  // -march=native with AVX-512.)
  const Eigen::Matrix<double, 9, 9> full = ata.selfadjointView<Eigen::Lower>();
  const Eigen::JacobiSVD<Eigen::Matrix<double, 9, 9>> normal_svd(full, Eigen::ComputeFullV);
  const Eigen::Matrix<double, 9, 1> h = normal_svd.matrixV().col(8);
  Eigen::Matrix3d H = Eigen::Map<const Eigen::Matrix3d>(h.data()) * N;
  // The rays point towards the board: H b has a positive component along each ray.
  double side = 0;
  for (std::size_t i = 0; i < n; ++i)
    side += rays[i].dot(H * Eigen::Vector3d(board[i].x(), board[i].y(), 1.0));
  if (side < 0) H = -H;
  const double norms = H.col(0).norm() * H.col(1).norm();
  if (!(norms > 0) || !std::isfinite(norms)) return false;
  H /= std::sqrt(norms);
  Eigen::Matrix3d M;
  M << H.col(0), H.col(1), H.col(0).cross(H.col(1));
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0) {
    Eigen::Matrix3d U = svd.matrixU();
    U.col(2) *= -1;
    R = U * svd.matrixV().transpose();
  }
  const Eigen::Quaterniond q(R);
  pose[0] = q.x(), pose[1] = q.y(), pose[2] = q.z(), pose[3] = q.w();
  pose[4] = H(0, 2), pose[5] = H(1, 2), pose[6] = H(2, 2);
  return std::isfinite(H(0, 2) + H(1, 2) + H(2, 2));
}

/// Truncated squared reprojection error of one view for a camera and pose; `cap2` for every
/// point that does not project.
template <class Model>
double view_score(const Model& camera, const double* pose,
                  const std::vector<Eigen::Vector3d>& board,
                  const std::vector<Eigen::Vector2d>& corners, double cap2) {
  double score = 0;
  for (std::size_t i = 0; i < board.size(); ++i) {
    Eigen::Vector2d uv;
    const bool ok = camera.project(transform_point(pose, board[i]), uv);
    score += ok ? std::min((uv - corners[i]).squaredNorm(), cap2) : cap2;
  }
  return score;
}

/// Poses of every view for a camera: from the rays through the corners. False when a corner
/// does not unproject or a homography is degenerate.
template <class Model>
bool poses_for_camera(const Model& camera, const std::vector<std::vector<Eigen::Vector3d>>& board,
                      const std::vector<std::vector<Eigen::Vector2d>>& corners,
                      std::vector<std::array<double, kPoseSize>>& poses) {
  poses.resize(board.size());
  std::vector<Eigen::Vector3d> rays;
  for (std::size_t v = 0; v < board.size(); ++v) {
    rays.resize(corners[v].size());
    for (std::size_t i = 0; i < corners[v].size(); ++i)
      if (!camera.unproject(corners[v][i], rays[i])) return false;
    if (!pose_from_rays(board[v], rays, poses[v].data())) return false;
  }
  return true;
}

/// Every step-th point of each view, at most `max_points` per view.
template <class P>
std::vector<std::vector<P>> subsample(const std::vector<std::vector<P>>& points,
                                      std::size_t max_points) {
  std::vector<std::vector<P>> out(points.size());
  for (std::size_t v = 0; v < points.size(); ++v) {
    const std::size_t step = (points[v].size() + max_points - 1) / max_points;
    for (std::size_t i = 0; i < points[v].size(); i += step) out[v].push_back(points[v][i]);
  }
  return out;
}

/// The best starting camera over a log-spaced grid of focal lengths, and its poses. The grid
/// spans half fields of view from 3 to 150 degrees across the half image diagonal at 20 %
/// steps, then 4 % steps around the best (the solve corrects the rest); each focal length is
/// scored on at most 16 points of each view. Returns the score (+inf when no focal length gave
/// poses for every view).
template <template <class> class ModelT>
double search_focal(int width, int height, const std::vector<std::vector<Eigen::Vector3d>>& board,
                    const std::vector<std::vector<Eigen::Vector2d>>& corners,
                    typename ModelT<double>::Params& best_params,
                    std::vector<std::array<double, kPoseSize>>& best_poses) {
  using Model = ModelT<double>;
  const double cx = 0.5 * (width - 1), cy = 0.5 * (height - 1);
  const double half_diagonal = 0.5 * std::hypot(width, height);
  const double cap2 = std::pow(0.05 * half_diagonal, 2);
  const double f_min = half_diagonal / (150.0 * M_PI / 180.0);
  const double f_max = half_diagonal / (3.0 * M_PI / 180.0);
  const auto few_board = subsample(board, 16);
  const auto few_corners = subsample(corners, 16);
  double best = std::numeric_limits<double>::infinity();
  double best_f = 0;
  std::vector<std::array<double, kPoseSize>> poses;
  auto try_focal = [&](double f) {
    const Model camera(CalibrationModelTraits<ModelT>::start(f, cx, cy));
    if (!poses_for_camera(camera, few_board, few_corners, poses)) return;
    double score = 0;
    for (std::size_t v = 0; v < board.size(); ++v)
      score += view_score(camera, poses[v].data(), few_board[v], few_corners[v], cap2);
    if (score < best) {
      best = score;
      best_f = f;
      best_params = camera.params();
    }
  };
  // Coarse to fine: 20 % steps, then 4 % steps around the best.
  for (double f = f_min; f <= f_max; f *= 1.2) try_focal(f);
  if (!std::isfinite(best)) return best;
  const double centre = best_f;
  for (double f = centre / 1.2; f <= centre * 1.2; f *= 1.04) try_focal(f);
  if (!poses_for_camera(Model(best_params), board, corners, best_poses))
    best = std::numeric_limits<double>::infinity();
  return best;
}

}  // namespace detail::calib
}  // namespace fishproj
