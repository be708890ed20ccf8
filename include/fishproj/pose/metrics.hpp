// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// 3D human pose metrics in MeTRAbs's conventions: MPJPE, A-MPJPE, PA-MPJPE, PCK / A-PCK at a
/// threshold, AUC; per joint, per sample, over a data set, and binned by MPJA.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstddef>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "fishproj/camera/common.hpp"

namespace fishproj {

/// How poses are centred for the root-relative metrics (MPJPE, PCK).
enum class Centering {
  kRootJoint,  ///< subtract the joint MetricOptions::root_joint (H36M: 0, the pelvis)
  kMean,       ///< subtract the mean of all joints
};

/// Options of the metrics. Lengths in the unit of the poses (mm throughout fishproj's examples).
struct MetricOptions {
  Centering centering = Centering::kRootJoint;
  int root_joint = 0;
  double pck_threshold = 150.0;  ///< a joint is correct when its error is <= this
  double auc_max = 150.0;        ///< AUC: mean PCK over the thresholds 0, step, ..., max
  double auc_step = 5.0;
};

/// A row of per-joint values.
template <class T>
using JointRow = Eigen::Matrix<T, 1, Eigen::Dynamic>;

/// The per-joint errors of one sample, the input of every aggregate.
template <class T>
struct JointErrors {
  JointRow<T> relative;    ///< after centring both poses (MPJPE, PCK)
  JointRow<T> absolute;    ///< without alignment (A-MPJPE, A-PCK)
  JointRow<T> procrustes;  ///< after the similarity Procrustes alignment (PA-MPJPE)
};

// Per sample. Poses are 3 x N (one column per joint). Each function throws
// std::invalid_argument when the poses differ in size, are empty or not finite, or the options
// are out of range (root joint index, negative threshold, non-positive AUC step).

/// The pose minus its root joint or its mean (MetricOptions::centering).
template <class D>
Eigen::Matrix<typename D::Scalar, 3, Eigen::Dynamic> centered(const Eigen::MatrixBase<D>& pose,
                                                              const MetricOptions& options = {});

/// |pred_j - gt_j| per joint, no alignment.
template <class D1, class D2>
JointRow<typename D1::Scalar> joint_errors(const Eigen::MatrixBase<D1>& pred,
                                           const Eigen::MatrixBase<D2>& gt);

/// |centered(pred)_j - centered(gt)_j| per joint.
template <class D1, class D2>
JointRow<typename D1::Scalar> relative_joint_errors(const Eigen::MatrixBase<D1>& pred,
                                                    const Eigen::MatrixBase<D2>& gt,
                                                    const MetricOptions& options = {});

/// \brief `pred` after the similarity s R pred + t (s >= 0, R a proper rotation) that minimises
/// the squared distance to `gt` (Umeyama 1991, via Eigen::umeyama). A prediction with no spread
/// (all joints equal) is best fitted with s = 0: every joint lands on the mean of `gt`.
template <class D1, class D2>
Eigen::Matrix<typename D1::Scalar, 3, Eigen::Dynamic> procrustes_aligned(
    const Eigen::MatrixBase<D1>& pred, const Eigen::MatrixBase<D2>& gt);

/// |procrustes_aligned(pred, gt)_j - gt_j| per joint.
template <class D1, class D2>
JointRow<typename D1::Scalar> procrustes_joint_errors(const Eigen::MatrixBase<D1>& pred,
                                                      const Eigen::MatrixBase<D2>& gt) {
  return joint_errors(procrustes_aligned(pred, gt), gt);
}

/// All three error rows of a sample.
template <class D1, class D2>
JointErrors<typename D1::Scalar> sample_errors(const Eigen::MatrixBase<D1>& pred,
                                               const Eigen::MatrixBase<D2>& gt,
                                               const MetricOptions& options = {}) {
  return {relative_joint_errors(pred, gt, options), joint_errors(pred, gt),
          procrustes_joint_errors(pred, gt)};
}

/// The share of errors <= threshold, in percent.
template <class T>
T pck(const JointRow<T>& errors, double threshold);
/// The mean of pck() over the thresholds 0, step, ..., max (31 thresholds by default), in percent.
template <class T>
T auc(const JointRow<T>& errors, double max = 150.0, double step = 5.0);

/// The aggregates of a set of samples. Means are over all joints of all samples (equal to the
/// mean of the per-sample means when every sample has the same joints); PCK and AUC in percent.
struct MetricSummary {
  double mpjpe = 0, a_mpjpe = 0, pa_mpjpe = 0;
  double pck = 0, a_pck = 0;  ///< at MetricOptions::pck_threshold
  double auc = 0, a_auc = 0;
  std::size_t num_samples = 0, num_joints = 0;  ///< all values are NaN when these are 0
};

/// The metrics of one sample (a MetricAccumulator holding just it).
template <class D1, class D2>
MetricSummary sample_metrics(const Eigen::MatrixBase<D1>& pred, const Eigen::MatrixBase<D2>& gt,
                             const MetricOptions& options = {});

/// Accumulates JointErrors over a data set.
class MetricAccumulator {
 public:
  explicit MetricAccumulator(const MetricOptions& options = {});
  /// \throws std::invalid_argument when the three rows differ in size or are not finite.
  template <class T>
  void add(const JointErrors<T>& errors);
  MetricSummary summary() const;
  /// MPJPE and A-MPJPE per joint index over the samples that have that joint.
  std::vector<double> per_joint_mpjpe() const { return per_joint(sum_rel_j_); }
  std::vector<double> per_joint_a_mpjpe() const { return per_joint(sum_abs_j_); }
  const MetricOptions& options() const { return options_; }

 private:
  std::vector<double> per_joint(const std::vector<double>& sums) const;
  MetricOptions options_;
  std::vector<double> auc_thresholds_;
  std::size_t samples_ = 0, joints_ = 0, pck_rel_ = 0, pck_abs_ = 0;
  double sum_rel_ = 0, sum_abs_ = 0, sum_pa_ = 0;
  std::vector<std::size_t> auc_rel_, auc_abs_, count_j_;
  std::vector<double> sum_rel_j_, sum_abs_j_;
};

/// Metrics binned by the sample's MPJA (the paper bins by 10°): bin k holds
/// [k * width, (k + 1) * width) degrees.
class MpjaBins {
 public:
  struct Bin {
    double lo_deg, hi_deg;
    MetricSummary summary;
  };
  explicit MpjaBins(const MetricOptions& options = {}, double bin_width_deg = 10.0);
  /// `mpja` in radians (as mpja() returns it). \throws std::invalid_argument for NaN or < 0.
  template <class T>
  void add(double mpja, const JointErrors<T>& errors);
  /// The non-empty bins, in increasing order.
  std::vector<Bin> bins() const;

 private:
  MetricOptions options_;
  double width_;
  std::map<long, MetricAccumulator> bins_;
};

// ---------------------------------------------------------------------------------------------

namespace detail {

inline void metric_check(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("fishproj metrics: ") + what);
}

template <class D1, class D2>
void check_pose_pair(const Eigen::MatrixBase<D1>& pred, const Eigen::MatrixBase<D2>& gt) {
  static_assert(D1::RowsAtCompileTime == 3 && D2::RowsAtCompileTime == 3, "poses are 3 x N");
  metric_check(pred.cols() == gt.cols(), "the poses have different numbers of joints");
  metric_check(pred.cols() > 0, "the poses have no joints");
  metric_check(all_finite(pred) && all_finite(gt), "a joint is not finite");
}

inline void check_metric_options(const MetricOptions& o) {
  metric_check(o.pck_threshold >= 0 && std::isfinite(o.pck_threshold),
               "the PCK threshold must be finite and >= 0");
  metric_check(o.auc_step > 0 && o.auc_max >= 0 && std::isfinite(o.auc_max),
               "the AUC range needs a positive step and a finite max >= 0");
}

inline std::vector<double> auc_thresholds(double max, double step) {
  metric_check(step > 0 && max >= 0 && std::isfinite(max), "bad AUC range");
  std::vector<double> t;
  const long count = long(std::floor(max / step + 1e-9)) + 1;
  for (long k = 0; k < count; ++k) t.push_back(double(k) * step);
  return t;
}

}  // namespace detail

template <class D>
Eigen::Matrix<typename D::Scalar, 3, Eigen::Dynamic> centered(const Eigen::MatrixBase<D>& pose,
                                                              const MetricOptions& options) {
  detail::check_metric_options(options);
  detail::metric_check(pose.cols() > 0, "the pose has no joints");
  Eigen::Matrix<typename D::Scalar, 3, 1> origin;
  if (options.centering == Centering::kMean) {
    origin = pose.rowwise().mean();
  } else {
    detail::metric_check(options.root_joint >= 0 && options.root_joint < pose.cols(),
                         "the root joint index is out of range");
    origin = pose.col(options.root_joint);
  }
  return pose.colwise() - origin;
}

template <class D1, class D2>
JointRow<typename D1::Scalar> joint_errors(const Eigen::MatrixBase<D1>& pred,
                                           const Eigen::MatrixBase<D2>& gt) {
  detail::check_pose_pair(pred, gt);
  return (pred - gt).colwise().norm();
}

template <class D1, class D2>
JointRow<typename D1::Scalar> relative_joint_errors(const Eigen::MatrixBase<D1>& pred,
                                                    const Eigen::MatrixBase<D2>& gt,
                                                    const MetricOptions& options) {
  detail::check_pose_pair(pred, gt);
  return (centered(pred, options) - centered(gt, options)).colwise().norm();
}

template <class D1, class D2>
Eigen::Matrix<typename D1::Scalar, 3, Eigen::Dynamic> procrustes_aligned(
    const Eigen::MatrixBase<D1>& pred, const Eigen::MatrixBase<D2>& gt) {
  using T = typename D1::Scalar;
  using Pose = Eigen::Matrix<T, 3, Eigen::Dynamic>;
  detail::check_pose_pair(pred, gt);
  const Pose src = pred, dst = gt;
  const Eigen::Matrix<T, 3, 1> dst_mean = dst.rowwise().mean();
  if (!((src.colwise() - src.rowwise().mean()).squaredNorm() > T(0))) {
    return dst_mean.replicate(1, dst.cols());
  }
  const Eigen::Matrix<T, 4, 4> similarity = Eigen::umeyama(src, dst, true);
  return (similarity.template topLeftCorner<3, 3>() * src).colwise() +
         similarity.template topRightCorner<3, 1>();
}

template <class T>
T pck(const JointRow<T>& errors, double threshold) {
  detail::metric_check(errors.size() > 0 && detail::all_finite(errors), "pck needs finite errors");
  return T(100) * T((errors.array() <= T(threshold)).count()) / T(errors.size());
}

template <class T>
T auc(const JointRow<T>& errors, double max, double step) {
  const std::vector<double> thresholds = detail::auc_thresholds(max, step);
  T sum = T(0);
  for (double t : thresholds) sum += pck(errors, t);
  return sum / T(thresholds.size());
}

inline MetricAccumulator::MetricAccumulator(const MetricOptions& options)
    : options_(options),
      auc_thresholds_((detail::check_metric_options(options),
                       detail::auc_thresholds(options.auc_max, options.auc_step))),
      auc_rel_(auc_thresholds_.size(), 0),
      auc_abs_(auc_thresholds_.size(), 0) {}

template <class T>
void MetricAccumulator::add(const JointErrors<T>& e) {
  const Eigen::Index n = e.relative.size();
  detail::metric_check(n > 0 && e.absolute.size() == n && e.procrustes.size() == n,
                       "the error rows differ in size or are empty");
  detail::metric_check(detail::all_finite(e.relative) && detail::all_finite(e.absolute) &&
                           detail::all_finite(e.procrustes),
                       "an error is not finite");
  if (count_j_.size() < std::size_t(n)) {
    count_j_.resize(n, 0);
    sum_rel_j_.resize(n, 0.0);
    sum_abs_j_.resize(n, 0.0);
  }
  ++samples_;
  joints_ += std::size_t(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const double rel = double(e.relative(j)), abs = double(e.absolute(j));
    sum_rel_ += rel;
    sum_abs_ += abs;
    sum_pa_ += double(e.procrustes(j));
    pck_rel_ += rel <= options_.pck_threshold;
    pck_abs_ += abs <= options_.pck_threshold;
    for (std::size_t k = 0; k < auc_thresholds_.size(); ++k) {
      auc_rel_[k] += rel <= auc_thresholds_[k];
      auc_abs_[k] += abs <= auc_thresholds_[k];
    }
    ++count_j_[std::size_t(j)];
    sum_rel_j_[std::size_t(j)] += rel;
    sum_abs_j_[std::size_t(j)] += abs;
  }
}

inline MetricSummary MetricAccumulator::summary() const {
  MetricSummary s;
  s.num_samples = samples_;
  s.num_joints = joints_;
  const double n = double(joints_), nan = std::numeric_limits<double>::quiet_NaN();
  const auto percent = [&](std::size_t count) { return joints_ ? 100.0 * double(count) / n : nan; };
  s.mpjpe = joints_ ? sum_rel_ / n : nan;
  s.a_mpjpe = joints_ ? sum_abs_ / n : nan;
  s.pa_mpjpe = joints_ ? sum_pa_ / n : nan;
  s.pck = percent(pck_rel_);
  s.a_pck = percent(pck_abs_);
  s.auc = s.a_auc = 0;
  for (std::size_t k = 0; k < auc_thresholds_.size(); ++k) {
    s.auc += percent(auc_rel_[k]) / double(auc_thresholds_.size());
    s.a_auc += percent(auc_abs_[k]) / double(auc_thresholds_.size());
  }
  return s;
}

template <class D1, class D2>
MetricSummary sample_metrics(const Eigen::MatrixBase<D1>& pred, const Eigen::MatrixBase<D2>& gt,
                             const MetricOptions& options) {
  MetricAccumulator acc(options);
  acc.add(sample_errors(pred, gt, options));
  return acc.summary();
}

inline std::vector<double> MetricAccumulator::per_joint(const std::vector<double>& sums) const {
  std::vector<double> mean(sums.size());
  for (std::size_t j = 0; j < sums.size(); ++j) mean[j] = sums[j] / double(count_j_[j]);
  return mean;
}

inline MpjaBins::MpjaBins(const MetricOptions& options, double bin_width_deg)
    : options_(options), width_(bin_width_deg) {
  detail::check_metric_options(options);
  detail::metric_check(bin_width_deg > 0 && std::isfinite(bin_width_deg),
                       "the MPJA bin width must be positive");
}

template <class T>
void MpjaBins::add(double mpja, const JointErrors<T>& errors) {
  detail::metric_check(mpja >= 0 && std::isfinite(mpja), "the MPJA must be finite and >= 0");
  const long key = long(std::floor(mpja * 180.0 / double(EIGEN_PI) / width_));
  const auto it = bins_.find(key);
  if (it != bins_.end()) {
    it->second.add(errors);
  } else {
    MetricAccumulator bin(options_);
    bin.add(errors);  // throws before the bin is stored
    bins_.emplace(key, bin);
  }
}

inline std::vector<MpjaBins::Bin> MpjaBins::bins() const {
  std::vector<Bin> out;
  for (const auto& [key, acc] : bins_) {
    out.push_back({double(key) * width_, double(key + 1) * width_, acc.summary()});
  }
  return out;
}

}  // namespace fishproj
