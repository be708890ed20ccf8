// Tests of the One Euro filter (fishproj/pose/one_euro.hpp): against the filter's defining
// equations evaluated here on their own (one scalar per coordinate, long double, the smoothing
// factor written as 2 pi f Te / (1 + 2 pi f Te)), MediaPipe's documented smoothing factors, a
// step response, a constant signal, unusable samples (NaN, times that do not increase) that must
// not reach later outputs, reset, the point sets' value scales and the pose filter.
#include <gtest/gtest.h>

#include <cmath>
#include <fishproj/pose/one_euro.hpp>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

namespace fishproj {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Three draws of `d`, in order (the order of a constructor's arguments is unspecified).
template <class D>
Eigen::Vector3d draw3(D& d, std::mt19937& rng) {
  Eigen::Vector3d v;
  for (int k = 0; k < 3; ++k) v[k] = d(rng);
  return v;
}

/// The equations of the file's documentation for one coordinate, written out on their own.
struct ReferenceFilter {
  OneEuroParams p;
  bool started = false;
  long double t = 0, raw = 0, x = 0, dx = 0;

  static long double smoothing(long double cutoff, long double te) {
    const long double w = 2 * 3.141592653589793238462643383279L * cutoff * te;
    return w / (1 + w);
  }
  double operator()(double value, double time, double scale) {
    if (!started) {
      started = true;
      t = time, raw = value, x = value, dx = 0;
      return value;
    }
    const long double te = time - t;
    const long double rate = (value - raw) * scale / te;
    const long double ad = smoothing(p.derivative_cutoff_hz, te);
    dx = ad * rate + (1 - ad) * dx;
    const long double a = smoothing(p.min_cutoff_hz + p.beta * std::fabs(double(dx)), te);
    x = a * value + (1 - a) * x;
    t = time, raw = value;
    return double(x);
  }
};

/// A noisy, moving 3D signal at irregular times: the filter equals the reference on every
/// coordinate, with and without a value scale, for MediaPipe's presets and a plain one.
TEST(OneEuro, MatchesTheDefiningEquations) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 3);
  std::uniform_real_distribution<double> step(0.02, 0.15);
  for (const OneEuroParams& p :
       {OneEuroParams::mediapipe_landmarks(), OneEuroParams::mediapipe_world_landmarks(),
        OneEuroParams{1.0, 0.7, 2.0}}) {
    for (const double scale : {1.0, 0.001, 1.0 / 180}) {
      OneEuroFilter<3> filter(p);
      std::vector<ReferenceFilter> ref(3, ReferenceFilter{p});
      double t = 1.5;
      double largest_change = 0;
      for (int i = 0; i < 200; ++i) {
        t += step(rng);
        const Eigen::Vector3d truth(400 * std::sin(t), 250 * std::cos(2 * t), 3000 + 500 * t);
        const Eigen::Vector3d x = truth + draw3(noise, rng);
        const Eigen::Vector3d y = filter.apply(x, t, scale);
        for (int k = 0; k < 3; ++k) {
          const double want = ref[std::size_t(k)](x[k], t, scale);
          // Values up to ~3600: double rounding in the filter's few operations per step.
          EXPECT_NEAR(y[k], want, 1e-9) << "sample " << i << " coordinate " << k;
          largest_change = std::max(largest_change, std::abs(y[k] - x[k]));
        }
      }
      // The filter did filter, by far more than the tolerance (even where MediaPipe's beta on
      // unscaled values opens the cut-off almost fully).
      EXPECT_GT(largest_change, 0.01);
    }
  }
}

/// MediaPipe's comments give the smoothing factors of its presets at 30 frames/s: about 0.01
/// for landmarks at rest (min cut-off 0.05 Hz), 0.02 for world landmarks (0.1 Hz), 0.17 for
/// the derivative (1 Hz). With beta 0, the first step after a constant start moves by that
/// factor of the step.
TEST(OneEuro, MediaPipeSmoothingFactorsAtThirtyFramesPerSecond) {
  const auto first_step = [](OneEuroParams p) {
    p.beta = 0;
    OneEuroFilter<1> f(p);
    f.apply(Eigen::Matrix<double, 1, 1>(0.0), 0.0);
    return f.apply(Eigen::Matrix<double, 1, 1>(1.0), 1.0 / 30)[0];
  };
  EXPECT_NEAR(first_step(OneEuroParams::mediapipe_landmarks()), 0.0104, 5e-5);
  EXPECT_NEAR(first_step(OneEuroParams::mediapipe_world_landmarks()), 0.0205, 5e-5);
  EXPECT_NEAR(first_step(OneEuroParams{1.0, 0.0, 1.0}), 0.173, 5e-4);
}

/// A step from 0 to 1 at fixed steps Te: with beta 0 the output is the exponential
/// 1 - (1 - alpha)^k; with beta > 0 it rises faster, never overshoots, and settles on 1.
TEST(OneEuro, StepResponse) {
  const double te = 0.1, fc = 1.0;
  const double alpha = 1.0 / (1.0 + 1.0 / (2 * EIGEN_PI * fc) / te);
  OneEuroFilter<1> plain(OneEuroParams{fc, 0.0, 1.0}), fast(OneEuroParams{fc, 5.0, 1.0});
  using V = Eigen::Matrix<double, 1, 1>;
  EXPECT_EQ(plain.apply(V(0.0), 0.0)[0], 0.0);
  EXPECT_EQ(fast.apply(V(0.0), 0.0)[0], 0.0);
  double previous = 0;
  for (int k = 1; k <= 60; ++k) {
    const double y = plain.apply(V(1.0), k * te)[0];
    const double y_fast = fast.apply(V(1.0), k * te)[0];
    EXPECT_NEAR(y, 1 - std::pow(1 - alpha, k), 1e-12) << k;
    if (k <= 5) {
      EXPECT_GT(y_fast, y + 0.05) << k;  // the speed opens the cut-off
    }
    EXPECT_GE(y_fast, previous) << k;  // monotone
    EXPECT_LE(y_fast, 1.0) << k;       // no overshoot
    previous = y_fast;
  }
  EXPECT_NEAR(previous, 1.0, 1e-6);
}

/// A constant signal comes out unchanged, at any times and parameters.
TEST(OneEuro, ConstantSignalIsUnchanged) {
  OneEuroFilter<3> f(OneEuroParams::mediapipe_landmarks());
  const Eigen::Vector3d x(-120.5, 7.25, 4000);
  double t = 0;
  for (int i = 0; i < 50; ++i) {
    t += 0.01 + 0.01 * (i % 7);
    EXPECT_EQ(f.apply(x, t, 1.0 / 300), x);
  }
}

/// A NaN sample and a time that does not increase are returned as they are and leave the
/// filter as it was: the outputs after them equal those of a filter that never saw them.
TEST(OneEuro, UnusableSamplesDoNotReachLaterOutputs) {
  const OneEuroParams p{0.5, 2.0, 1.0};
  OneEuroFilter<3> f(p), clean(p);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 10);
  for (int i = 0; i < 40; ++i) {
    const double t = 0.1 * i;
    const Eigen::Vector3d x = Eigen::Vector3d(100 * t, 0, 2000) + draw3(noise, rng);
    if (i == 10) {
      const Eigen::Vector3d bad(1, kNaN, 3);
      const Eigen::Vector3d y = f.apply(bad, t - 0.05);
      EXPECT_EQ(y[0], 1);
      EXPECT_TRUE(std::isnan(y[1]));
      EXPECT_EQ(y[2], 3);
      // Infinity, a NaN time, the same time again and an earlier one.
      EXPECT_EQ(f.apply(Eigen::Vector3d(INFINITY, 0, 0), t - 0.04)[0], INFINITY);
      EXPECT_EQ(f.apply(x, kNaN), x);
    }
    const Eigen::Vector3d y = f.apply(x, t), want = clean.apply(x, t);
    EXPECT_TRUE(y.allFinite()) << i;
    EXPECT_EQ(y, want) << i;
    if (i == 20) {
      EXPECT_EQ(f.apply(x + Eigen::Vector3d::Constant(50), t), x + Eigen::Vector3d::Constant(50));
      EXPECT_EQ(f.apply(x, t - 1.0), x);
    }
  }
}

/// After reset() the next sample is returned as it is, and the filter goes on as a new one.
TEST(OneEuro, Reset) {
  const OneEuroParams p{0.3, 1.0, 1.0};
  OneEuroFilter<3> f(p);
  for (int i = 0; i < 10; ++i) f.apply(Eigen::Vector3d::Constant(10.0 * i), 0.1 * i);
  EXPECT_TRUE(f.started());
  f.reset();
  EXPECT_FALSE(f.started());
  OneEuroFilter<3> fresh(p);
  // Earlier times are fine after a reset.
  for (int i = 0; i < 10; ++i) {
    const Eigen::Vector3d x(5.0 * i * i, -3.0 * i, 7);
    EXPECT_EQ(f.apply(x, 0.05 * i), fresh.apply(x, 0.05 * i)) << i;
    if (i == 0) {
      EXPECT_EQ(f.apply(x, 0.0), x);
    }
  }
}

/// Values in another unit with the value scale that undoes it give the same filtering: the
/// parameters hold in the scaled unit.
TEST(OneEuro, ValueScaleMakesTheUnitIrrelevant) {
  const OneEuroParams p = OneEuroParams::mediapipe_world_landmarks();
  OneEuroFilter<3> metres(p), millimetres(p);
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0, 0.01);
  for (int i = 0; i < 100; ++i) {
    const double t = i / 30.0;
    const Eigen::Vector3d x = Eigen::Vector3d(std::sin(3 * t), 0.2 * t, 3) + draw3(noise, rng);
    const Eigen::Vector3d a = metres.apply(x, t), b = millimetres.apply(1000 * x, t, 0.001);
    EXPECT_LT((1000 * a - b).norm(), 1e-9) << i;
  }
}

TEST(OneEuro, BadParametersAndScalesThrow) {
  EXPECT_THROW(OneEuroFilter<1>(OneEuroParams{0.0, 1.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(OneEuroFilter<1>(OneEuroParams{1.0, -1.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(OneEuroFilter<1>(OneEuroParams{1.0, 1.0, kNaN}), std::invalid_argument);
  EXPECT_THROW(OneEuroFilter<1>(OneEuroParams{INFINITY, 1.0, 1.0}), std::invalid_argument);
  OneEuroFilter<1> f;
  EXPECT_THROW(f.apply(Eigen::Matrix<double, 1, 1>(1.0), 0.0, 0.0), std::invalid_argument);
  EXPECT_THROW(f.apply(Eigen::Matrix<double, 1, 1>(1.0), 0.0, kNaN), std::invalid_argument);
  EXPECT_THROW(PointSetFilter(OneEuroParams{}, -1.0), std::invalid_argument);
  PoseFilterOptions o;
  o.value_scale = 0;
  EXPECT_THROW(PoseFilter{o}, std::invalid_argument);
}

/// A noisy walking skeleton of 5 points.
Eigen::Matrix3Xd walking_points(double t, std::mt19937& rng, double sigma) {
  std::normal_distribution<double> noise(0, sigma);
  Eigen::Matrix3Xd p(3, 5);
  p << 0, -150, 150, -200, 200,  //
      -800, 0, 0, 900, 900,      //
      0, 0, 0, 30, -30;
  p.colwise() += Eigen::Vector3d(1200 * t, 0, 3000 + 300 * std::sin(t));
  for (Eigen::Index j = 0; j < p.size(); ++j) p.data()[j] += noise(rng);
  return p;
}

/// A point set scaled by its extent (MediaPipe's object scale, the mean of the box's width and
/// height): each coordinate equals the reference with s = value_scale / extent, and the whole
/// set k times larger comes out k times larger (the filter does not depend on the distance).
TEST(PointSetFilter, ScaledByTheSetsExtent) {
  const OneEuroParams p = OneEuroParams::mediapipe_landmarks();
  PointSetFilter f(p, 1.0, true), larger(p, 1.0, true);
  std::vector<ReferenceFilter> ref(15, ReferenceFilter{p});
  std::mt19937 rng(5);
  for (int i = 0; i < 60; ++i) {
    const double t = 0.1 * i;
    Eigen::Matrix3Xd x = walking_points(t, rng, 8);
    // On one frame point 3 (the leftmost) is NaN: the extent is the other points'.
    const bool hole = i == 30;
    Eigen::Matrix3Xd finite = x;
    if (hole) finite.col(3) = finite.col(0);  // leaves the box of the others
    if (hole) x(1, 3) = kNaN;
    const double extent = ((finite.row(0).maxCoeff() - finite.row(0).minCoeff()) +
                           (finite.row(1).maxCoeff() - finite.row(1).minCoeff())) /
                          2;
    const Eigen::Matrix3Xd y = f.apply(x, t);
    for (int j = 0; j < 5; ++j) {
      if (hole && j == 3) {
        EXPECT_TRUE(std::isnan(y(1, 3)));
        continue;
      }
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(y(k, j), ref[std::size_t(3 * j + k)](x(k, j), t, 1 / extent), 1e-9);
      }
    }
    const Eigen::Matrix3Xd y_larger = larger.apply(2.5 * x, t);
    if (!hole) {
      EXPECT_LT((y_larger - 2.5 * y).cwiseAbs().maxCoeff(), 1e-9) << i;
    }
  }
}

/// A point that is not finite comes back as it is and the others are filtered as before; a set
/// without extent comes back as it is; a set of another size starts again.
TEST(PointSetFilter, BadPointsDegenerateSetsAndNewSizes) {
  const OneEuroParams p{0.5, 1.0, 1.0};
  PointSetFilter f(p, 0.001), clean(p, 0.001);
  std::mt19937 rng(9), rng2(9);
  for (int i = 0; i < 30; ++i) {
    const double t = 0.1 * i;
    Eigen::Matrix3Xd x = walking_points(t, rng, 5);
    const Eigen::Matrix3Xd want = clean.apply(walking_points(t, rng2, 5), t);
    if (i == 12) {
      Eigen::Matrix3Xd bad = x;
      bad(2, 3) = kNaN;
      const Eigen::Matrix3Xd y = f.apply(bad, t);
      EXPECT_TRUE(std::isnan(y(2, 3)));
      EXPECT_EQ(y(0, 3), bad(0, 3));
      EXPECT_EQ(Eigen::Matrix3Xd(y.leftCols(3)), Eigen::Matrix3Xd(want.leftCols(3)));
      EXPECT_EQ(y.col(4), want.col(4));
      continue;  // point 3 missed this sample; the clean filter saw it
    }
    const Eigen::Matrix3Xd y = f.apply(x, t);
    EXPECT_TRUE(y.allFinite()) << i;
    if (i < 12) {
      EXPECT_EQ(y, want) << i;
    } else {  // only point 3 differs from the clean filter's after its missed sample
      EXPECT_EQ(Eigen::Matrix3Xd(y.leftCols(3)), Eigen::Matrix3Xd(want.leftCols(3))) << i;
      EXPECT_EQ(y.col(4), want.col(4)) << i;
      EXPECT_NE(y.col(3), want.col(3)) << i;
    }
  }
  PointSetFilter extent(p, 1.0, true);
  const Eigen::Matrix3Xd one_place = Eigen::Matrix3Xd::Constant(3, 4, 7.0);
  extent.apply(one_place, 0.0);
  EXPECT_EQ(extent.size(), 0);  // no extent: not filtered, nothing kept
  const Eigen::Matrix3Xd moved = Eigen::Matrix3Xd::Constant(3, 4, 8.0);
  EXPECT_EQ(extent.apply(moved, 0.1), moved);
  EXPECT_EQ(f.size(), 5);
  Eigen::Matrix3Xd three(3, 3);
  three << 1, 2, 3, 4, 5, 6, 7, 8, 9;
  EXPECT_EQ(f.apply(three, 100.0), three);  // a new set: its first sample
  EXPECT_EQ(f.size(), 3);
}

/// The pose filter moves a rigid body (the joints translating with the root) without changing
/// its shape, smooths the root's noise, and leaves a pose with a NaN root as it is.
TEST(PoseFilter, RigidMotionKeepsTheShapeAndTheRootIsSmoothed) {
  PoseFilterOptions options;
  // A slow cut-off (alpha 0.16 at 10 frames/s) that the root's noise does not open: its
  // frame-to-frame jitter drops to about alpha / sqrt(2 - alpha) = 0.12 of the raw one.
  options.root = OneEuroParams{0.3, 0.0, 1.0};
  PoseFilter f(options);
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0, 40);  // mm, depth-like noise of a monocular root
  const Eigen::Matrix3Xd shape = walking_points(0, rng, 0).colwise() - Eigen::Vector3d(0, 0, 3000);
  double raw_jitter = 0, filtered_jitter = 0;
  Eigen::Vector3d last_raw = Eigen::Vector3d::Zero(), last_filtered = last_raw;
  for (int i = 0; i < 100; ++i) {
    const double t = i / 10.0;
    const Eigen::Vector3d truth(0, 0, 4000);
    Eigen::Vector3d root = truth + draw3(noise, rng);
    const Eigen::Vector3d raw = root;
    Eigen::Matrix3Xd joints = shape.colwise() + root;
    f.apply(root, joints, t);
    // The shape around the root is constant, so the filtered offsets are exactly it.
    EXPECT_LT(((joints.colwise() - root) - shape).cwiseAbs().maxCoeff(), 1e-9) << i;
    if (i > 20) {
      raw_jitter += (raw - last_raw).norm();
      filtered_jitter += (root - last_filtered).norm();
    }
    last_raw = raw;
    last_filtered = root;
  }
  EXPECT_LT(filtered_jitter, 0.2 * raw_jitter);
  Eigen::Vector3d nan_root(kNaN, 0, 0);
  Eigen::Matrix3Xd joints = shape;
  f.apply(nan_root, joints, 20.0);
  EXPECT_TRUE(std::isnan(nan_root.x()));
  EXPECT_EQ(joints, shape);
}

}  // namespace
}  // namespace fishproj
