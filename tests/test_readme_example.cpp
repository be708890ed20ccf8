// fishproj — wide-angle camera geometry. BSD-3-Clause.
// The usage example of the README, compiled and run as a test.
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <fishproj/fishproj.hpp>

// A Ceres residual: the models are templates, so they run on ceres::Jet too.
struct Reprojection {
  template <class T>
  bool operator()(const T* k, T* residual) const {
    const fishproj::DoubleSphere<T> cam{Eigen::Matrix<T, 6, 1>(k)};
    Eigen::Matrix<T, 2, 1> uv;
    if (!cam.project(point.cast<T>(), uv)) return false;
    residual[0] = uv[0] - T(pixel[0]);
    residual[1] = uv[1] - T(pixel[1]);
    return true;
  }
  Eigen::Vector3d point;
  Eigen::Vector2d pixel;
};

TEST(Readme, ProjectUnprojectJacobiansAndCeres) {
  Eigen::Matrix<double, 6, 1> k;  // fx fy cx cy xi alpha
  k << 593.55, 593.51, 959.5, 599.5, -0.172, 0.593;
  const fishproj::DoubleSphere<double> cam(k);

  const Eigen::Vector3d p(2.0, -0.5, 0.3);  // 82 degrees off the optical axis
  Eigen::Vector2d uv;
  Eigen::Vector3d ray;
  Eigen::Matrix<double, 2, 3> d_uv_d_point;  // Jacobians: optional pointers
  Eigen::Matrix<double, 2, 6> d_uv_d_params;
  ASSERT_TRUE(cam.project(p, uv, &d_uv_d_point, &d_uv_d_params));  // false: not projectable
  ASSERT_TRUE(cam.unproject(uv, ray));                             // unit ray through uv
  EXPECT_LT((ray - p.normalized()).norm(), 1e-12);

  const ceres::AutoDiffCostFunction<Reprojection, 2, 6> cost(new Reprojection{p, uv});
  double residual[2], d_r_d_k[12], *jacobians[] = {d_r_d_k};
  const double* params[] = {k.data()};
  ASSERT_TRUE(cost.Evaluate(params, residual, jacobians));  // autodiff = closed form
  EXPECT_LT(
      (Eigen::Map<Eigen::Matrix<double, 2, 6, Eigen::RowMajor>>(d_r_d_k) - d_uv_d_params).norm(),
      1e-9);
}
