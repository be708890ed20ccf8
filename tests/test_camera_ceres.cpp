// fishproj — wide-angle camera geometry. BSD-3-Clause.
// The camera models inside Ceres: fitting double-sphere intrinsics to noiseless synthetic
// projections, once with an AutoDiffCostFunction (the model on ceres::Jet) and once with an
// analytic SizedCostFunction that hands Ceres the closed-form Jacobian through its row-major
// raw arrays; both recover the true parameters. ceres::GradientChecker confirms the analytic
// cost function against Ceres's own numeric differentiation.
#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <fishproj/fishproj.hpp>
#include <memory>
#include <vector>

#include "camera_test_utils.hpp"
#include "lenses.hpp"

namespace fishproj::test {
namespace {

using Params6 = Eigen::Matrix<double, 6, 1>;

/// Reprojection residual of one point for AutoDiffCostFunction: the model on Jets.
struct DsReprojection {
  template <class T>
  bool operator()(const T* k, T* residual) const {
    const DoubleSphere<T> cam{Eigen::Matrix<T, 6, 1>(k)};
    Eigen::Matrix<T, 2, 1> uv;
    if (!cam.project(point.cast<T>(), uv)) return false;
    residual[0] = uv[0] - T(observed[0]);
    residual[1] = uv[1] - T(observed[1]);
    return true;
  }
  Eigen::Vector3d point;
  Eigen::Vector2d observed;
};

/// The same residual with the closed-form d uv / d params, written straight into Ceres's
/// row-major 2x6 block (or not asked for, when Ceres passes null).
class DsReprojectionAnalytic : public ceres::SizedCostFunction<2, 6> {
 public:
  DsReprojectionAnalytic(const Eigen::Vector3d& point, const Eigen::Vector2d& observed)
      : point_(point), observed_(observed) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const DoubleSphere<double> cam{Params6(parameters[0])};
    Eigen::Vector2d uv;
    bool ok;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 6, Eigen::RowMajor>> d_uv_d_params(jacobians[0]);
      ok = cam.project(point_, uv, nullptr, &d_uv_d_params);
    } else {
      ok = cam.project(point_, uv);
    }
    residuals[0] = uv[0] - observed_[0];
    residuals[1] = uv[1] - observed_[1];
    return ok;
  }

 private:
  Eigen::Vector3d point_;
  Eigen::Vector2d observed_;
};

/// Points over the lens's field of view (up to max_deg off the axis, 0.5 to 5 m away) and
/// their exact projections.
struct Observations {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> pixels;
};

Observations observe(const DoubleSphere<double>& cam, int n, double max_deg = 95) {
  Observations obs;
  Rng rng(30);
  while (int(obs.points.size()) < n) {
    const double theta = std::acos(uniform(rng, std::cos(max_deg * kDeg), 1.0));
    const double phi = uniform(rng, -kPi, kPi);
    const Eigen::Vector3d p = Eigen::Vector3d(std::sin(theta) * std::cos(phi),
                                              std::sin(theta) * std::sin(phi), std::cos(theta)) *
                              uniform(rng, 0.5, 5.0);
    Eigen::Vector2d uv;
    if (!cam.project(p, uv)) continue;
    obs.points.push_back(p);
    obs.pixels.push_back(uv);
  }
  return obs;
}

/// Fits the six intrinsics from a guess 10% off in focal length, 30 px off in principal point,
/// xi = 0 and alpha = 0.5, with xi and alpha held in their valid ranges.
template <class MakeCost>
Params6 fit(const Observations& obs, MakeCost&& make_cost, ceres::Solver::Summary* summary) {
  Params6 k;
  k << 0.9 * 593.55, 1.1 * 593.51, 959.5 + 30, 599.5 - 30, 0.0, 0.5;
  ceres::Problem problem;
  for (size_t i = 0; i < obs.points.size(); ++i) {
    problem.AddResidualBlock(make_cost(obs.points[i], obs.pixels[i]), nullptr, k.data());
  }
  problem.SetParameterLowerBound(k.data(), 4, -1.0);
  problem.SetParameterUpperBound(k.data(), 4, 1.0);
  problem.SetParameterLowerBound(k.data(), 5, 0.0);
  problem.SetParameterUpperBound(k.data(), 5, 1.0);
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 100;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-14;
  ceres::Solve(options, &problem, summary);
  return k;
}

/// Noiseless data: the fit lands on the truth up to the solver's tolerances. 1e-9 relative
/// (1e-6 px in the focal length) is far below any error a wrong Jacobian would leave, and far
/// above the 1e-14 parameter tolerance.
void expect_recovers(const Params6& truth, const Params6& k,
                     const ceres::Solver::Summary& summary) {
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.FullReport();
  EXPECT_LT(summary.final_cost, 1e-16) << summary.BriefReport();
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(k[i], truth[i], 1e-9 * std::max(1.0, std::abs(truth[i]))) << "parameter " << i;
  }
}

/// Fits from 300 exact projections over 95 degrees with the cost functions make_cost makes.
template <class MakeCost>
void expect_fit_recovers_the_lens(MakeCost&& make_cost) {
  const Params6 truth = examples::lens("mv_2p4mp_195").params();
  const Observations obs = observe(DoubleSphere<double>(truth), 300);
  ceres::Solver::Summary summary;
  const Params6 k = fit(obs, make_cost, &summary);
  expect_recovers(truth, k, summary);
}

TEST(CameraCeres, AutoDiffFitRecoversDoubleSphereIntrinsics) {
  expect_fit_recovers_the_lens([](const Eigen::Vector3d& p, const Eigen::Vector2d& uv) {
    return new ceres::AutoDiffCostFunction<DsReprojection, 2, 6>(new DsReprojection{p, uv});
  });
}

TEST(CameraCeres, AnalyticFitRecoversDoubleSphereIntrinsics) {
  expect_fit_recovers_the_lens([](const Eigen::Vector3d& p, const Eigen::Vector2d& uv) {
    return new DsReprojectionAnalytic(p, uv);
  });
}

/// Ceres's GradientChecker compares the analytic cost function's Jacobian with its own
/// numeric differentiation (relative precision 1e-6 leaves room for the differences'
/// truncation error), and the two cost functions give the same numbers. Points within 60
/// degrees: the checker's steps in alpha are large enough to shrink the DS domain past 95.
TEST(CameraCeres, AnalyticJacobianPassesCeresGradientCheckerAndMatchesAutoDiff) {
  const Params6 truth = examples::lens("tumvi_512_cam0").params();
  const Observations obs = observe(DoubleSphere<double>(truth), 50, 60);
  Params6 k = truth;
  k[4] += 0.05;  // away from the solution, so that residuals are not zero
  k[5] -= 0.05;
  const double* params[] = {k.data()};
  for (size_t i = 0; i < obs.points.size(); ++i) {
    const DsReprojectionAnalytic analytic(obs.points[i], obs.pixels[i]);
    const ceres::NumericDiffOptions numeric_options;
    const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
    ceres::GradientChecker checker(&analytic, no_manifolds, numeric_options);
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(params, 1e-6, &results)) << results.error_log;

    const ceres::AutoDiffCostFunction<DsReprojection, 2, 6> autodiff(
        new DsReprojection{obs.points[i], obs.pixels[i]});
    double r_a[2], r_b[2], j_a[12], j_b[12];
    double* jac_a[] = {j_a};
    double* jac_b[] = {j_b};
    ASSERT_TRUE(analytic.Evaluate(params, r_a, jac_a));
    ASSERT_TRUE(autodiff.Evaluate(params, r_b, jac_b));
    // Both evaluate the same closed-form values in double: within 1e-12 relative.
    const Eigen::Map<const Eigen::Matrix<double, 2, 6, Eigen::RowMajor>> a(j_a), b(j_b);
    EXPECT_LT((a - b).norm(), 1e-12 * b.norm());
    EXPECT_LT(std::hypot(r_a[0] - r_b[0], r_a[1] - r_b[1]), 1e-9);  // pixels
    // Ceres may pass no Jacobian at all.
    ASSERT_TRUE(analytic.Evaluate(params, r_a, nullptr));
    EXPECT_EQ(r_a[0], r_b[0]);
  }
}

/// A residual whose point leaves the model's domain reports failure to Ceres.
TEST(CameraCeres, InvalidProjectionFailsTheResidual) {
  const Params6 truth = examples::lens("mv_2p4mp_195").params();
  const DsReprojectionAnalytic behind(Eigen::Vector3d(0, 0, -1), Eigen::Vector2d(0, 0));
  const double* params[] = {truth.data()};
  double r[2], j[12];
  double* jac[] = {j};
  EXPECT_FALSE(behind.Evaluate(params, r, jac));
}

}  // namespace
}  // namespace fishproj::test
