// Batch projection (fishproj/camera/batch.hpp) against the scalar models, point by point, and
// the vectorisable atan2 / sin / cos (detail/simd_math.hpp) against std.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fishproj/fishproj.hpp>
#include <iostream>
#include <limits>
#include <random>
#include <vector>

#include "lenses.hpp"

namespace {

using Eigen::Index;

/// Distance in units in the last place between two finite values of the same type.
template <class T>
double ulp_distance(T a, T b) {
  using I = std::conditional_t<sizeof(T) == 4, std::int32_t, std::int64_t>;
  if (a == b) return 0;  // +0 and -0 too
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b) ? 0 : INFINITY;
  const auto ordered = [](T v) {
    I i;
    std::memcpy(&i, &v, sizeof(v));
    return i < 0 ? std::numeric_limits<I>::min() - i : i;
  };
  const I ia = ordered(a), ib = ordered(b);
  using U = std::make_unsigned_t<I>;
  return double(ia > ib ? U(ia) - U(ib) : U(ib) - U(ia));
}

// ---------------------------------------------------------------------------------------------
// atan2, sin, cos on packs.

template <class T>
class SimdMath : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
TYPED_TEST_SUITE(SimdMath, Scalars);

/// Values over the whole range: every power of two from the smallest normal to the largest
/// finite value times random mantissas, both signs, plus zeros, infinities and NaN.
template <class T>
std::vector<T> full_range(int per_binade, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<T> mantissa(T(1), T(2));
  std::vector<T> v = {T(0),
                      T(-0.0),
                      std::numeric_limits<T>::infinity(),
                      -std::numeric_limits<T>::infinity(),
                      std::numeric_limits<T>::quiet_NaN(),
                      std::numeric_limits<T>::denorm_min(),
                      std::numeric_limits<T>::max()};
  for (int e = std::numeric_limits<T>::min_exponent - 1; e < std::numeric_limits<T>::max_exponent;
       ++e) {
    for (int i = 0; i < per_binade; ++i) {
      const T x = std::ldexp(mantissa(rng), e - 1);
      v.push_back(x);
      v.push_back(-x);
    }
  }
  return v;
}

template <class T, class F, class G>
double max_ulp_error(const std::vector<T>& xs, const F& simd_f, const G& std_f) {
  using P = fishproj::detail::simd::Pack<T>;
  constexpr int N = P::kSize;
  double worst = 0;
  for (std::size_t i = 0; i + N <= xs.size(); i += N) {
    alignas(64) T out[N];
    simd_f(P::load(&xs[i])).store(out);
    for (int k = 0; k < N; ++k) {
      const T expected = std_f(xs[i + k]);
      const double e = ulp_distance(out[k], expected);
      if (e > worst) worst = e;
      EXPECT_LE(e, 2.0) << "x = " << xs[i + k] << ": " << out[k] << " vs std " << expected;
    }
  }
  return worst;
}

TYPED_TEST(SimdMath, SinCosWithinTwoUlpsOfStdOverTheFullRange) {
  using T = TypeParam;
  using P = fishproj::detail::simd::Pack<T>;
  std::vector<T> xs = full_range<T>(64, 1);
  // Densely over the polynomial's range and around the quadrant boundaries.
  std::mt19937 rng(2);
  std::uniform_real_distribution<T> wide(-T(300), T(300));
  for (int i = 0; i < 200000; ++i) xs.push_back(wide(rng));
  for (int q = -200; q <= 200; ++q) {
    const T c = T(q * EIGEN_PI / 4);
    T x = c, y = c;
    for (int step = 0; step < 16; ++step) {
      xs.push_back(x = std::nextafter(x, T(1e9)));
      xs.push_back(y = std::nextafter(y, T(-1e9)));
    }
  }
  const double s = max_ulp_error(
      xs,
      [](const P& x) {
        P s_, c_;
        fishproj::detail::simd::sincos(x, s_, c_);
        return s_;
      },
      [](T x) { return std::sin(x); });
  const double c = max_ulp_error(
      xs,
      [](const P& x) {
        P s_, c_;
        fishproj::detail::simd::sincos(x, s_, c_);
        return c_;
      },
      [](T x) { return std::cos(x); });
  std::cout << "max ulp error vs std: sin " << s << ", cos " << c << " (" << xs.size()
            << " values)\n";
}

TYPED_TEST(SimdMath, Atan2WithinTwoUlpsOfStdOverTheFullRange) {
  using T = TypeParam;
  using P = fishproj::detail::simd::Pack<T>;
  const std::vector<T> ys = full_range<T>(2, 3);
  std::vector<T> xs = full_range<T>(2, 4);
  // Every y against a shifted copy of the x values, so that all octants and all magnitude
  // ratios (including under- and overflowing ones) meet.
  double worst = 0;
  constexpr int N = P::kSize;
  for (std::size_t shift = 0; shift < xs.size(); shift += 7) {
    for (std::size_t i = 0; i + N <= ys.size(); i += N) {
      alignas(64) T xv[N], out[N];
      for (int k = 0; k < N; ++k) xv[k] = xs[(i + k + shift) % xs.size()];
      fishproj::detail::simd::atan2(P::load(&ys[i]), P::load(xv)).store(out);
      for (int k = 0; k < N; ++k) {
        const T expected = std::atan2(ys[i + k], xv[k]);
        const double e = ulp_distance(out[k], expected);
        worst = std::max(worst, e);
        ASSERT_LE(e, 2.0) << "atan2(" << ys[i + k] << ", " << xv[k] << ") = " << out[k]
                          << " vs std " << expected;
        ASSERT_EQ(std::signbit(out[k]), std::signbit(expected));
      }
    }
  }
  std::cout << "max ulp error vs std: atan2 " << worst << "\n";
}

TYPED_TEST(SimdMath, PackSqrtIsCorrectlyRoundedEigenPacketSqrtIsNot) {
  using T = TypeParam;
  using P = fishproj::detail::simd::Pack<T>;
  std::vector<T> xs = full_range<T>(256, 5);
  double ours = 0, eigen = 0;
  constexpr int N = P::kSize;
  for (std::size_t i = 0; i + N <= xs.size(); i += N) {
    alignas(64) T a[N], b[N];
    const P x = P::load(&xs[i]);
    fishproj::detail::simd::sqrt(x).store(a);
    Eigen::internal::pstoreu(b, Eigen::internal::psqrt(x.p));
    for (int k = 0; k < N; ++k) {
      const T x_k = xs[i + k];
      if (!(x_k >= std::numeric_limits<T>::min()) || std::isinf(x_k)) continue;  // normal only
      ours = std::max(ours, ulp_distance(a[k], std::sqrt(x_k)));
      eigen = std::max(eigen, ulp_distance(b[k], std::sqrt(x_k)));
    }
  }
  EXPECT_EQ(ours, 0.0);
  std::cout << "sqrt over positive normal values, max ulp error vs std::sqrt: Pack " << ours
            << ", Eigen " << EIGEN_WORLD_VERSION << "." << EIGEN_MAJOR_VERSION << "."
            << EIGEN_MINOR_VERSION << " psqrt (packet of " << N << ", EIGEN_FAST_MATH "
            << EIGEN_FAST_MATH << ") " << eigen << "\n";
}

/// The batch kernels run on Eigen's packets of the build: with -march=native on an AVX2 or
/// AVX-512 CPU those are 256- or 512-bit wide, and every batch test of this file then tests the
/// AVX2 / AVX-512 kernels that users of such builds get. A build for baseline x86-64 runs SSE2
/// packets only, and says so here as a skip.
TEST(SimdPacks, BatchKernelsRunTheWidePacketsOfTheBuild) {
  constexpr int floats = fishproj::detail::simd::Pack<float>::kSize;
  constexpr int doubles = fishproj::detail::simd::Pack<double>::kSize;
#if defined(__AVX512F__)
  EXPECT_EQ(floats, 16);
  EXPECT_EQ(doubles, 8);
#elif defined(__AVX2__)
  EXPECT_EQ(floats, 8);
  EXPECT_EQ(doubles, 4);
#else
  GTEST_SKIP() << "built without AVX2 (packets of " << floats << " floats, " << doubles
               << " doubles): the AVX2 / AVX-512 batch kernels are tested in a -march=native "
                  "build on such a CPU";
#endif
  EXPECT_TRUE(fishproj::detail::simd::kVectorized<float>);
  EXPECT_TRUE(fishproj::detail::simd::kVectorized<double>);
}

// ---------------------------------------------------------------------------------------------
// Batch against scalar, every model, float and double.

template <class Model>
Model make_camera() {
  using T = typename Model::Scalar;
  const auto& lens = fishproj::examples::lens("mv_2p4mp_195");
  typename Model::Params p;
  p.template head<4>() << T(lens.ds[0]), T(lens.ds[1]), T(lens.ds[2]), T(lens.ds[3]);
  if constexpr (std::is_same_v<Model, fishproj::DoubleSphere<T>>) {
    p.template tail<2>() << T(lens.ds[4]), T(lens.ds[5]);
  } else if constexpr (std::is_same_v<Model, fishproj::KannalaBrandt4<T>>) {
    p.template tail<4>() << T(0.02), T(-0.004), T(0.0006), T(-0.00004);
  } else if constexpr (std::is_same_v<Model, fishproj::UnifiedCamera<T>>) {
    p[4] = T(0.6);
  } else if constexpr (std::is_same_v<Model, fishproj::ExtendedUnifiedCamera<T>>) {
    p.template tail<2>() << T(0.6), T(1.1);
  } else if constexpr (std::is_same_v<Model, fishproj::FieldOfView<T>>) {
    p[4] = T(0.93);
  } else if constexpr (std::is_same_v<Model, fishproj::PinholeRadTan<T>>) {
    p.template tail<5>() << T(-0.25), T(0.08), T(1e-3), T(-5e-4), T(0);  // k1 k2 p1 p2 k3
  } else if constexpr (std::is_same_v<Model, fishproj::Omnidirectional<T>>) {
    p.template tail<5>() << T(0.8), T(-0.1), T(0.05), T(1e-3), T(-5e-4);  // xi k1 k2 p1 p2
  }
  return Model(p);
}

/// Points over the whole sphere at scales 1e-3 .. 1e3, special points (origin, axes, NaN,
/// Inf, huge and tiny coordinates) and points at each model's domain boundary.
template <class Model>
fishproj::Points3<typename Model::Scalar> test_points(const Model& cam) {
  using T = typename Model::Scalar;
  using V = Eigen::Matrix<T, 3, 1>;
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> log_scale(-3, 3);
  std::vector<V> v;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3d d(normal(rng), normal(rng), normal(rng));
    v.push_back((d.normalized() * std::pow(10.0, log_scale(rng))).cast<T>());
  }
  const T nan = std::numeric_limits<T>::quiet_NaN(), inf = std::numeric_limits<T>::infinity();
  const T tiny = std::numeric_limits<T>::min(), eps = std::numeric_limits<T>::epsilon();
  for (const V& p : {V(0, 0, 0),
                     V(0, 0, 1),
                     V(0, 0, -1),
                     V(1, 0, 0),
                     V(0, 1, 0),
                     V(0, -1, 0),
                     V(nan, 0, 1),
                     V(0, nan, 1),
                     V(0, 0, nan),
                     V(inf, 0, 1),
                     V(0, -inf, 1),
                     V(0, 0, inf),
                     V(1e30f, 1e30f, 1e30f),
                     V(tiny, tiny, tiny),
                     V(tiny, 0, 1),
                     V(0, 0, tiny),
                     V(1, 1, 0),
                     V(1, 1, eps),
                     V(1, 1, -eps),
                     V(eps, 1, eps),
                     V(0, 1, eps),
                     V(eps, 0, -1),
                     V(-eps, eps, -1)}) {
    v.push_back(p);
  }
  // Rays at angles theta from the axis around each boundary / series switch of the models:
  // 90 deg (pinhole), the DS / UCM / omni bound acos(-w), 180 deg (EF, KB4), the on-axis series
  // threshold.
  std::vector<double> thetas = {M_PI / 2, M_PI, std::sqrt(std::sqrt(double(eps)))};
  if constexpr (std::is_same_v<Model, fishproj::DoubleSphere<T>> ||
                std::is_same_v<Model, fishproj::UnifiedCamera<T>> ||
                std::is_same_v<Model, fishproj::Omnidirectional<T>>)
    thetas.push_back(std::acos(-double(cam.projection_bound())));
  for (const double theta : thetas) {
    for (const double delta : {0.0, 1e-2, 1e-4, 1e-6, 1e-9}) {
      for (const double s : {-1.0, 1.0}) {
        const double t = theta + s * delta;
        v.push_back(V(T(std::sin(t) * 0.6), T(std::sin(t) * -0.8), T(std::cos(t))));
        v.push_back(V(T(std::sin(t) * 6), T(0), T(std::cos(t) * 10)));
      }
    }
  }
  // Around the cylinder axis (CC, EC).
  for (const double r : {1e-3, 1e-6, 1e-7, 1e-8, 1e-12, 0.0}) {
    v.push_back(V(T(r), T(1), T(r)));
    v.push_back(V(T(-r), T(-1), T(0)));
  }
  fishproj::Points3<T> points(3, Index(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) points.col(Index(i)) = v[i];
  return points;
}

/// Pixels: the projections of valid points, a wide box around the image (outside every
/// domain too), NaN and Inf, and the unprojection domain boundaries of DS, EF, CC and EC.
template <class Model>
fishproj::Points2<typename Model::Scalar> test_pixels(const Model& cam) {
  using T = typename Model::Scalar;
  using V = Eigen::Matrix<T, 2, 1>;
  const auto& p = cam.params();
  std::vector<V> v;
  const auto points = test_points(cam);
  for (Index i = 0; i < points.cols(); ++i) {
    V uv;
    if (cam.project(points.col(i), uv)) v.push_back(uv);
  }
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> box(-6, 6);
  for (int i = 0; i < 2000; ++i) {
    v.push_back(V(T(p[2] + p[0] * box(rng)), T(p[3] + p[1] * box(rng))));
  }
  const T nan = std::numeric_limits<T>::quiet_NaN(), inf = std::numeric_limits<T>::infinity();
  for (const V& uv : {V(nan, 0), V(0, nan), V(inf, 0), V(0, -inf), V(p[2], p[3])}) {
    v.push_back(uv);
  }
  // Normalised radii / angles at the boundaries: DS and UCM r^2 = 1 / (2 alpha - 1), EUCM
  // r^2 = 1 / (beta (2 alpha - 1)), pi (EF, KB4, FOV's w r_d,
  // CC azimuth), pi / 2 (EC elevation), and the series thresholds.
  std::vector<double> radii = {M_PI, M_PI / 2,
                               std::sqrt(std::sqrt(double(std::numeric_limits<T>::epsilon())))};
  if constexpr (std::is_same_v<Model, fishproj::DoubleSphere<T>>) {
    if (p[5] > T(0.5)) radii.push_back(1 / std::sqrt(2 * double(p[5]) - 1));
  } else if constexpr (std::is_same_v<Model, fishproj::UnifiedCamera<T>>) {
    if (p[4] > T(0.5)) radii.push_back(1 / std::sqrt(2 * double(p[4]) - 1));
  } else if constexpr (std::is_same_v<Model, fishproj::ExtendedUnifiedCamera<T>>) {
    if (p[4] > T(0.5)) radii.push_back(1 / std::sqrt(double(p[5]) * (2 * double(p[4]) - 1)));
  } else if constexpr (std::is_same_v<Model, fishproj::FieldOfView<T>>) {
    radii.push_back(M_PI / double(p[4]));
  }
  for (const double r : radii) {
    for (const double delta : {0.0, 1e-3, 1e-5, 1e-7, 1e-10}) {
      for (const double s : {-1.0, 1.0}) {
        const double m = r * (1 + s * delta);
        v.push_back(V(T(p[2] + p[0] * m), T(p[3])));
        v.push_back(V(T(p[2]), T(p[3] - p[1] * m)));
        v.push_back(V(T(p[2] + p[0] * m * 0.6), T(p[3] + p[1] * m * 0.8)));
      }
    }
  }
  fishproj::Points2<T> pixels(2, Index(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) pixels.col(Index(i)) = v[i];
  return pixels;
}

/// Largest difference between a and b in ulps of `scale` (the magnitude of the result: a
/// pixel coordinate's error is measured against fx and |u|, a Jacobian's against its largest
/// entry), so that values near zero do not count as huge relative errors.
template <class A, class B>
double scaled_ulps(const A& a, const B& b, double scale) {
  using T = typename A::Scalar;
  const double s = std::max(scale, a.cwiseAbs().maxCoeff() * 1.0);
  return (a - b).cwiseAbs().maxCoeff() / (s * std::numeric_limits<T>::epsilon());
}

template <class Model>
class Batch : public ::testing::Test {};
using Models = ::testing::Types<
    fishproj::Pinhole<float>, fishproj::Pinhole<double>, fishproj::Equidistant<float>,
    fishproj::Equidistant<double>, fishproj::DoubleSphere<float>, fishproj::DoubleSphere<double>,
    fishproj::CentralCylindrical<float>, fishproj::CentralCylindrical<double>,
    fishproj::EquidistantCylindrical<float>, fishproj::EquidistantCylindrical<double>,
    fishproj::KannalaBrandt4<float>, fishproj::KannalaBrandt4<double>,
    fishproj::UnifiedCamera<float>, fishproj::UnifiedCamera<double>,
    fishproj::ExtendedUnifiedCamera<float>, fishproj::ExtendedUnifiedCamera<double>,
    fishproj::FieldOfView<float>, fishproj::FieldOfView<double>, fishproj::PinholeRadTan<float>,
    fishproj::PinholeRadTan<double>, fishproj::Omnidirectional<float>,
    fishproj::Omnidirectional<double>>;
TYPED_TEST_SUITE(Batch, Models);

// Tolerances: the kernels repeat the scalar operations, so DS and PH agree to the bit; the
// other models call atan2 / sin / cos, which are within 1 ulp of std's, and that ulp is
// scaled by at most a few roundings on the way to the pixel or the ray: 8 ulps of the
// result's magnitude. Jacobians: the closed forms subtract nearly equal terms near the
// on-axis series switch (EF, KB4: (z / d^2 - theta / rho) / rho^2), which amplifies the 1-ulp
// difference of theta; measured against the Jacobian's largest entry it stays below 16 ulps,
// except for KB4's unprojection, whose Newton-solved theta enters such a difference too (64).
constexpr double kValueUlps = 8;
template <class Model>
constexpr double kJacobianUlps = Model::kNumParams == 8 ? 64 : 16;

/// project_points of `cam` against its project(), point by point.
template <class Model>
void expect_project_equals_scalar(const Model& cam,
                                  const fishproj::Points3<typename Model::Scalar>& points) {
  using T = typename Model::Scalar;
  const Index n = points.cols();
  fishproj::Points2<T> uv(2, n), d_uv_d_point;
  fishproj::ValidMask valid(n), valid_j(n);
  fishproj::Points2<T> uv_j(2, n);
  const Index count = fishproj::project_points(cam, points, uv, valid);
  fishproj::project_points(cam, points, uv_j, valid_j, &d_uv_d_point);
  ASSERT_EQ(d_uv_d_point.cols(), 3 * n);
  EXPECT_EQ(count, valid.count());
  Index n_valid = 0;
  for (Index i = 0; i < n; ++i) {
    Eigen::Matrix<T, 2, 1> expected;
    Eigen::Matrix<T, 2, 3> j;
    const bool ok = cam.project(points.col(i), expected, &j);
    ASSERT_EQ(valid[i], ok) << "point " << points.col(i).transpose();
    ASSERT_EQ(valid_j[i], ok) << "point " << points.col(i).transpose();
    if (!ok) continue;
    if (!expected.allFinite()) {
      // The scalar model flags a few extreme inputs valid while its output overflows or
      // underflows to NaN (e.g. EF at (FLT_MIN, FLT_MIN, FLT_MIN), DS at 1e30 in float); the
      // batch repeats the same arithmetic and must give the same non-finite output.
      EXPECT_FALSE(uv.col(i).allFinite()) << points.col(i).transpose();
      continue;
    }
    ++n_valid;
    const double scale = cam.params()[0];
    EXPECT_LE(scaled_ulps(uv.col(i), expected, scale), kValueUlps) << points.col(i).transpose();
    EXPECT_EQ(uv_j.col(i), uv.col(i));
    if (j.allFinite()) {
      const auto jb = d_uv_d_point.template middleCols<3>(3 * i);
      EXPECT_LE(scaled_ulps(jb, j, j.cwiseAbs().maxCoeff()), kJacobianUlps<Model>)
          << "point " << points.col(i).transpose() << "\nbatch\n"
          << jb << "\nscalar\n"
          << j;
    }
  }
  EXPECT_GT(n_valid, n / 3);
}

/// unproject_points of `cam` against its unproject(), pixel by pixel.
template <class Model>
void expect_unproject_equals_scalar(const Model& cam,
                                    const fishproj::Points2<typename Model::Scalar>& pixels) {
  using T = typename Model::Scalar;
  const Index n = pixels.cols();
  fishproj::Points3<T> rays(2 + 1, n), rays_j(3, n), d_ray_d_uv;
  fishproj::ValidMask valid(n), valid_j(n);
  fishproj::unproject_points(cam, pixels, rays, valid);
  fishproj::unproject_points(cam, pixels, rays_j, valid_j, &d_ray_d_uv);
  Index n_valid = 0;
  for (Index i = 0; i < n; ++i) {
    Eigen::Matrix<T, 3, 1> expected;
    Eigen::Matrix<T, 3, 2> j;
    const bool ok = cam.unproject(pixels.col(i), expected, &j);
    ASSERT_EQ(valid[i], ok) << "pixel " << pixels.col(i).transpose();
    ASSERT_EQ(valid_j[i], ok);
    if (!ok) continue;
    ++n_valid;
    ASSERT_TRUE(expected.allFinite()) << pixels.col(i).transpose();
    EXPECT_LE(scaled_ulps(rays.col(i), expected, 1.0), kValueUlps) << pixels.col(i).transpose();
    EXPECT_NEAR(rays.col(i).norm(), 1.0, 8 * std::numeric_limits<T>::epsilon());
    EXPECT_EQ(rays_j.col(i), rays.col(i));
    if (j.allFinite()) {
      const auto jb = d_ray_d_uv.template middleCols<2>(2 * i);
      EXPECT_LE(scaled_ulps(jb, j, j.cwiseAbs().maxCoeff()), kJacobianUlps<Model>)
          << "pixel " << pixels.col(i).transpose() << "\nbatch\n"
          << jb << "\nscalar\n"
          << j;
    }
  }
  EXPECT_GT(n_valid, n / 3);
}

TYPED_TEST(Batch, ProjectEqualsScalarPointByPoint) {
  const TypeParam cam = make_camera<TypeParam>();
  expect_project_equals_scalar(cam, test_points(cam));
}

TYPED_TEST(Batch, UnprojectEqualsScalarPointByPoint) {
  const TypeParam cam = make_camera<TypeParam>();
  expect_unproject_equals_scalar(cam, test_pixels(cam));
}

TYPED_TEST(Batch, FloatAndDoubleRunASimdKernel) {
  // Every model has a SIMD kernel; where Eigen vectorises T, the batch functions use it.
  EXPECT_EQ(fishproj::detail::kSimdModel<TypeParam>,
            fishproj::detail::simd::kVectorized<typename TypeParam::Scalar>);
}

/// The radial-tangential models with a strong barrel distortion whose radial map folds back
/// (slope 1 + 3 k1 r^2 + 5 k2 r^4 zero at r^2 = 0.901 for PinholeRadTan and 1.06 for
/// Omnidirectional): points and pixels around the fold, where validity ends.
template <class Model>
Model folding_camera() {
  using T = typename Model::Scalar;
  typename Model::Params p;
  if constexpr (std::is_same_v<Model, fishproj::PinholeRadTan<T>>) {
    p << T(600), T(610), T(640), T(400), T(-0.4), T(0.02), T(2e-3), T(-1e-3), T(0);
  } else {
    p << T(600), T(610), T(640), T(400), T(1.2), T(-0.35), T(0.02), T(2e-3), T(-1e-3);
  }
  return Model(p);
}

template <class Model>
class BatchFold : public ::testing::Test {};
using FoldingModels =
    ::testing::Types<fishproj::PinholeRadTan<float>, fishproj::PinholeRadTan<double>,
                     fishproj::Omnidirectional<float>, fishproj::Omnidirectional<double>>;
TYPED_TEST_SUITE(BatchFold, FoldingModels);

TYPED_TEST(BatchFold, ValidityAroundTheFoldEqualsScalar) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  const Model cam = folding_camera<Model>();
  const auto dist = cam.distortion();
  // The fold: the first r^2 where the slope of r -> r R(r^2) reaches zero.
  double fold_r2 = 0;
  while (double(dist.slope(T(fold_r2))) > 0 && fold_r2 < 100) fold_r2 += 1e-4;
  ASSERT_LT(fold_r2, 100);
  // Points whose normalised radius (x / z or x / (z + xi d)) is around the fold, and pixels
  // around the fold's image radius, both along three azimuths.
  std::vector<Eigen::Matrix<T, 3, 1>> points;
  std::vector<Eigen::Matrix<T, 2, 1>> pixels;
  Eigen::Matrix<T, 2, 1> fold_uv;
  for (const double rel : {0.5, 0.9, 0.99, 0.999, 0.9999, 1.0, 1.0001, 1.001, 1.01, 1.1, 2.0}) {
    const double r = std::sqrt(fold_r2) * rel;
    for (const double phi : {0.0, 1.0, 2.5}) {
      const double x = r * std::cos(phi), y = r * std::sin(phi);
      if constexpr (std::is_same_v<Model, fishproj::PinholeRadTan<T>>) {
        points.emplace_back(T(x), T(y), T(1));
      } else {
        // (x, y) = P / (z + xi |P|) on the unit sphere: the lift of Omnidirectional::unproject.
        const double xi = double(cam.params()[4]), r2 = x * x + y * y;
        const double f = (xi + std::sqrt(1 + (1 - xi * xi) * r2)) / (1 + r2);
        points.emplace_back(T(f * x), T(f * y), T(f - xi));
      }
      const Eigen::Matrix<T, 2, 1> m =
          dist.distort(Eigen::Matrix<T, 2, 1>(T(x), T(y)) * T(1.0 / rel));
      for (const double s : {0.98, 0.999, 1.0, 1.001, 1.02}) {
        fold_uv << cam.params()[2] + cam.params()[0] * T(double(m[0]) * rel * s),
            cam.params()[3] + cam.params()[1] * T(double(m[1]) * rel * s);
        pixels.push_back(fold_uv);
      }
    }
  }
  fishproj::Points3<T> p3(3, Index(points.size()));
  for (std::size_t i = 0; i < points.size(); ++i) p3.col(Index(i)) = points[i];
  fishproj::Points2<T> p2(2, Index(pixels.size()));
  for (std::size_t i = 0; i < pixels.size(); ++i) p2.col(Index(i)) = pixels[i];
  fishproj::ValidMask valid(p3.cols());
  fishproj::Points2<T> uv(2, p3.cols());
  const Index n_valid = fishproj::project_points(cam, p3, uv, valid);
  // Both sides of the fold are there.
  EXPECT_GT(n_valid, 0);
  EXPECT_LT(n_valid, p3.cols());
  expect_project_equals_scalar(cam, p3);
  expect_unproject_equals_scalar(cam, p2);
}

TYPED_TEST(Batch, EveryBatchSizeAndStridedViewsAndThreadsGiveTheSameResult) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  const Model cam = make_camera<Model>();
  const fishproj::Points3<T> all = test_points(cam);
  // Sizes around the packet width (tails of every length) and one large batch.
  for (const Index n :
       {Index(1), Index(3), Index(7), Index(16), Index(17), Index(31), Index(33), all.cols()}) {
    const auto points = all.leftCols(n);
    fishproj::Points2<T> uv(2, n);
    fishproj::ValidMask valid(n);
    fishproj::project_points(cam, points, uv, valid);
    // Input with outer stride 4, output into a block of a larger matrix.
    Eigen::Matrix<T, 4, Eigen::Dynamic> padded(4, n);
    padded.template topRows<3>() = points;
    padded.row(3).setConstant(T(-7));
    Eigen::Matrix<T, 3, Eigen::Dynamic> uv_big(3, n);
    fishproj::ValidMask valid_s(n);
    fishproj::project_points(cam, padded.template topRows<3>(), uv_big.template topRows<2>(),
                             valid_s);
    // Several threads, small chunks.
    fishproj::Points2<T> uv_t(2, n);
    fishproj::ValidMask valid_t(n);
    fishproj::project_points(cam, points, uv_t, valid_t, fishproj::Parallel{3, 5});
    for (Index i = 0; i < n; ++i) {
      ASSERT_EQ(valid_s[i], valid[i]);
      ASSERT_EQ(valid_t[i], valid[i]);
      if (!valid[i] || !uv.col(i).allFinite()) continue;
      EXPECT_EQ(uv_big.template topRows<2>().col(i), uv.col(i));
      EXPECT_EQ(uv_t.col(i), uv.col(i));
    }
  }
}

TYPED_TEST(Batch, AnyCameraDispatchesToTheModel) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  const Model cam = make_camera<Model>();
  const fishproj::AnyCamera<T> any(cam);
  const fishproj::Points3<T> points = test_points(cam);
  const Index n = points.cols();
  fishproj::Points2<T> uv(2, n), uv_any(2, n);
  fishproj::ValidMask valid(n), valid_any(n);
  fishproj::project_points(cam, points, uv, valid);
  fishproj::project_points(any, points, uv_any, valid_any);
  EXPECT_TRUE((valid == valid_any).all());
  // The same kernel runs behind the variant, so the pixels are equal to the bit (where the
  // model's output overflows to a non-finite value, both are non-finite).
  Index compared = 0;
  for (Index i = 0; i < n; ++i) {
    if (!valid[i]) continue;
    if (!uv.col(i).allFinite()) {
      EXPECT_FALSE(uv_any.col(i).allFinite()) << points.col(i).transpose();
      continue;
    }
    EXPECT_EQ(uv.col(i), uv_any.col(i)) << points.col(i).transpose();
    ++compared;
  }
  EXPECT_GT(compared, n / 3);
  fishproj::Points3<T> rays(3, n), rays_any(3, n);
  fishproj::unproject_points(cam, uv, rays, valid);
  fishproj::unproject_points(any, uv, rays_any, valid_any);
  EXPECT_TRUE((valid == valid_any).all());
  for (Index i = 0; i < n; ++i) {
    if (valid[i]) {
      EXPECT_EQ(rays.col(i), rays_any.col(i));
    }
  }
}

TYPED_TEST(Batch, InvalidParametersMakeEveryPointInvalid) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  Model cam = make_camera<Model>();
  cam.params()[0] = T(-1);  // fx <= 0
  const fishproj::Points3<T> points = test_points(cam);
  fishproj::Points2<T> uv(2, points.cols());
  fishproj::ValidMask valid(points.cols());
  EXPECT_EQ(fishproj::project_points(cam, points, uv, valid), 0);
  EXPECT_FALSE(valid.any());
  fishproj::Points3<T> rays(3, points.cols());
  EXPECT_EQ(fishproj::unproject_points(cam, uv, rays, valid), 0);
  EXPECT_FALSE(valid.any());
}

TEST(BatchApi, SizeMismatchThrowsAndEmptyBatchIsFine) {
  const auto cam = fishproj::examples::lens("mv_2p4mp_195").camera<float>();
  Eigen::Matrix3Xf points = Eigen::Matrix3Xf::Random(3, 10);
  Eigen::Matrix2Xf uv(2, 9);
  fishproj::ValidMask valid(10);
  EXPECT_THROW(fishproj::project_points(cam, points, uv, valid), std::invalid_argument);
  uv.resize(2, 10);
  valid.resize(11);
  EXPECT_THROW(fishproj::project_points(cam, points, uv, valid), std::invalid_argument);
  Eigen::Matrix3Xf rays(3, 10);
  EXPECT_THROW(fishproj::unproject_points(cam, uv, rays, valid), std::invalid_argument);
  Eigen::Matrix3Xf none(3, 0);
  Eigen::Matrix2Xf uv0(2, 0);
  fishproj::ValidMask valid0(0);
  EXPECT_EQ(fishproj::project_points(cam, none, uv0, valid0), 0);
}

TEST(BatchApi, JacobiansIntoAMapOfTheCallersMemory) {
  // The Python module hands its numpy arrays to the kernels as Maps: the Jacobians land in
  // place, equal to the scalar model's; a Map of another size is an error, never overrun.
  using Model = fishproj::DoubleSphere<double>;
  const Model cam = fishproj::examples::lens("mv_2p4mp_195").camera<double>();
  const fishproj::Points3<double> points = test_points(cam);
  const Index n = points.cols();
  std::vector<double> memory(std::size_t(6 * n + 7), -7.0);  // room for long_map below
  Eigen::Map<fishproj::Points2<double>> d_uv_d_point(memory.data(), 2, 3 * n);
  fishproj::Points2<double> uv(2, n);
  fishproj::ValidMask valid(n);
  fishproj::project_points(cam, points, uv, valid, &d_uv_d_point);
  const auto untouched_tail = [&] {
    return std::all_of(memory.begin() + 6 * n, memory.end(), [](double v) { return v == -7.0; });
  };
  EXPECT_TRUE(untouched_tail());
  Eigen::Map<fishproj::Points3<double>> d_ray_d_uv(memory.data(), 3, 2 * n);
  fishproj::Points3<double> rays(3, n);
  fishproj::ValidMask valid_rays(n);
  const fishproj::Points2<double> pixels = uv;
  Index compared = 0;
  for (Index i = 0; i < n; ++i) {
    Eigen::Vector2d expected;
    Eigen::Matrix<double, 2, 3> j;
    if (!valid[i] || !cam.project(points.col(i), expected, &j) || !j.allFinite()) continue;
    EXPECT_LE(scaled_ulps(d_uv_d_point.middleCols<3>(3 * i), j, j.cwiseAbs().maxCoeff()),
              kJacobianUlps<Model>)
        << points.col(i).transpose();
    ++compared;
  }
  EXPECT_GT(compared, n / 3);
  fishproj::unproject_points(cam, pixels, rays, valid_rays, &d_ray_d_uv);
  compared = 0;
  for (Index i = 0; i < n; ++i) {
    Eigen::Vector3d expected;
    Eigen::Matrix<double, 3, 2> j;
    if (!valid[i] || !valid_rays[i] || !pixels.col(i).allFinite()) continue;
    if (!cam.unproject(pixels.col(i), expected, &j) || !j.allFinite()) continue;
    EXPECT_LE(scaled_ulps(d_ray_d_uv.middleCols<2>(2 * i), j, j.cwiseAbs().maxCoeff()),
              kJacobianUlps<Model>)
        << pixels.col(i).transpose();
    ++compared;
  }
  EXPECT_GT(compared, n / 3);
  EXPECT_TRUE(untouched_tail());
  Eigen::Map<fishproj::Points2<double>> short_map(memory.data(), 2, 3 * n - 3);
  EXPECT_THROW(fishproj::project_points(cam, points, uv, valid, &short_map), std::invalid_argument);
  Eigen::Map<fishproj::Points3<double>> long_map(memory.data(), 3, 2 * n + 2);
  EXPECT_THROW(fishproj::unproject_points(cam, pixels, rays, valid_rays, &long_map),
               std::invalid_argument);
}

TEST(BatchApi, ModelsWithoutKernelRunTheScalarModel) {
  // ceres::Jet has no SIMD packet: the batch falls back to the scalar model, point by point.
  using J = ceres::Jet<double, 3>;
  const auto lens = fishproj::examples::lens("mv_2p4mp_195");
  const fishproj::DoubleSphere<J> cam(lens.params().cast<J>());
  fishproj::Points3<J> points(3, 5);
  for (Index i = 0; i < 5; ++i) {
    points.col(i) << J(0.1 * double(i), 0), J(-0.2, 1), J(1.0 - 0.5 * double(i), 2);
  }
  fishproj::Points2<J> uv(2, 5);
  fishproj::ValidMask valid(5);
  fishproj::project_points(cam, points, uv, valid);
  for (Index i = 0; i < 5; ++i) {
    Eigen::Matrix<J, 2, 1> expected;
    ASSERT_EQ(valid[i], cam.project(points.col(i), expected));
    EXPECT_EQ(uv(0, i).a, expected(0).a);
    EXPECT_EQ(uv(1, i).v, expected(1).v);
  }
}

}  // namespace
