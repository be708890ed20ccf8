// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The Ceres problem of target calibration: one intrinsics block, one pose block per view, one
/// reprojection residual per corner. It can be solved repeatedly with different parameter
/// subsets held fixed (the profile search of calibrate() does that), and gives the residuals and
/// the covariance of the intrinsics at the solution.
#pragma once

#include <ceres/ceres.h>
#include <ceres/covariance.h>
#include <ceres/manifold.h>
#include <ceres/product_manifold.h>

#include <Eigen/Core>
#include <array>
#include <functional>
#include <optional>
#include <vector>

#include "fishproj/calib/detail/reprojection_cost.hpp"

namespace fishproj::detail::calib {

using Pose = std::array<double, kPoseSize>;

/// The values being solved for.
template <class Params>
struct BundleState {
  Params k;
  std::vector<Pose> poses;
};

template <template <class> class ModelT>
class BundleProblem {
 public:
  using Model = ModelT<double>;
  static constexpr int kN = Model::kNumParams;
  using Params = typename Model::Params;

  /// `loss` (may be nullptr) is shared by all residuals and owned by the problem. `bounds`:
  /// {index, lower, upper} of intrinsics.
  BundleProblem(const std::vector<std::vector<Eigen::Vector3d>>& board,
                const std::vector<std::vector<Eigen::Vector2d>>& corners, BundleState<Params> start,
                ceres::LossFunction* loss, bool autodiff,
                const std::vector<std::array<double, 3>>& bounds, int num_threads)
      : state_(std::move(start)), num_threads_(num_threads) {
    ceres::Manifold* se3 =
        new ceres::ProductManifold<ceres::EigenQuaternionManifold, ceres::EuclideanManifold<3>>();
    for (std::size_t v = 0; v < board.size(); ++v) {
      problem_.AddParameterBlock(state_.poses[v].data(), kPoseSize, se3);
      for (std::size_t i = 0; i < board[v].size(); ++i) {
        ceres::CostFunction* cost =
            autodiff ? ReprojectionFunctor<ModelT>::create(board[v][i], corners[v][i])
                     : new ReprojectionCost<ModelT>(board[v][i], corners[v][i]);
        problem_.AddResidualBlock(cost, loss, state_.k.data(), state_.poses[v].data());
      }
    }
    for (const auto& [index, lower, upper] : bounds) {
      problem_.SetParameterLowerBound(state_.k.data(), int(index), lower);
      problem_.SetParameterUpperBound(state_.k.data(), int(index), upper);
    }
  }

  const BundleState<Params>& state() const { return state_; }
  /// Overwrites the values in place (the problem holds pointers to them).
  void set_state(const BundleState<Params>& s) {
    state_.k = s.k;
    for (std::size_t v = 0; v < s.poses.size(); ++v) state_.poses[v] = s.poses[v];
  }
  Params& k() { return state_.k; }

  /// Levenberg-Marquardt with the intrinsics of `fixed` (sorted indices) held. `coarse`: loose
  /// tolerances and few iterations, for the profile search.
  ceres::Solver::Summary solve(const std::vector<int>& fixed, bool coarse,
                               ceres::IterationCallback* callback) {
    double* k = state_.k.data();
    if (int(fixed.size()) == kN) {
      problem_.SetParameterBlockConstant(k);
    } else {
      problem_.SetParameterBlockVariable(k);
      problem_.SetManifold(k, fixed.empty() ? nullptr : new ceres::SubsetManifold(kN, fixed));
    }
    ceres::Solver::Options o;
    o.linear_solver_type = ceres::DENSE_SCHUR;
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (auto& pose : state_.poses) ordering->AddElementToGroup(pose.data(), 0);
    ordering->AddElementToGroup(k, 1);
    o.linear_solver_ordering = ordering;
    o.max_num_iterations = coarse ? 15 : 200;
    o.function_tolerance = coarse ? 1e-6 : 1e-10;
    o.gradient_tolerance = coarse ? 1e-10 : 1e-14;
    o.parameter_tolerance = coarse ? 1e-8 : 1e-10;
    o.num_threads = num_threads_;
    o.logging_type = ceres::SILENT;
    if (callback != nullptr) o.callbacks.push_back(callback);
    ceres::Solver::Summary summary;
    ceres::Solve(o, &problem_, &summary);
    return summary;
  }

  /// Projected minus observed corner for every view and point, without the robust loss.
  std::vector<std::vector<Eigen::Vector2d>> residuals(
      const std::vector<std::vector<Eigen::Vector3d>>& board,
      const std::vector<std::vector<Eigen::Vector2d>>& corners) const {
    std::vector<std::vector<Eigen::Vector2d>> r(board.size());
    for (std::size_t v = 0; v < board.size(); ++v) {
      r[v].resize(board[v].size());
      const double* blocks[] = {state_.k.data(), state_.poses[v].data()};
      for (std::size_t i = 0; i < board[v].size(); ++i)
        ReprojectionCost<ModelT>(board[v][i], corners[v][i])
            .Evaluate(blocks, r[v][i].data(), nullptr);
    }
    return r;
  }

  /// The covariance of the intrinsics (ambient, kN x kN, zero rows and columns for fixed ones)
  /// for unit residual variance, as set up by the last solve(); empty when Ceres finds the
  /// Jacobian rank deficient.
  std::optional<Eigen::MatrixXd> covariance(const std::vector<int>& fixed) {
    Eigen::Matrix<double, kN, kN, Eigen::RowMajor> c = Eigen::Matrix<double, kN, kN>::Zero();
    if (int(fixed.size()) < kN) {
      ceres::Covariance::Options co;
      co.num_threads = num_threads_;
      ceres::Covariance cov(co);
      const double* k = state_.k.data();
      const std::vector<std::pair<const double*, const double*>> blocks = {{k, k}};
      if (!cov.Compute(blocks, &problem_) || !cov.GetCovarianceBlock(k, k, c.data()))
        return std::nullopt;
    }
    return Eigen::MatrixXd(c);
  }

 private:
  BundleState<Params> state_;
  int num_threads_;
  ceres::Problem problem_;
};

}  // namespace fishproj::detail::calib
