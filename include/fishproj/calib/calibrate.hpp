// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Target calibration: the intrinsics of a camera model and one pose per view, fitted with Ceres
/// to the corners of a planar target seen in several images. Needs Ceres (CMake target
/// fishproj::calib).
#pragma once

#include <ceres/ceres.h>
#include <ceres/covariance.h>
#include <ceres/manifold.h>
#include <ceres/product_manifold.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fishproj/calib/detail/bundle_problem.hpp"
#include "fishproj/calib/detail/initialization.hpp"
#include "fishproj/calib/detail/reprojection_cost.hpp"
#include "fishproj/calib/detail/view_checks.hpp"
#include "fishproj/calib/target.hpp"
#include "fishproj/camera/any_camera.hpp"

namespace fishproj {

/// The error calibrate() throws for unusable input (too few views; mismatched, non-finite,
/// collinear or non-planar points; unknown model or parameter names; a bad initial guess) and
/// for a failed initialisation or solve. The message names the view and the point.
class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class RobustLoss { kNone, kHuber, kCauchy };

struct CalibrationOptions {
  /// Starting intrinsics in the model's storage order: one solve from them. Empty: found by the
  /// focal-length search (for DS, then solved from both sides of xi = 0).
  Eigen::VectorXd initial_params;
  /// Parameters held at their starting value, by name ("fx", "cx", "xi", "k3", ...).
  std::vector<std::string> fixed;
  RobustLoss loss = RobustLoss::kHuber;
  double loss_scale_px = 1.0;  ///< residual length (pixels) where the robust loss sets in
  /// A corner is reported as an outlier when its residual exceeds
  /// max(outlier_sigmas * sigma, outlier_min_px), sigma estimated robustly from the median.
  double outlier_sigmas = 5.0;
  double outlier_min_px = 0.5;
  /// A view is reported as an outlier (CalibrationResult::outlier_views) when its RMS exceeds
  /// max(outlier_view_ratio * the median view RMS, outlier_view_min_px).
  double outlier_view_ratio = 3.0;
  double outlier_view_min_px = 0.2;
  bool autodiff = false;     ///< Jets instead of the models' closed-form Jacobians
  bool covariance = true;    ///< compute the parameters' standard deviations
  int max_iterations = 200;  ///< Levenberg-Marquardt iterations
  int min_views = 3;
  int num_threads = 1;
  /// Two minima whose costs differ by less than this (as delta chi^2, 2 delta cost / sigma^2)
  /// fit these views equally well; the tie goes to the model's conventional side (DS: the
  /// smaller xi, see CalibrationModelTraits<DoubleSphere>). 0: always the lower cost.
  double tie_delta_chi2 = 4.0;
  /// Called after every solver iteration with its number and the cost (0.5 sum of squares).
  std::function<void(int iteration, double cost)> progress;
};

struct CalibrationOutlier {
  int view;
  int point;
  double error_px;
};

struct CalibrationResult {
  std::string model;  ///< the model's kName ("ds", "kb4", "equidistant", "pinhole", "ucm", ...)
  AnyCamera<double> camera;
  Eigen::VectorXd params;                ///< the model's storage order
  std::vector<std::string> param_names;  ///< same order
  /// 1-sigma standard deviations of the parameters (0 for fixed ones): the Ceres covariance
  /// scaled by the residual variance. Empty when not asked for or when the problem is
  /// (numerically) rank deficient — then some parameter cannot be told from these views.
  std::optional<Eigen::VectorXd> std_devs;
  std::vector<Eigen::Isometry3d> T_cam_board;  ///< per view: p_cam = T_cam_board * p_board
  /// Per view and point: projected minus observed corner (pixels).
  std::vector<std::vector<Eigen::Vector2d>> residuals;
  std::vector<double> view_rms_px;  ///< sqrt(mean |r|^2) over the view's corners
  double rms_px = 0;                ///< sqrt(mean |r|^2) over all corners
  double sigma_px = 0;  ///< robust per-coordinate noise estimate: median |r| / sqrt(2 ln 2)
  double outlier_threshold_px = 0;
  std::vector<CalibrationOutlier> outliers;
  /// Views whose RMS is far above the others' (CalibrationOptions::outlier_view_ratio), worst
  /// first: a misdetected target, or one that moved or bent. Calibrate again without them to
  /// see whether they pulled the fit.
  std::vector<int> outlier_views;
  double outlier_view_threshold_px = 0;
  /// Another local minimum calibrate() found (DS: on the other side of xi = 0), and how much
  /// worse it fits: delta chi^2 = 2 (its cost - the returned one's) / sigma^2, negative when
  /// the tie rule (CalibrationOptions::tie_delta_chi2) preferred the returned one. Below about
  /// 4 these views cannot tell the two apart: add views near the edge of the image.
  std::optional<Eigen::VectorXd> other_minimum;
  double other_minimum_delta_chi2 = 0;
  int iterations = 0;         ///< solver iterations, every start and stage together
  std::string solver_report;  ///< Ceres's brief report of the final solve
};

/// \brief Fits the intrinsics of ModelT (DoubleSphere, KannalaBrandt4, Equidistant, Pinhole,
/// UnifiedCamera, ExtendedUnifiedCamera, FieldOfView, PinholeRadTan, Omnidirectional) and one
/// pose per view to the observed corners of a planar target.
///
/// Minimises \f$\sum_{v,i} \rho(\lVert \pi(R_v \mathbf{b}_i + \mathbf{t}_v; \mathbf{k}) -
/// \mathbf{u}_{vi} \rVert^2)\f$ over the intrinsics \f$\mathbf{k}\f$ and the poses
/// \f$(R_v, \mathbf{t}_v)\f$ (unit quaternions on their manifold), with \f$\rho\f$ the robust
/// loss, by Levenberg-Marquardt with the poses eliminated by the Schur complement.
///
/// Initialisation (when no initial_params are given): for each focal length of a log-spaced grid
/// (half fields of view of 3 to 150 degrees across the half diagonal), a starting camera with
/// the principal point at the image centre (DS: xi = 0, alpha = 0.5, the stereographic
/// projection; KB4: k = 0) unprojects every corner to a unit ray; each view's pose comes from
/// the ray-to-plane homography; the focal length with the smallest truncated reprojection error
/// wins. Working with rays, it handles corners more than 90 degrees off the axis (lenses up to
/// about 200 degrees) without a guess. The grid is 20 % steps, then 4 % around the best, each
/// step scored on at most 16 corners per view.
///
/// DS only: its cost along xi is a long valley with a stationary point at xi = 0 and often a
/// minimum on each side that fits equally well (see CalibrationModelTraits<DoubleSphere>), so
/// the solve runs from xi = -0.2 and from xi = +0.2; the lower cost wins, a tie
/// (CalibrationOptions::tie_delta_chi2) goes to the smaller xi, and the other minimum is
/// reported in CalibrationResult::other_minimum.
///
/// Conventions: pixel centres at integer coordinates; residual = projected - observed;
/// rms_px and view_rms_px are sqrt(mean |r|^2) per corner (OpenCV's calibrate RMS); sigma_px
/// and the standard deviations are per coordinate. The standard deviations are the Ceres
/// covariance (with the robust loss applied) scaled by the inliers' residual variance
/// sum |r|^2 / (2 inliers - free parameters).
///
/// \param width, height the image size in pixels.
/// \throws CalibrationError on unusable input or when initialisation or the solve fails.
template <template <class> class ModelT>
CalibrationResult calibrate(int width, int height, const std::vector<CalibrationView>& views,
                            const CalibrationOptions& options = {});

/// The same with the model chosen by name: "ds", "kb4", "equidistant" (or "ef"), "pinhole",
/// "ucm", "eucm", "fov", "radtan", "omni".
inline CalibrationResult calibrate(std::string_view model, int width, int height,
                                   const std::vector<CalibrationView>& views,
                                   const CalibrationOptions& options = {});

/// The same from what was seen of a target: one observation per image, each the ids of the
/// corners identified there (any subset of the target: an AprilGrid or ChArUco board seen in
/// part counts) with their pixels; view v of the result is observations[v].
/// \throws CalibrationError as above, and for an observation with an observation_problem() or a
/// coverage_problem(), or a target with a CalibrationTarget::problem().
template <template <class> class ModelT>
CalibrationResult calibrate(int width, int height, const CalibrationTarget& target,
                            const std::vector<TargetObservation>& observations,
                            const CalibrationOptions& options = {});
inline CalibrationResult calibrate(std::string_view model, int width, int height,
                                   const CalibrationTarget& target,
                                   const std::vector<TargetObservation>& observations,
                                   const CalibrationOptions& options = {});

// ---------------------------------------------------------------------------------------------

namespace detail::calib {

[[noreturn]] inline void fail(const std::string& what) {
  throw CalibrationError("fishproj::calibrate: " + what);
}

inline Eigen::Isometry3d to_isometry(const std::array<double, kPoseSize>& pose) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(pose[3], pose[0], pose[1], pose[2]).normalized().matrix();
  T.translation() = Eigen::Vector3d(pose[4], pose[5], pose[6]);
  return T;
}

/// Indices of the named parameters. \throws CalibrationError for an unknown name.
inline std::vector<int> param_indices(const std::vector<const char*>& names,
                                      const std::vector<std::string>& wanted) {
  std::vector<int> indices;
  for (const auto& w : wanted) {
    const auto it = std::find(names.begin(), names.end(), std::string_view(w));
    if (it == names.end()) {
      std::string known;
      for (const char* n : names) known += std::string(known.empty() ? "" : ", ") + n;
      fail("unknown parameter '" + w + "' to fix (this model has: " + known + ")");
    }
    const int index = int(it - names.begin());
    if (std::find(indices.begin(), indices.end(), index) == indices.end()) indices.push_back(index);
  }
  std::sort(indices.begin(), indices.end());
  return indices;
}

inline ceres::LossFunction* make_loss(const CalibrationOptions& o) {
  switch (o.loss) {
    case RobustLoss::kHuber:
      return new ceres::HuberLoss(o.loss_scale_px);
    case RobustLoss::kCauchy:
      return new ceres::CauchyLoss(o.loss_scale_px);
    case RobustLoss::kNone:
      break;
  }
  return nullptr;
}

class ProgressCallback final : public ceres::IterationCallback {
 public:
  explicit ProgressCallback(const std::function<void(int, double)>& f) : f_(f) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    f_(s.iteration, s.cost);
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const std::function<void(int, double)>& f_;
};

/// Robust per-coordinate noise estimate: the length of a 2D Gaussian residual has median
/// sigma sqrt(2 ln 2).
inline double median_sigma(const std::vector<std::vector<Eigen::Vector2d>>& residuals) {
  std::vector<double> lengths;
  for (const auto& view : residuals)
    for (const auto& r : view) lengths.push_back(r.norm());
  std::nth_element(lengths.begin(), lengths.begin() + std::ptrdiff_t(lengths.size() / 2),
                   lengths.end());
  return lengths[lengths.size() / 2] / std::sqrt(2.0 * std::log(2.0));
}

/// The views whose RMS exceeds max(outlier_view_ratio * the median view RMS,
/// outlier_view_min_px), worst first; the views' RMS and the threshold go to `rms` and
/// `threshold` when given.
inline std::vector<int> outlier_views(const std::vector<std::vector<Eigen::Vector2d>>& residuals,
                                      const CalibrationOptions& o,
                                      std::vector<double>* rms = nullptr,
                                      double* threshold = nullptr) {
  std::vector<double> view_rms;
  for (const auto& view : residuals) {
    double sum = 0;
    for (const auto& r : view) sum += r.squaredNorm();
    view_rms.push_back(std::sqrt(sum / double(view.size())));
  }
  std::vector<double> sorted = view_rms;
  std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(sorted.size() / 2),
                   sorted.end());
  const double bound =
      std::max(o.outlier_view_ratio * sorted[sorted.size() / 2], o.outlier_view_min_px);
  std::vector<int> out;
  for (std::size_t v = 0; v < view_rms.size(); ++v)
    if (view_rms[v] > bound) out.push_back(int(v));
  std::sort(out.begin(), out.end(),
            [&](int a, int b) { return view_rms[std::size_t(a)] > view_rms[std::size_t(b)]; });
  if (rms) *rms = view_rms;
  if (threshold) *threshold = bound;
  return out;
}

/// Residual statistics, outliers and the standard deviations of `result` (which holds the
/// residuals already); `covariance` is the ambient covariance of the intrinsics block from
/// Ceres (unit residual variance), empty when not available.
inline void fill_statistics(const CalibrationOptions& o, int num_free,
                            const std::optional<Eigen::MatrixXd>& covariance,
                            CalibrationResult& result) {
  std::vector<double> lengths;
  double total = 0;
  for (const auto& view : result.residuals) {
    double sum = 0;
    for (const auto& r : view) {
      sum += r.squaredNorm();
      lengths.push_back(r.norm());
    }
    total += sum;
  }
  result.rms_px = std::sqrt(total / double(lengths.size()));
  result.sigma_px = median_sigma(result.residuals);
  result.outlier_threshold_px = std::max(o.outlier_sigmas * result.sigma_px, o.outlier_min_px);
  double inlier_sum = 0;
  int inliers = 0;
  for (std::size_t v = 0; v < result.residuals.size(); ++v) {
    for (std::size_t i = 0; i < result.residuals[v].size(); ++i) {
      const double e = result.residuals[v][i].norm();
      if (e > result.outlier_threshold_px) {
        result.outliers.push_back({int(v), int(i), e});
      } else {
        inlier_sum += e * e;
        ++inliers;
      }
    }
  }
  const int dof = 2 * inliers - num_free;
  if (covariance && dof > 0) {
    const double variance = inlier_sum / dof;  // per-coordinate residual variance
    result.std_devs = (covariance->diagonal().cwiseMax(0.0) * variance).cwiseSqrt();
  }
  result.outlier_views =
      outlier_views(result.residuals, o, &result.view_rms_px, &result.outlier_view_threshold_px);
}

/// The views of observations of a target. \throws CalibrationError naming the observation.
inline std::vector<CalibrationView> target_views(
    const CalibrationTarget& target, const std::vector<TargetObservation>& observations) {
  if (const std::string problem = target.problem(); !problem.empty())
    fail(std::string("the ") + target.type_name() + " target: " + problem);
  std::vector<CalibrationView> views;
  for (std::size_t v = 0; v < observations.size(); ++v) {
    std::string problem = observation_problem(target, observations[v]);
    if (problem.empty()) problem = coverage_problem(target, observations[v]);
    if (!problem.empty()) fail(view_name(v) + ": " + problem);
    views.push_back(make_view(target, observations[v]));
  }
  return views;
}

}  // namespace detail::calib

template <template <class> class ModelT>
CalibrationResult calibrate(int width, int height, const std::vector<CalibrationView>& views,
                            const CalibrationOptions& options) {
  using namespace detail::calib;
  using Model = ModelT<double>;
  using Traits = CalibrationModelTraits<ModelT>;
  constexpr int kN = Model::kNumParams;
  if (const std::string problem = find_view_problem(views, width, height, options.min_views);
      !problem.empty())
    fail(problem);
  const std::vector<const char*> names = Traits::names();
  const std::vector<int> fixed = param_indices(names, options.fixed);
  std::vector<std::vector<Eigen::Vector3d>> board;
  std::vector<std::vector<Eigen::Vector2d>> corners;
  for (const auto& v : views) {
    board.push_back(v.board_points);
    corners.push_back(v.corners);
  }

  // Starting values: the user's intrinsics, or the focal-length search.
  BundleState<typename Model::Params> start;
  const bool guessed = options.initial_params.size() > 0;
  if (guessed) {
    if (options.initial_params.size() != kN)
      fail("initial_params has " + std::to_string(options.initial_params.size()) +
           " values, model '" + Model::kName + "' takes " + std::to_string(kN));
    start.k = options.initial_params;
    if (!Model(start.k).params_valid()) fail("initial_params are out of the model's range");
    if (!poses_for_camera(Model(start.k), board, corners, start.poses))
      fail("no initial pose: a corner does not unproject with initial_params");
  } else if (!std::isfinite(
                 search_focal<ModelT>(width, height, board, corners, start.k, start.poses))) {
    fail("initialisation failed: no focal length gave a pose for every view");
  }
  for (std::size_t v = 0; v < views.size(); ++v) {
    for (std::size_t i = 0; i < board[v].size(); ++i) {
      Eigen::Vector2d uv;
      if (!Model(start.k).project(transform_point(start.poses[v].data(), board[v][i]), uv))
        fail(view_name(v) + ": corner " + std::to_string(i) +
             " does not project with the initial estimate (a view far outside the others?)");
    }
  }

  BundleProblem<ModelT> problem(board, corners, start, make_loss(options), options.autodiff,
                                Traits::bounds(), options.num_threads);
  std::optional<ProgressCallback> callback;
  if (options.progress) callback.emplace(options.progress);
  ceres::IterationCallback* cb = callback ? &*callback : nullptr;

  // Starts for the final solve: the start itself, or one per profile value, each first fitted
  // with the profile parameter held (see CalibrationModelTraits<DoubleSphere>).
  std::vector<BundleState<typename Model::Params>> starts;
  int iterations = 0;
  constexpr int kP = Traits::kProfileIndex;
  if (kP >= 0 && !guessed && std::find(fixed.begin(), fixed.end(), kP) == fixed.end()) {
    std::vector<int> held = fixed;
    held.insert(std::upper_bound(held.begin(), held.end(), kP), kP);
    for (const double value : Traits::profile()) {
      problem.set_state(start);
      Traits::move_to(problem.k(), value);
      const ceres::Solver::Summary coarse = problem.solve(held, true, cb);
      iterations += int(coarse.iterations.size());
      if (coarse.IsSolutionUsable()) starts.push_back(problem.state());
    }
  }
  if (starts.empty()) starts.push_back(start);

  struct Solution {
    double cost;
    BundleState<typename Model::Params> state;
    std::string report;
  };
  std::vector<Solution> solutions;
  std::string failure;
  for (const auto& s : starts) {
    problem.set_state(s);
    const ceres::Solver::Summary trial = problem.solve(fixed, false, cb);
    iterations += int(trial.iterations.size());
    if (trial.IsSolutionUsable())
      solutions.push_back({trial.final_cost, problem.state(), trial.BriefReport()});
    else
      failure = trial.message;
  }
  if (solutions.empty()) fail("the solver failed: " + failure);
  std::sort(solutions.begin(), solutions.end(),
            [](const Solution& a, const Solution& b) { return a.cost < b.cost; });
  // The lowest cost wins, unless another minimum is within tie_delta_chi2 of it and on the
  // model's preferred side.
  std::size_t chosen = 0, other = 0;
  for (std::size_t j = 1; j < solutions.size() && other == 0; ++j)
    if (((solutions[j].state.k - solutions[0].state.k).cwiseAbs().array() >
         1e-6 * (1 + solutions[0].state.k.cwiseAbs().array()))
            .any())
      other = j;
  double sigma2 = 0;
  if (other != 0) {
    problem.set_state(solutions[0].state);
    sigma2 = std::max(std::pow(median_sigma(problem.residuals(board, corners)), 2), 1e-300);
    const double delta_chi2 = 2 * (solutions[other].cost - solutions[0].cost) / sigma2;
    if (delta_chi2 < options.tie_delta_chi2 &&
        Traits::preference(solutions[other].state.k) < Traits::preference(solutions[0].state.k))
      std::swap(chosen, other);
  }
  BundleState<typename Model::Params> best = solutions[chosen].state;
  problem.set_state(best);
  // A view far above the others may sit in a wrong minimum of its own pose (a view of a few
  // corners of a target, whose pose the starting camera fixes poorly): its pose once more from
  // the rays of the fitted camera, and the fit again, kept where it lowers the cost.
  if (const std::vector<int> far = outlier_views(problem.residuals(board, corners), options);
      !far.empty()) {
    BundleState<typename Model::Params> again = best;
    std::vector<Eigen::Vector3d> rays;
    bool posed = true;
    for (const int v : far) {
      rays.resize(corners[std::size_t(v)].size());
      for (std::size_t i = 0; i < rays.size() && posed; ++i)
        posed = Model(best.k).unproject(corners[std::size_t(v)][i], rays[i]);
      posed =
          posed && pose_from_rays(board[std::size_t(v)], rays, again.poses[std::size_t(v)].data());
    }
    if (posed) {
      problem.set_state(again);
      const ceres::Solver::Summary retry = problem.solve(fixed, false, cb);
      iterations += int(retry.iterations.size());
      if (retry.IsSolutionUsable() && retry.final_cost < solutions[chosen].cost)
        best = problem.state();
    }
    problem.set_state(best);
  }

  CalibrationResult result;
  result.model = Model::kName;
  result.camera = AnyCamera<double>(Model(best.k));
  result.params = best.k;
  result.param_names.assign(names.begin(), names.end());
  result.iterations = iterations;
  result.solver_report = solutions[chosen].report;
  for (const auto& pose : best.poses) result.T_cam_board.push_back(to_isometry(pose));
  result.residuals = problem.residuals(board, corners);
  std::optional<Eigen::MatrixXd> covariance;
  if (options.covariance) covariance = problem.covariance(fixed);
  const int num_free = kN - int(fixed.size()) + 6 * int(views.size());
  fill_statistics(options, num_free, covariance, result);
  if (chosen != other) {
    result.other_minimum = Eigen::VectorXd(solutions[other].state.k);
    result.other_minimum_delta_chi2 = 2 * (solutions[other].cost - solutions[chosen].cost) / sigma2;
  }
  return result;
}

template <template <class> class ModelT>
CalibrationResult calibrate(int width, int height, const CalibrationTarget& target,
                            const std::vector<TargetObservation>& observations,
                            const CalibrationOptions& options) {
  return calibrate<ModelT>(width, height, detail::calib::target_views(target, observations),
                           options);
}

inline CalibrationResult calibrate(std::string_view model, int width, int height,
                                   const CalibrationTarget& target,
                                   const std::vector<TargetObservation>& observations,
                                   const CalibrationOptions& options) {
  return calibrate(model, width, height, detail::calib::target_views(target, observations),
                   options);
}

inline CalibrationResult calibrate(std::string_view model, int width, int height,
                                   const std::vector<CalibrationView>& views,
                                   const CalibrationOptions& options) {
  if (model == DoubleSphere<double>::kName)
    return calibrate<DoubleSphere>(width, height, views, options);
  if (model == KannalaBrandt4<double>::kName)
    return calibrate<KannalaBrandt4>(width, height, views, options);
  if (model == Equidistant<double>::kName || model == "ef")
    return calibrate<Equidistant>(width, height, views, options);
  if (model == Pinhole<double>::kName) return calibrate<Pinhole>(width, height, views, options);
  if (model == UnifiedCamera<double>::kName)
    return calibrate<UnifiedCamera>(width, height, views, options);
  if (model == ExtendedUnifiedCamera<double>::kName)
    return calibrate<ExtendedUnifiedCamera>(width, height, views, options);
  if (model == FieldOfView<double>::kName)
    return calibrate<FieldOfView>(width, height, views, options);
  if (model == PinholeRadTan<double>::kName)
    return calibrate<PinholeRadTan>(width, height, views, options);
  if (model == Omnidirectional<double>::kName)
    return calibrate<Omnidirectional>(width, height, views, options);
  detail::calib::fail("unknown model '" + std::string(model) +
                      "' (calibrate supports: ds, kb4, equidistant, pinhole, ucm, eucm, fov, "
                      "radtan, omni)");
}

}  // namespace fishproj
