// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The reprojection residual of target calibration, in two forms that compute the same
/// function: ReprojectionCost (a ceres::SizedCostFunction with the camera models' closed-form
/// Jacobians) and ReprojectionFunctor (for ceres::AutoDiffCostFunction).
///
/// Parameter blocks: the intrinsics (the model's storage order) and the pose T_cam_board as
/// seven numbers [qx qy qz qw tx ty tz] — a unit quaternion in Eigen's storage order (the
/// order ceres::EigenQuaternionManifold expects) followed by the translation:
/// p_cam = R(q) * p_board + t. Residual: project(p_cam) - observed corner, in pixels.
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/sized_cost_function.h>

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()

namespace fishproj::detail::calib {

inline constexpr int kPoseSize = 7;

/// R(q) p + t for the pose [qx qy qz qw tx ty tz], with the unit-quaternion formula
/// R(q) p = p + 2 w (v x p) + 2 v x (v x p), v = (qx, qy, qz). It is a polynomial in q, so the
/// closed-form and the automatic derivatives below are those of one and the same function.
template <class T>
Eigen::Matrix<T, 3, 1> transform_point(const T* pose, const Eigen::Matrix<T, 3, 1>& p) {
  const Eigen::Matrix<T, 3, 1> v(pose[0], pose[1], pose[2]);
  const T w = pose[3];
  const Eigen::Matrix<T, 3, 1> vxp = v.cross(p);
  return p + T(2) * w * vxp + T(2) * v.cross(vxp) +
         Eigen::Matrix<T, 3, 1>(pose[4], pose[5], pose[6]);
}

/// The 3x7 Jacobian of transform_point with respect to the seven pose numbers:
/// d/dv = -2 w [p]x + 2 (v p^T + (v . p) I - 2 p v^T), d/dw = 2 v x p, d/dt = I.
inline Eigen::Matrix<double, 3, kPoseSize> d_transform_d_pose(const double* pose,
                                                              const Eigen::Vector3d& p) {
  const Eigen::Vector3d v(pose[0], pose[1], pose[2]);
  const double w = pose[3];
  Eigen::Matrix3d p_cross;
  p_cross << 0, -p.z(), p.y(),  //
      p.z(), 0, -p.x(),         //
      -p.y(), p.x(), 0;
  Eigen::Matrix<double, 3, kPoseSize> j;
  j.leftCols<3>() =
      -2 * w * p_cross +
      2 * (v * p.transpose() + v.dot(p) * Eigen::Matrix3d::Identity() - 2 * p * v.transpose());
  j.col(3) = 2 * v.cross(p);
  j.rightCols<3>().setIdentity();
  return j;
}

/// Reprojection residual of one board point with the model's closed-form Jacobians.
/// Evaluate() returns false where the point is outside the model's valid domain (or the
/// parameters are out of range), so that Ceres rejects such a step.
template <template <class> class ModelT>
class ReprojectionCost final
    : public ceres::SizedCostFunction<2, ModelT<double>::kNumParams, kPoseSize> {
 public:
  using Model = ModelT<double>;
  static constexpr int kN = Model::kNumParams;

  ReprojectionCost(const Eigen::Vector3d& board_point, const Eigen::Vector2d& observed)
      : board_point_(board_point), observed_(observed) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Model camera{typename Model::Params(parameters[0])};
    const Eigen::Vector3d p_cam = transform_point(parameters[1], board_point_);
    Eigen::Map<Eigen::Vector2d> r(residuals);
    Eigen::Vector2d uv;
    bool ok;
    if (jacobians == nullptr) {
      ok = camera.project(p_cam, uv);
    } else {
      Eigen::Matrix<double, 2, 3> d_uv_d_point;
      if (jacobians[0] != nullptr) {
        Eigen::Map<Eigen::Matrix<double, 2, kN, Eigen::RowMajor>> d_r_d_params(jacobians[0]);
        ok = camera.project(p_cam, uv, &d_uv_d_point, &d_r_d_params);
      } else {
        ok = camera.project(p_cam, uv, &d_uv_d_point);
      }
      if (jacobians[1] != nullptr) {
        Eigen::Map<Eigen::Matrix<double, 2, kPoseSize, Eigen::RowMajor>> d_r_d_pose(jacobians[1]);
        d_r_d_pose = d_uv_d_point * d_transform_d_pose(parameters[1], board_point_);
      }
    }
    r = uv - observed_;
    return ok;
  }

 private:
  Eigen::Vector3d board_point_;
  Eigen::Vector2d observed_;
};

/// The same residual for ceres::AutoDiffCostFunction: the model instantiated with ceres::Jet.
template <template <class> class ModelT>
struct ReprojectionFunctor {
  static constexpr int kN = ModelT<double>::kNumParams;

  template <class T>
  bool operator()(const T* intrinsics, const T* pose, T* residuals) const {
    const ModelT<T> camera{typename ModelT<T>::Params(intrinsics)};
    const Eigen::Matrix<T, 3, 1> p_cam = transform_point(pose, board_point.cast<T>().eval());
    Eigen::Matrix<T, 2, 1> uv;
    const bool ok = camera.project(p_cam, uv);
    residuals[0] = uv(0) - T(observed(0));
    residuals[1] = uv(1) - T(observed(1));
    return ok;
  }

  /// A new autodiff cost function for one board point (owned by the caller / the problem).
  static ceres::CostFunction* create(const Eigen::Vector3d& board_point,
                                     const Eigen::Vector2d& observed) {
    return new ceres::AutoDiffCostFunction<ReprojectionFunctor, 2, kN, kPoseSize>(
        new ReprojectionFunctor{board_point, observed});
  }

  Eigen::Vector3d board_point;
  Eigen::Vector2d observed;
};

}  // namespace fishproj::detail::calib
