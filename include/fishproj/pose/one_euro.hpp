// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The One Euro filter (Casiez, Roussel, Vogel: "1€ Filter: A Simple Speed-based Low-pass
/// Filter for Noisy Input in Interactive Systems", CHI 2012) in the variant of MediaPipe's
/// LandmarksSmoothingCalculator, for 3D points (a person's root), sets of them (the joints) and
/// whole poses (root and joints).
///
/// For samples \f$X_i\f$ at times \f$t_i\f$, with \f$T_e = t_i - t_{i-1}\f$ and the smoothing
/// factor of a first-order low-pass at cut-off \f$f_c\f$ (Hz)
/// \f[ \alpha(f_c) = \frac{1}{1 + \tau / T_e}, \qquad \tau = \frac{1}{2 \pi f_c}, \f]
/// the filter keeps an estimate of the derivative and lets its cut-off rise with it:
/// \f[ \dot X_i = s \, \frac{X_i - X_{i-1}}{T_e}, \qquad
///     \hat{\dot X}_i = \alpha(f_d) \, \dot X_i + (1 - \alpha(f_d)) \, \hat{\dot X}_{i-1}, \f]
/// \f[ f_{c,i} = f_{c,\min} + \beta \, |\hat{\dot X}_i|, \qquad
///     \hat X_i = \alpha(f_{c,i}) \, X_i + (1 - \alpha(f_{c,i})) \, \hat X_{i-1}, \f]
/// with \f$\hat X_1 = X_1\f$ and \f$\hat{\dot X}_1 = 0\f$. Slow motion is smoothed hard (the
/// cut-off stays near \f$f_{c,\min}\f$: less jitter), fast motion lightly (the cut-off rises:
/// less lag). As in MediaPipe, the derivative is taken from
/// the last raw sample \f$X_{i-1}\f$, \f$T_e\f$ comes from the samples' own times, every
/// coordinate is filtered on its own (its own derivative and cut-off), and \f$s\f$ is a value
/// scale that makes the derivative independent of the values' unit or of the object's size:
/// MediaPipe divides image landmarks by the person's size in pixels (the mean of the width and
/// the height of their bounding box) and leaves its metric world landmarks (metres) unscaled.
/// β is in the inverse unit of \f$s \dot X\f$ (seconds per scaled unit), so the parameters of a
/// preset hold only in the unit it names.
///
/// MediaPipe's pose graph: image landmarks min_cutoff 0.05 Hz, β 80, derivative cut-off 1 Hz,
/// scaled by the person's size; the auxiliary landmarks that place the next crop 0.01 Hz, β 10,
/// 1 Hz, scaled the same way; world landmarks (metres, around the hips) 0.1 Hz, β 40, 1 Hz,
/// unscaled.
///
/// A sample the filter cannot use (a value that is not finite, a time that is not finite or
/// not after the last used sample's) is returned as it is and leaves the filter as it was, so a
/// NaN never reaches later outputs; MediaPipe returns such a time's value as it is too.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace fishproj {

/// The parameters of a One Euro filter.
struct OneEuroParams {
  double min_cutoff_hz = 1.0;         ///< f_c,min: the cut-off at rest, > 0
  double beta = 0.0;                  ///< β: how fast the cut-off rises with speed, >= 0
  double derivative_cutoff_hz = 1.0;  ///< f_d: the derivative's own low-pass, > 0

  /// MediaPipe's image landmarks (scale: 1 / the person's size in pixels).
  static OneEuroParams mediapipe_landmarks() { return {0.05, 80.0, 1.0}; }
  /// MediaPipe's auxiliary landmarks, which place the next frame's crop (scaled as above).
  static OneEuroParams mediapipe_auxiliary_landmarks() { return {0.01, 10.0, 1.0}; }
  /// MediaPipe's world landmarks (metres around the hips, unscaled; for mm, scale 0.001).
  static OneEuroParams mediapipe_world_landmarks() { return {0.1, 40.0, 1.0}; }
};

/// \throws std::invalid_argument naming the parameter when `p` is not finite, a cut-off is not
/// positive or β is negative.
inline void check_params(const OneEuroParams& p);

/// \brief A One Euro filter of an N-vector, each coordinate on its own (MediaPipe's variant).
template <int N>
class OneEuroFilter {
  static_assert(N >= 1, "a fixed number of coordinates");

 public:
  using Vector = Eigen::Matrix<double, N, 1>;

  /// \throws std::invalid_argument as check_params().
  explicit OneEuroFilter(const OneEuroParams& params = {}) : params_(params) {
    check_params(params_);
  }

  /// \brief The filtered value of `value` sampled at `time_s` (seconds, increasing), its
  /// derivative scaled by `value_scale` (> 0, finite).
  ///
  /// The first sample after construction or reset() is returned as it is. A sample that is not
  /// finite, or whose time is not finite or not after the last used one, is returned as it is
  /// and not used. \throws std::invalid_argument for a value scale that is not finite and > 0.
  Vector apply(const Vector& value, double time_s, double value_scale = 1.0);

  /// Forgets every sample: the next one starts the filter again.
  void reset() { started_ = false; }
  /// True once a sample was used since construction or reset().
  bool started() const { return started_; }
  const OneEuroParams& params() const { return params_; }

 private:
  static double alpha(double cutoff_hz, double dt) {
    const double tau = 1.0 / (2.0 * double(EIGEN_PI) * cutoff_hz);
    return 1.0 / (1.0 + tau / dt);
  }

  OneEuroParams params_;
  bool started_ = false;
  double last_time_ = 0;
  Vector last_raw_ = Vector::Zero(), filtered_ = Vector::Zero(), derivative_ = Vector::Zero();
};

/// \brief A One Euro filter of a set of 3D points (the columns of a 3 x N matrix, e.g. one
/// person's joints), each point and each coordinate on its own, with MediaPipe's value scales.
///
/// With `scale_by_extent`, the derivative is divided by the set's size, MediaPipe's object
/// scale: the mean of the width (x) and the height (y) of the bounding box of the set's finite
/// points; a set smaller than 1e-6 (MediaPipe's least allowed object scale) is returned as it
/// is. `value_scale` multiplies the derivative in both cases (e.g. 0.001 for mm with metric
/// parameters). A point that is not finite is returned as it is and its filter keeps its state;
/// the others are filtered. A set of another size than the last one starts the filter again.
class PointSetFilter {
 public:
  /// \throws std::invalid_argument as check_params(), and for a value scale that is not finite
  /// and > 0.
  explicit PointSetFilter(const OneEuroParams& params = {}, double value_scale = 1.0,
                          bool scale_by_extent = false);

  /// The filtered points at `time_s` (seconds, increasing).
  Eigen::Matrix3Xd apply(const Eigen::Matrix3Xd& points, double time_s);
  /// Forgets every sample.
  void reset() { filters_.clear(); }
  /// The number of points of the last set (0 after reset()).
  Eigen::Index size() const { return Eigen::Index(filters_.size()); }

 private:
  OneEuroParams params_;
  double value_scale_;
  bool scale_by_extent_;
  std::vector<OneEuroFilter<3>> filters_;
};

/// Options of PoseFilter: the root's filter and the joints' around it, both on mm with
/// `value_scale` (0.001: the parameters in metres, as MediaPipe's world landmarks).
struct PoseFilterOptions {
  OneEuroParams root = OneEuroParams::mediapipe_world_landmarks();
  OneEuroParams joints = OneEuroParams::mediapipe_world_landmarks();
  double value_scale = 0.001;  ///< mm -> m
};

/// \brief The One Euro filter of one person's absolute 3D pose (camera frame, mm): the root on
/// its own, and the joints as offsets from it (as MediaPipe smooths its hip-centred world
/// landmarks), so that the body's shape is smoothed apart from its motion through the room.
/// The filtered joints are the filtered root plus the filtered offsets.
///
/// A root that is not finite returns root and joints as they are and leaves the filter as it
/// was; a joint that is not finite is returned as it is (PointSetFilter).
class PoseFilter {
 public:
  /// \throws std::invalid_argument as check_params() and PointSetFilter.
  explicit PoseFilter(const PoseFilterOptions& options = {})
      : root_(options.root),
        joints_(options.joints, options.value_scale),
        scale_(options.value_scale) {
    if (!(std::isfinite(scale_) && scale_ > 0)) {
      throw std::invalid_argument("fishproj::PoseFilter: the value scale must be finite and > 0");
    }
  }

  /// Filters `root_mm` and `joints_mm` (3 x N) sampled at `time_s` in place.
  void apply(Eigen::Vector3d& root_mm, Eigen::Matrix3Xd& joints_mm, double time_s);
  void reset() {
    root_.reset();
    joints_.reset();
  }

 private:
  OneEuroFilter<3> root_;
  PointSetFilter joints_;
  double scale_;
};

// ---------------------------------------------------------------------------------------------

inline void check_params(const OneEuroParams& p) {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("fishproj::OneEuroFilter: " + what);
  };
  if (!(std::isfinite(p.min_cutoff_hz) && p.min_cutoff_hz > 0)) {
    fail("min_cutoff_hz must be finite and > 0");
  }
  if (!(std::isfinite(p.beta) && p.beta >= 0)) fail("beta must be finite and >= 0");
  if (!(std::isfinite(p.derivative_cutoff_hz) && p.derivative_cutoff_hz > 0)) {
    fail("derivative_cutoff_hz must be finite and > 0");
  }
}

template <int N>
typename OneEuroFilter<N>::Vector OneEuroFilter<N>::apply(const Vector& value, double time_s,
                                                          double value_scale) {
  if (!(std::isfinite(value_scale) && value_scale > 0)) {
    throw std::invalid_argument("fishproj::OneEuroFilter: the value scale must be finite and > 0");
  }
  if (!value.allFinite() || !std::isfinite(time_s) || (started_ && !(time_s > last_time_))) {
    return value;
  }
  if (!started_) {
    started_ = true;
    last_time_ = time_s;
    last_raw_ = value;
    filtered_ = value;
    derivative_ = Vector::Zero(value.rows());
    return value;
  }
  const double dt = time_s - last_time_;
  const Vector rate = (value - last_raw_) * (value_scale / dt);
  derivative_ += alpha(params_.derivative_cutoff_hz, dt) * (rate - derivative_);
  for (Eigen::Index k = 0; k < value.rows(); ++k) {
    const double cutoff = params_.min_cutoff_hz + params_.beta * std::abs(derivative_[k]);
    filtered_[k] += alpha(cutoff, dt) * (value[k] - filtered_[k]);
  }
  last_time_ = time_s;
  last_raw_ = value;
  return filtered_;
}

inline PointSetFilter::PointSetFilter(const OneEuroParams& params, double value_scale,
                                      bool scale_by_extent)
    : params_(params), value_scale_(value_scale), scale_by_extent_(scale_by_extent) {
  check_params(params_);
  if (!(std::isfinite(value_scale_) && value_scale_ > 0)) {
    throw std::invalid_argument("fishproj::PointSetFilter: the value scale must be finite and > 0");
  }
}

inline Eigen::Matrix3Xd PointSetFilter::apply(const Eigen::Matrix3Xd& points, double time_s) {
  double scale = value_scale_;
  if (scale_by_extent_) {
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity()),
                    hi = -lo;
    for (Eigen::Index j = 0; j < points.cols(); ++j) {
      if (!points.col(j).allFinite()) continue;
      lo = lo.cwiseMin(points.col(j).head<2>());
      hi = hi.cwiseMax(points.col(j).head<2>());
    }
    const double extent = ((hi - lo).x() + (hi - lo).y()) / 2;
    // No finite point leaves lo > hi and a negative extent.
    if (!(extent >= 1e-6)) return points;
    scale /= extent;
  }
  if (Eigen::Index(filters_.size()) != points.cols()) {
    filters_.assign(std::size_t(points.cols()), OneEuroFilter<3>(params_));
  }
  Eigen::Matrix3Xd out(3, points.cols());
  for (Eigen::Index j = 0; j < points.cols(); ++j) {
    out.col(j) = filters_[std::size_t(j)].apply(points.col(j), time_s, scale);
  }
  return out;
}

inline void PoseFilter::apply(Eigen::Vector3d& root_mm, Eigen::Matrix3Xd& joints_mm,
                              double time_s) {
  if (!root_mm.allFinite()) return;
  const Eigen::Matrix3Xd offsets = joints_mm.colwise() - root_mm;
  root_mm = root_.apply(root_mm, time_s, scale_);
  joints_mm = joints_.apply(offsets, time_s).colwise() + root_mm;
}

}  // namespace fishproj
