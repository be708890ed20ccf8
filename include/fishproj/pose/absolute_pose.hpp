// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The absolute 3D pose of a person from a crop network's output: MeTRAbs's strong-perspective
/// reconstruction, generalised to crop cameras of any model.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()
#include <cmath>
#include <limits>
#include <string_view>
#include <variant>

#include "fishproj/camera/common.hpp"
#include "fishproj/geometry/look_at.hpp"
#include "fishproj/warp/crop_camera.hpp"

namespace fishproj {

/// How the translation of the person is solved for.
enum class PoseFormulation {
  /// \f$\mathbf{d}_j \times (\mathbf{P}_j + \mathbf{t}) = 0\f$: correct for every model and for
  /// rays at any angle from the crop axis, including beyond 90°. The default.
  kRay,
  /// MeTRAbs's pinhole form in \f$x_j = d_x / d_z\f$, \f$y_j = d_y / d_z\f$. Only defined when
  /// every used ray has \f$d_z > 0\f$; refused with PoseStatus::kRayBehindCrop otherwise.
  kPinhole,
  /// MeTRAbs's weak-perspective estimate (depth from the ratio of 3D and 2D spreads), the
  /// classic initial estimate; same \f$d_z > 0\f$ requirement as kPinhole.
  kWeakPerspective,
};

/// The outcome of solve_absolute_pose(). Everything but kOk leaves the pose NaN.
enum class PoseStatus {
  kOk,
  kInvalidArgument,  ///< sizes differ, a negative weight, bad options, camera or rotation
  kNonFinite,        ///< NaN / inf in a weight, a 3D offset or a weighted 2D point
  kTooFewJoints,     ///< fewer than 2 joints with a positive weight and an unprojectable 2D point
  kRayBehindCrop,    ///< kPinhole / kWeakPerspective with a used ray of d_z <= 0
  kDegenerate,       ///< the rays do not constrain the translation (nearly one ray)
};

/// A sentence describing the status.
constexpr std::string_view to_string(PoseStatus status) {
  switch (status) {
    case PoseStatus::kOk:
      return "ok";
    case PoseStatus::kInvalidArgument:
      return "invalid argument: sizes differ, a weight is negative, an option is out of range, "
             "or the crop camera's parameters or rotation are invalid";
    case PoseStatus::kNonFinite:
      return "non-finite input: a weight, a 3D offset or a weighted 2D point is NaN or infinite";
    case PoseStatus::kTooFewJoints:
      return "fewer than 2 joints have a positive weight and a 2D point the crop model can "
             "unproject";
    case PoseStatus::kRayBehindCrop:
      return "a used ray is 90 degrees or more off the crop axis (d_z <= 0), where the pinhole "
             "and weak-perspective formulations are undefined; use the ray formulation";
    case PoseStatus::kDegenerate:
      return "degenerate: the rays do not constrain the depth (all joints nearly on one ray)";
  }
  return "?";
}

/// Options of solve_absolute_pose(). The defaults are MeTRAbs's, except for the ridge (0).
struct PoseOptions {
  PoseFormulation formulation = PoseFormulation::kRay;
  /// A 2D point is "in the crop" when it lies in the central (1 - 2 border) share of the crop
  /// in both axes, symmetric about the crop centre ((W - 1) / 2, (H - 1) / 2): for 256 px and
  /// the default 24 / 256, [23.5, 231.5] (MeTRAbs's [24, 232] in its pixel convention).
  double in_crop_border = 24.0 / 256.0;
  /// Weight factor of joints whose 2D point is not in the crop (MeTRAbs: 1e-4).
  double out_of_crop_weight = 1e-4;
  /// Ridge (Marquardt-scaled): ridge * diag(M) is added to the 3x3 normal matrix M, which
  /// shrinks t towards the camera centre by a relative amount of about `ridge` in each axis,
  /// whatever the distance and spread of the person. MeTRAbs adds 1e-2 to its RMS-normalised
  /// system (about 1e-2 / n in these terms) so that a batched solve stays finite. Here a
  /// degenerate system is detected and reported (kDegenerate) instead, so the default is 0 and
  /// exact input gives the exact pose; set it for parity with MeTRAbs or to damp noisy depth.
  double ridge = 0.0;
  /// For in-crop joints the output is fusion_3d_weight * (P_j + t) + (1 - fusion_3d_weight) *
  /// (the point of ray j matched to it); MeTRAbs: 0.5. 1 turns the fusion off.
  double fusion_3d_weight = 0.5;
};

/// The absolute pose and per-joint diagnostics, N joints (Eigen::Dynamic or fixed).
template <class T, int N = Eigen::Dynamic>
struct PoseResult {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  PoseStatus status = PoseStatus::kInvalidArgument;
  /// Absolute joints in the INPUT camera frame, in the unit of the offsets (mm). NaN unless ok().
  Eigen::Matrix<T, 3, N> joints;
  Vec3 translation;      ///< t: where the offsets' reference point lies, in the crop frame
  Vec3 translation_cam;  ///< the same in the input camera frame, R_crop_cam^T t
  /// Distance of P_j + t from ray j (before the fusion), in the unit of the offsets, for every
  /// joint with a ray (weighted or not: a large value flags an outlier); NaN where !has_ray(j).
  Eigen::Matrix<T, 1, N> residuals;
  Eigen::Array<bool, 1, N> has_ray;  ///< the 2D point is finite and the crop model unprojects it
  Eigen::Array<bool, 1, N> in_crop;  ///< the 2D point lies in the crop (PoseOptions)
  Eigen::Array<bool, 1, N> used;     ///< has a ray and a positive effective weight
  int num_used = 0;

  bool ok() const { return status == PoseStatus::kOk; }
};

/// \brief Absolute 3D pose from per-joint crop pixels and metric 3D offsets (strong perspective).
///
/// Inputs per joint j (columns): \f$\mathbf{q}_j\f$ = `uv_crop` (crop pixels, pixel centres at
/// integers), \f$\mathbf{P}_j\f$ = `offsets` (metric 3D in the crop camera's orientation,
/// relative to any reference point) and a weight \f$w_j \ge 0\f$ (0: the joint is ignored and
/// its 2D point may be NaN). With the unit ray \f$\mathbf{d}_j\f$ of \f$\mathbf{q}_j\f$ from the
/// crop model and the effective weight \f$\omega_j = w_j\f$ (in the crop) or
/// \f$w_j \cdot\f$ out_of_crop_weight (outside), the translation solves the weighted linear
/// least squares
/// \f[ \text{ray:}\quad \min_{\mathbf{t}} \sum_j \omega_j
///     \lVert \mathbf{d}_j \times (\mathbf{P}_j + \mathbf{t}) \rVert^2 \;\Rightarrow\;
///     (M + r\,\mathrm{diag}\,M)\,\mathbf{t} = -\sum_j \omega_j
///     [\mathbf{d}_j]_\times^\top [\mathbf{d}_j]_\times \mathbf{P}_j, \quad
///     M = \sum_j \omega_j [\mathbf{d}_j]_\times^\top [\mathbf{d}_j]_\times, \f]
/// with \f$[\mathbf{d}]_\times^\top [\mathbf{d}]_\times = \lVert\mathbf{d}\rVert^2 I -
/// \mathbf{d}\mathbf{d}^\top\f$ and r the ridge (residuals: point-to-ray distances), or in
/// MeTRAbs's pinhole form with \f$x_j = d_x/d_z\f$, \f$y_j = d_y/d_z\f$:
/// \f[ t_x - x_j t_z = x_j Z_j - X_j, \qquad t_y - y_j t_z = y_j Z_j - Y_j, \f]
/// or, for kWeakPerspective, \f$t_z + \bar Z = \sigma_{3D} / \sigma_{2D}\f$ (RMS spreads of
/// \f$(X, Y)\f$ and \f$(x, y)\f$ about their weighted means) and
/// \f$(t_x, t_y) = (\bar x, \bar y)(t_z + \bar Z) - (\bar X, \bar Y)\f$.
///
/// Output joint j is \f$\mathbf{X}_j = \mathbf{P}_j + \mathbf{t}\f$, for used in-crop joints
/// fused with its ray point: \f$\mathbf{d}_j (\mathbf{d}_j \cdot \mathbf{X}_j) /
/// \lVert\mathbf{d}_j\rVert^2\f$ (the closest point, ray form) or the point of the ray at depth
/// \f$X_{j,z}\f$ (MeTRAbs's back-projection, the other two forms); then rotated into the input
/// camera, \f$R_{crop,cam}^\top \mathbf{X}_j\f$.
///
/// The system is degenerate (kDegenerate) when the estimated ratio of the smallest to the largest
/// eigenvalue of the normal matrix, det / (e2 tr) with e2 the sum of its principal 2x2 minors
/// (within a factor 9 of the true ratio), is below sqrt(epsilon of T).
///
/// \tparam Camera any fishproj model (or AnyCamera); `T` its scalar (float, double, ceres::Jet).
template <class Camera, class D1, class D2, class D3>
PoseResult<typename Camera::Scalar, D1::ColsAtCompileTime> solve_absolute_pose(
    const Camera& crop_model, const Eigen::Matrix<typename Camera::Scalar, 3, 3>& R_crop_cam,
    const Eigen::Vector2i& crop_size, const Eigen::MatrixBase<D1>& uv_crop,
    const Eigen::MatrixBase<D2>& offsets, const Eigen::MatrixBase<D3>& weights,
    const PoseOptions& options = {});

/// The same for a crop camera from make_crop_camera() (its model is dispatched once).
template <class T, class D1, class D2, class D3>
PoseResult<T, D1::ColsAtCompileTime> solve_absolute_pose(const CropCamera<T>& crop,
                                                         const Eigen::MatrixBase<D1>& uv_crop,
                                                         const Eigen::MatrixBase<D2>& offsets,
                                                         const Eigen::MatrixBase<D3>& weights,
                                                         const PoseOptions& options = {}) {
  return std::visit(
      [&](const auto& model) {
        return solve_absolute_pose(model, crop.R_crop_cam, Eigen::Vector2i(crop.width, crop.height),
                                   uv_crop, offsets, weights, options);
      },
      crop.camera.variant());
}

/// The same with every weight 1.
template <class T, class D1, class D2>
PoseResult<T, D1::ColsAtCompileTime> solve_absolute_pose(const CropCamera<T>& crop,
                                                         const Eigen::MatrixBase<D1>& uv_crop,
                                                         const Eigen::MatrixBase<D2>& offsets,
                                                         const PoseOptions& options = {}) {
  return solve_absolute_pose(crop, uv_crop, offsets,
                             Eigen::Matrix<T, 1, D1::ColsAtCompileTime>::Ones(1, uv_crop.cols()),
                             options);
}

// ---------------------------------------------------------------------------------------------

namespace detail {

/// The adjugate of a symmetric 3x3 matrix (so that M * adj = det * I).
template <class T>
Eigen::Matrix<T, 3, 3> adjugate_sym3(const Eigen::Matrix<T, 3, 3>& m) {
  Eigen::Matrix<T, 3, 3> a;
  a(0, 0) = m(1, 1) * m(2, 2) - m(1, 2) * m(1, 2);
  a(1, 1) = m(0, 0) * m(2, 2) - m(0, 2) * m(0, 2);
  a(2, 2) = m(0, 0) * m(1, 1) - m(0, 1) * m(0, 1);
  a(0, 1) = a(1, 0) = m(0, 2) * m(1, 2) - m(0, 1) * m(2, 2);
  a(0, 2) = a(2, 0) = m(0, 1) * m(1, 2) - m(0, 2) * m(1, 1);
  a(1, 2) = a(2, 1) = m(0, 1) * m(0, 2) - m(0, 0) * m(1, 2);
  return a;
}

inline bool pose_options_valid(const PoseOptions& o) {
  const auto in01 = [](double x) { return x >= 0.0 && x <= 1.0; };
  return o.in_crop_border >= 0.0 && o.in_crop_border < 0.5 && in01(o.out_of_crop_weight) &&
         o.ridge >= 0.0 && std::isfinite(o.ridge) && in01(o.fusion_3d_weight);
}

}  // namespace detail

template <class Camera, class D1, class D2, class D3>
PoseResult<typename Camera::Scalar, D1::ColsAtCompileTime> solve_absolute_pose(
    const Camera& crop_model, const Eigen::Matrix<typename Camera::Scalar, 3, 3>& R_crop_cam,
    const Eigen::Vector2i& crop_size, const Eigen::MatrixBase<D1>& uv_crop,
    const Eigen::MatrixBase<D2>& offsets, const Eigen::MatrixBase<D3>& weights,
    const PoseOptions& options) {
  using T = typename Camera::Scalar;
  using std::sqrt;
  constexpr int N = D1::ColsAtCompileTime;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using Mat3 = Eigen::Matrix<T, 3, 3>;
  static_assert(D1::RowsAtCompileTime == 2, "uv_crop is 2 x N (one column per joint)");
  static_assert(D2::RowsAtCompileTime == 3, "offsets is 3 x N (one column per joint)");
  static_assert(
      N == Eigen::Dynamic || D2::ColsAtCompileTime == Eigen::Dynamic || D2::ColsAtCompileTime == N,
      "uv_crop and offsets have different numbers of joints");
  static_assert(D3::RowsAtCompileTime == 1 || D3::ColsAtCompileTime == 1 ||
                    D3::RowsAtCompileTime == Eigen::Dynamic,
                "weights is a vector");

  const Eigen::Index n = uv_crop.cols();
  PoseResult<T, N> res;
  const T nan = T(std::numeric_limits<double>::quiet_NaN());
  res.joints.setConstant(3, n, nan);
  res.translation.setConstant(nan);
  res.translation_cam.setConstant(nan);
  res.residuals.setConstant(1, n, nan);
  res.has_ray.setConstant(1, n, false);
  res.in_crop.setConstant(1, n, false);
  res.used.setConstant(1, n, false);
  if (offsets.cols() != n || weights.size() != n || !detail::pose_options_valid(options) ||
      crop_size.minCoeff() <= 0 || !crop_model.params_valid() || !is_rotation(R_crop_cam)) {
    return res;
  }

  // Per joint: effective weight, ray, flags.
  Eigen::Matrix<T, 3, N> rays(3, n);
  Eigen::Matrix<T, 1, N> omega(1, n);
  const double b = options.in_crop_border;
  const T lo_u = T(0.5 * (crop_size.x() - 1) - (0.5 - b) * crop_size.x());
  const T hi_u = T(0.5 * (crop_size.x() - 1) + (0.5 - b) * crop_size.x());
  const T lo_v = T(0.5 * (crop_size.y() - 1) - (0.5 - b) * crop_size.y());
  const T hi_v = T(0.5 * (crop_size.y() - 1) + (0.5 - b) * crop_size.y());
  bool behind = false;
  T omega_sum = T(0);
  for (Eigen::Index j = 0; j < n; ++j) {
    const T w = T(weights(j));
    if (!detail::is_finite(w) || !detail::all_finite(offsets.col(j))) {
      res.status = PoseStatus::kNonFinite;
      return res;
    }
    if (w < T(0)) return res;  // kInvalidArgument
    const Eigen::Matrix<T, 2, 1> q = uv_crop.col(j).template cast<T>();
    const bool finite_q = detail::all_finite(q);
    if (w > T(0) && !finite_q) {
      res.status = PoseStatus::kNonFinite;
      return res;
    }
    Vec3 d = Vec3::Zero();
    res.has_ray(j) = finite_q && crop_model.unproject(q, d);
    res.in_crop(j) = finite_q && q.x() >= lo_u && q.x() <= hi_u && q.y() >= lo_v && q.y() <= hi_v;
    rays.col(j) = d;
    omega(j) = res.in_crop(j) ? w : w * T(options.out_of_crop_weight);
    res.used(j) = res.has_ray(j) && omega(j) > T(0);
    if (!res.used(j)) continue;
    ++res.num_used;
    omega_sum += omega(j);
    if (options.formulation != PoseFormulation::kRay && !(d.z() > T(0))) behind = true;
  }
  if (res.num_used < 2) {
    res.status = PoseStatus::kTooFewJoints;
    return res;
  }
  if (behind) {
    res.status = PoseStatus::kRayBehindCrop;
    return res;
  }

  Vec3 t;
  if (options.formulation == PoseFormulation::kWeakPerspective) {
    Eigen::Matrix<T, 2, 1> mean2 = Eigen::Matrix<T, 2, 1>::Zero();
    Vec3 mean3 = Vec3::Zero();
    for (Eigen::Index j = 0; j < n; ++j) {
      if (!res.used(j)) continue;
      mean2 += omega(j) * rays.col(j).template head<2>() / rays(2, j);
      mean3 += omega(j) * offsets.col(j).template cast<T>();
    }
    mean2 /= omega_sum;
    mean3 /= omega_sum;
    T var2 = T(0), var3 = T(0);
    for (Eigen::Index j = 0; j < n; ++j) {
      if (!res.used(j)) continue;
      var2 += omega(j) * (rays.col(j).template head<2>() / rays(2, j) - mean2).squaredNorm();
      var3 += omega(j) *
              (offsets.col(j).template head<2>().template cast<T>() - mean3.template head<2>())
                  .squaredNorm();
    }
    const T depth = sqrt(var3 / var2);
    // A spread of the rays below sqrt(eps) carries no depth information at this precision.
    if (!(var2 > detail::epsilon<T>() * omega_sum) || !detail::is_finite(depth) ||
        !(depth > T(0))) {
      res.status = PoseStatus::kDegenerate;
      return res;
    }
    t << mean2.x() * depth - mean3.x(), mean2.y() * depth - mean3.y(), depth - mean3.z();
  } else {
    Mat3 M = Mat3::Zero();
    Vec3 r = Vec3::Zero();
    for (Eigen::Index j = 0; j < n; ++j) {
      if (!res.used(j)) continue;
      const Vec3 d = rays.col(j);
      const Vec3 P = offsets.col(j).template cast<T>();
      if (options.formulation == PoseFormulation::kRay) {
        const T dd = d.squaredNorm();
        M += omega(j) * (dd * Mat3::Identity() - d * d.transpose());
        r -= omega(j) * (dd * P - d * d.dot(P));
      } else {
        const T x = d.x() / d.z(), y = d.y() / d.z();
        const T b1 = x * P.z() - P.x(), b2 = y * P.z() - P.y();
        Mat3 a;
        a << T(1), T(0), -x,  //
            T(0), T(1), -y,   //
            -x, -y, x * x + y * y;
        M += omega(j) * a;
        r += omega(j) * Vec3(b1, b2, -x * b1 - y * b2);
      }
    }
    const Mat3 adj = detail::adjugate_sym3(M);
    const T det = M.row(0).dot(adj.col(0));
    if (!(det > sqrt(detail::epsilon<T>()) * adj.trace() * M.trace())) {
      res.status = PoseStatus::kDegenerate;
      return res;
    }
    Mat3 M_reg = M;
    M_reg.diagonal() *= T(1) + T(options.ridge);
    const Mat3 adj_reg = detail::adjugate_sym3(M_reg);
    t = adj_reg * r / M_reg.row(0).dot(adj_reg.col(0));
  }
  if (!detail::all_finite(t)) {
    res.status = PoseStatus::kDegenerate;
    return res;
  }

  const T f3 = T(options.fusion_3d_weight);
  for (Eigen::Index j = 0; j < n; ++j) {
    const Vec3 d = rays.col(j);
    Vec3 X = offsets.col(j).template cast<T>() + t;
    if (res.has_ray(j)) res.residuals(j) = d.cross(X).norm() / d.norm();
    if (res.used(j) && res.in_crop(j)) {
      const Vec3 on_ray = options.formulation == PoseFormulation::kRay
                              ? Vec3(d * (d.dot(X) / d.squaredNorm()))
                              : Vec3(d * (X.z() / d.z()));
      X = f3 * X + (T(1) - f3) * on_ray;
    }
    res.joints.col(j) = R_crop_cam.transpose() * X;
  }
  res.translation = t;
  res.translation_cam = R_crop_cam.transpose() * t;
  res.status = PoseStatus::kOk;
  return res;
}

}  // namespace fishproj
