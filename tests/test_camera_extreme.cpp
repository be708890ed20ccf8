// Camera models at the edges of their parameter ranges: parameters beyond the documented
// bounds (focal lengths outside [1e-6, 1e12], principal points beyond 1e12, KB4 coefficients
// beyond 100, subnormal and near-overflow values among them) are invalid, and at the bounds
// themselves a true flag still means finite outputs and Jacobians for inputs over the whole
// representable range. Also the double-sphere round trip far from the centre with alpha = 0.5,
// where the projection's denominator once cancelled.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <fishproj/camera/batch.hpp>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

namespace fishproj {
namespace {

template <class Model>
class CameraExtreme : public testing::Test {};

using Models =
    testing::Types<Pinhole<float>, Pinhole<double>, Equidistant<float>, Equidistant<double>,
                   DoubleSphere<float>, DoubleSphere<double>, CentralCylindrical<float>,
                   CentralCylindrical<double>, EquidistantCylindrical<float>,
                   EquidistantCylindrical<double>, KannalaBrandt4<float>, KannalaBrandt4<double>>;
TYPED_TEST_SUITE(CameraExtreme, Models);

template <class Model>
constexpr bool kIsDs = std::is_same_v<Model, DoubleSphere<typename Model::Scalar>>;
template <class Model>
constexpr bool kIsKb4 = std::is_same_v<Model, KannalaBrandt4<typename Model::Scalar>>;

/// An ordinary camera of the model: 300 px focal lengths, a 640 x 480 image.
template <class Model>
typename Model::Params ordinary() {
  using T = typename Model::Scalar;
  typename Model::Params p = Model::Params::Zero();
  p.template head<4>() << T(300), T(300), T(320), T(240);
  if constexpr (kIsDs<Model>) p.template tail<2>() << T(0.2), T(0.6);
  if constexpr (kIsKb4<Model>) p.template tail<4>() << T(0.01), T(-0.002), T(4e-4), T(-5e-5);
  return p;
}

template <class Model>
void expect_invalid(const typename Model::Params& p, const std::string& what) {
  using T = typename Model::Scalar;
  const Model cam(p);
  EXPECT_FALSE(cam.params_valid()) << what;
  Eigen::Matrix<T, 2, 1> uv;
  Eigen::Matrix<T, 3, 1> ray;
  EXPECT_FALSE(cam.project(Eigen::Matrix<T, 3, 1>(T(0.1), T(0.2), T(1)), uv)) << what;
  EXPECT_FALSE(cam.unproject(Eigen::Matrix<T, 2, 1>(T(0), T(0)), ray)) << what;
}

TYPED_TEST(CameraExtreme, ParametersBeyondTheBoundsAreInvalid) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  const auto good = ordinary<Model>();
  ASSERT_TRUE(Model(good).params_valid());
  const T tiny = std::numeric_limits<T>::denorm_min(), max = std::numeric_limits<T>::max();
  for (int i = 0; i < 2; ++i) {
    for (const T f : {tiny, T(std::numeric_limits<T>::min()), T(0.99e-6), T(1.01e12), max}) {
      auto p = good;
      p[i] = f;
      expect_invalid<Model>(p, "f" + std::to_string(i) + " = " + std::to_string(double(f)));
    }
    for (const T f : {T(1e-6), T(1e12)}) {  // the bounds are in the range
      auto p = good;
      p[i] = f;
      EXPECT_TRUE(Model(p).params_valid()) << i << " = " << double(f);
    }
  }
  for (int i = 2; i < 4; ++i) {
    for (const T c : {T(1.01e12), T(-1.01e12), max, -max}) {
      auto p = good;
      p[i] = c;
      expect_invalid<Model>(p, "c" + std::to_string(i) + " = " + std::to_string(double(c)));
    }
    for (const T c : {T(1e12), T(-1e12)}) {
      auto p = good;
      p[i] = c;
      EXPECT_TRUE(Model(p).params_valid()) << i << " = " << double(c);
    }
  }
  if constexpr (kIsKb4<Model>) {
    for (int i = 4; i < 8; ++i) {
      for (const T k : {T(100.01), T(-100.01), max}) {
        auto p = good;
        p[i] = k;
        expect_invalid<Model>(p, "k" + std::to_string(i - 3) + " = " + std::to_string(double(k)));
      }
      auto p = good;
      p[i] = T(-100);
      EXPECT_TRUE(Model(p).params_valid()) << i;
    }
  }
}

// The inputs that broke the contract before the bounds, in double.
TEST(CameraExtremeCases, FoundByFuzzing) {
  Eigen::Vector3d ray;
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 3, 2> d_ray_d_uv;
  const CentralCylindrical<double> cc(Eigen::Vector4d(200, 5.43e-312, 1.86e-307, 0));
  EXPECT_FALSE(cc.unproject(Eigen::Vector2d(0, 0), ray, &d_ray_d_uv));
  const Pinhole<double> ph(Eigen::Vector4d(300, 4.46e304, 320, 240));
  EXPECT_FALSE(ph.project(Eigen::Vector3d(1, 2, 3), uv));
  KannalaBrandt4<double>::Params k;
  k << 300, 300, 320, 240, 1e246, 0, 0, 0;
  EXPECT_FALSE(KannalaBrandt4<double>(k).project(Eigen::Vector3d(1, 2, 3), uv));
}

// The inputs that broke the contract of the other models or a batch kernel, found by fuzzing
// them (fuzz/corpus/models holds them as seeds too).
TEST(CameraExtremeCases, FoundByFuzzingTheOtherModels) {
  // FOV, float: w = 9.46e-31 is below FieldOfView::min_w(); at w = 1e-6 a small point just off
  // the negative axis, whose scaled point (2 t x, 2 t y, z) squares to zero, is invalid (it
  // was valid with a NaN pixel), and a point 135 degrees off the axis is valid and finite
  // (its pixel 3e6 focal lengths out, pi / w).
  Eigen::Vector2f uv_f;
  Eigen::Matrix<float, 2, 3> d_f;
  Eigen::Matrix<float, 2, 5> d_fov;
  const auto fov = [](float w) {
    return FieldOfView<float>((FieldOfView<float>::Params() << 300, 300, 320, 240, w).finished());
  };
  EXPECT_FALSE(fov(9.46e-31f).params_valid());
  EXPECT_FALSE(fov(1e-6f).project(Eigen::Vector3f(1.3e-19f, 0, -1e-12f), uv_f, &d_f, &d_fov));
  ASSERT_TRUE(fov(1e-6f).project(Eigen::Vector3f(1, -0.5f, -1), uv_f, &d_f, &d_fov));
  EXPECT_TRUE(uv_f.allFinite() && d_f.allFinite() && d_fov.allFinite());

  // KB4, float, fy = 2.5e7 >> fx = 380, a point 3e-5 rad off the negative axis: the point
  // Jacobian's radial entry (row v) is 1e4 times smaller than the tangential one it was once
  // computed from (g + w q^2); the scalar and the batch Jacobians are now within 64 ulps of
  // their largest entry of each other and of the double model's.
  KannalaBrandt4<float>::Params kf;
  kf << 380, 2.4903680e7f, 6.2448137e-39f, 2048.5f, 9.4300978e-33f, 1.2856913e-41f, 5.9186363e-39f,
      3.79296875f;
  const KannalaBrandt4<float> kb4(kf);
  const Eigen::Vector3f point(0, 3.79296875f, -131072);
  ASSERT_TRUE(kb4.project(point, uv_f, &d_f));
  Eigen::Vector2d uv_d;
  Eigen::Matrix<double, 2, 3> d_d;
  ASSERT_TRUE(KannalaBrandt4<double>(kf.cast<double>()).project(point.cast<double>(), uv_d, &d_d));
  const double eps_f = std::numeric_limits<float>::epsilon();
  const double tolerance = 64 * eps_f * d_d.cwiseAbs().maxCoeff();
  EXPECT_LT((d_f.cast<double>() - d_d).cwiseAbs().maxCoeff(), tolerance) << d_f << "\n" << d_d;
  Points3<float> points(3, 1);
  points.col(0) = point;
  Points2<float> uv_batch(2, 1), d_batch;
  ValidMask valid(1);
  project_points(kb4, points, uv_batch, valid, &d_batch);
  ASSERT_TRUE(valid(0));
  EXPECT_LT((d_batch.cast<double>() - d_f.cast<double>()).cwiseAbs().maxCoeff(), tolerance);

  // radtan, float: a pixel 4e5 normalised units from the centre, within image_norm2_in_range(),
  // had an infinite d ray / d k3 (r^7); such radii are now outside the domain.
  PinholeRadTan<float>::Params rt;
  rt << 458.654f, 457.296f, 367.215f, 0, 0, 0, 0, 0, 0;
  Eigen::Vector3f ray_f;
  Eigen::Matrix<float, 3, 2> dr_f;
  Eigen::Matrix<float, 3, 9> dr_rt;
  EXPECT_FALSE(
      PinholeRadTan<float>(rt).unproject(Eigen::Vector2f(0, -2.0e8f), ray_f, &dr_f, &dr_rt));
  ASSERT_TRUE(PinholeRadTan<float>(rt).unproject(Eigen::Vector2f(0, -4e5f), ray_f, &dr_f, &dr_rt));
  EXPECT_TRUE(ray_f.allFinite() && dr_f.allFinite() && dr_rt.allFinite());

  // EUCM: a subnormal beta (double) is below min_beta(), 1.6e29 (float) above max_beta(); at
  // beta = 1e6 a far pixel made mz^2 overflow and the ray zero, flagged valid.
  ExtendedUnifiedCamera<double>::Params eu;
  eu << 300, 300, 320, 240, 0.4, 2.23e-309;
  EXPECT_FALSE(ExtendedUnifiedCamera<double>(eu).params_valid());
  ExtendedUnifiedCamera<float>::Params eu_f;
  eu_f << 160, 158, 3, -1, 0.5, 1.58e29f;
  EXPECT_FALSE(ExtendedUnifiedCamera<float>(eu_f).params_valid());
  eu_f[5] = 1e6f;
  const ExtendedUnifiedCamera<float> eucm(eu_f);
  for (const Eigen::Vector2f& px :
       {Eigen::Vector2f(3, -1), Eigen::Vector2f(6, -1), Eigen::Vector2f(3e9f, 1.1f),
        Eigen::Vector2f(-102287.555f, -102287.555f)}) {
    if (eucm.unproject(px, ray_f, &dr_f)) {
      EXPECT_NEAR(ray_f.cast<double>().norm(), 1, 64 * eps_f) << px.transpose();
      EXPECT_TRUE(dr_f.allFinite()) << px.transpose();
    }
  }

  // Omni, float, xi = 240: z = f - xi cancelled (a ray 1e-5 off unit length); xi = 1.6e31 is
  // above max_xi().
  Omnidirectional<float>::Params om;
  om << 760, 760, 320, 0, 240.078125f, 7.05e-38f, -0.2f, 0.1f, 0.001f;
  const Omnidirectional<float> omni(om);
  for (const Eigen::Vector3f& p : {Eigen::Vector3f(1, 1, 2), Eigen::Vector3f(145, 200, 0)}) {
    ASSERT_TRUE(omni.project(p, uv_f)) << p.transpose();
    ASSERT_TRUE(omni.unproject(uv_f, ray_f)) << p.transpose();
    EXPECT_NEAR(ray_f.cast<double>().norm(), 1, 64 * eps_f) << p.transpose();
  }
  om[4] = 1.6e31f;
  EXPECT_FALSE(Omnidirectional<float>(om).params_valid());

  // Omni, float: a tangential coefficient p1 = 1.7e38 made 6 p1 infinite and a valid point's
  // Jacobian NaN; radial-tangential coefficients beyond +-1000 are now invalid (omni and
  // radtan). At the bound the point projects with finite outputs.
  om << 300, 300, 320, 240, 0, 0, 0, 1.70138587e38f, 1.43089976e33f;
  EXPECT_FALSE(Omnidirectional<float>(om).params_valid());
  om.tail<4>() << -1000, 1000, 1000, -1000;
  ASSERT_TRUE(Omnidirectional<float>(om).params_valid());
  om[7] = 1000.001f;
  EXPECT_FALSE(Omnidirectional<float>(om).params_valid());
  om[7] = 1000;
  Eigen::Matrix<float, 2, 9> d_om;
  const Eigen::Vector3f tiny(1.75864975e-38f, 5.93486894e-39f, 12.0390625f);
  if (Omnidirectional<float>(om).project(tiny, uv_f, &d_f, &d_om)) {
    EXPECT_TRUE(uv_f.allFinite() && d_f.allFinite() && d_om.allFinite());
  }
  for (int i = 4; i < 9; ++i) {
    PinholeRadTan<float>::Params r = rt;
    r[i] = 1000;
    EXPECT_TRUE(PinholeRadTan<float>(r).params_valid()) << i;
    r[i] = -1000.001f;
    EXPECT_FALSE(PinholeRadTan<float>(r).params_valid()) << i;
  }
}

/// d ray / d m of EUCM by the textbook formula, (I - r r^T) / |v| (I; g m^T) with
/// v = (mx, my, mz(beta r^2)), in long double (11 more bits than double: up to 1e3 normalised
/// units out it is within 2 double ulps of its column's largest entry).
Eigen::Matrix<long double, 3, 2> eucm_d_ray_d_m(long double alpha, long double beta, long double mx,
                                                long double my) {
  const long double r2 = mx * mx + my * my, b = beta * r2;
  const long double s = std::sqrt(1 - (2 * alpha - 1) * b), den = alpha * s + 1 - alpha;
  const long double mz = (1 - alpha * alpha * b) / den;
  const long double dmz_db = (-alpha * alpha + mz * alpha * (2 * alpha - 1) / (2 * s)) / den;
  const long double g = 2 * beta * dmz_db, norm = std::sqrt(r2 + mz * mz);
  const Eigen::Matrix<long double, 3, 1> r(mx / norm, my / norm, mz / norm);
  Eigen::Matrix<long double, 3, 2> d_v;
  d_v << 1, 0, 0, 1, g * mx, g * my;
  return (Eigen::Matrix<long double, 3, 3>::Identity() - r * r.transpose()) * d_v / norm;
}

/// The largest error of each column of a 3x2 Jacobian relative to that column's largest entry
/// of `ref` (with fx != fy a column is scaled on its own).
template <class M>
double column_error(const M& j, const Eigen::Matrix<long double, 3, 2>& ref) {
  double worst = 0;
  for (int c = 0; c < 2; ++c) {
    const long double scale = ref.col(c).cwiseAbs().maxCoeff();
    worst = std::max(
        worst,
        double((j.col(c).template cast<long double>() - ref.col(c)).cwiseAbs().maxCoeff() / scale));
  }
  return worst;
}

// EUCM with alpha < 0.5 away from the centre, where the ray nears its limit direction behind the
// camera: the radial column (I - r r^T) (1, 0, g mx) / |v| cancelled in all but a few digits
// (1e2 to 1e3 normalised units out: 15 to 15000 ulps of the column), and the scalar and the AVX
// batch Jacobians, rounding differently, differed by 1600 ulps of the largest entry
// (fuzz_models_native: fx = 0.0046, a pixel 7e4 normalised units out). With h = mz - g r2 in
// closed form both keep their digits.
TEST(ExtendedUnifiedFarOut, UnprojectJacobianKeepsItsDigits) {
  const double eps = std::numeric_limits<double>::epsilon();
  for (const double alpha : {0.1, 0.3, 0.4, 0.49}) {
    for (const double beta : {0.8, 1.0, 30.0}) {
      ExtendedUnifiedCamera<double>::Params p;
      p << 1, 1, 0, 0, alpha, beta;
      const ExtendedUnifiedCamera<double> cam(p);
      const std::vector<double> angles = {0, 1e-5, 0.3, 0.785, 2, 4};
      const int radii = 13;  // 1 to 1e3
      const int n = radii * int(angles.size());
      Points2<double> m(2, n);
      for (int i = 0; i < n; ++i) {
        const double r = std::pow(10.0, 0.25 * (i % radii)), angle = angles[std::size_t(i / radii)];
        m.col(i) << r * std::cos(angle), r * std::sin(angle);
      }
      Points3<double> rays(3, n), d_batch;
      ValidMask valid(n);
      unproject_points(cam, m, rays, valid, &d_batch);
      double worst = 0, worst_batch = 0;
      for (int i = 0; i < n; ++i) {
        Eigen::Vector3d ray;
        Eigen::Matrix<double, 3, 2> d;
        ASSERT_TRUE(cam.unproject(m.col(i), ray, &d)) << alpha << " " << m.col(i).transpose();
        ASSERT_TRUE(valid(i));
        const auto ref = eucm_d_ray_d_m(alpha, beta, m(0, i), m(1, i));
        worst = std::max(worst, column_error(d, ref));
        worst_batch = std::max(worst_batch, column_error(d_batch.middleCols<2>(2 * i), ref));
      }
      // 16 ulps: the closed form rounds about twenty times (measured: at most 6).
      EXPECT_LE(worst, 16 * eps) << "alpha " << alpha << " beta " << beta;
      EXPECT_LE(worst_batch, 16 * eps) << "alpha " << alpha << " beta " << beta;
    }
  }
}

// Mei's model with xi = 1 (a parabolic mirror) sees up to the negative axis, and pixels far from
// the centre look just beside it, where z + xi d cancelled: 1e4 normalised units out the round
// trip missed by 5e-9 of the radius, 1e7 out by 3 % (fuzz_models_native). Behind the camera the
// projection now takes (xi^2 rho^2 + (xi^2 - 1) z^2) / (xi d - z), in the batch kernel too.
TEST(OmnidirectionalParabolic, FarPixelsRoundTrip) {
  const double eps = std::numeric_limits<double>::epsilon();
  for (const bool distorted : {false, true}) {
    Omnidirectional<double>::Params p;
    p << 760, 760, 320, 240, 1, 0, 0, 0, 0;
    if (distorted) p.tail<4>() << -0.2, 0.1, 0.001, 0.001;
    const Omnidirectional<double> cam(p);
    const int n = 40;
    Points3<double> rays(3, n);
    Points2<double> pixels(2, n);
    double worst = 0;
    for (int i = 0; i < n; ++i) {
      const double r = std::pow(10.0, 0.2 * i), angle = 0.4 + 0.9 * i;  // 1 to 1e8
      pixels.col(i) =
          Eigen::Vector2d(320, 240) + 760 * r * Eigen::Vector2d(std::cos(angle), std::sin(angle));
      Eigen::Vector3d ray;
      Eigen::Vector2d back;
      ASSERT_TRUE(cam.unproject(pixels.col(i), ray)) << distorted << " " << r;
      rays.col(i) = ray;
      ASSERT_TRUE(cam.project(ray, back)) << distorted << " " << r;
      worst = std::max(worst, (back - pixels.col(i)).norm() / (760 * r));
    }
    // 64 ulps of the radius: a few dozen roundings each way (measured: at most about 5).
    EXPECT_LE(worst, 64 * eps) << "distorted " << distorted;
    Points2<double> uv(2, n);
    ValidMask valid(n);
    project_points(cam, rays, uv, valid);
    for (int i = 0; i < n; ++i) {
      Eigen::Vector2d expected;
      ASSERT_EQ(valid(i), cam.project(rays.col(i), expected)) << i;
      const double scale = (expected - Eigen::Vector2d(320, 240)).norm();
      EXPECT_LE((uv.col(i) - expected).norm(), 16 * eps * scale) << i;
    }
  }
}

/// Values of every sign and magnitude T holds, 10^-e to 10^e in steps of 10^step, and 0.
template <class T>
std::vector<T> magnitudes(int step) {
  const int e = std::numeric_limits<T>::max_exponent10;
  std::vector<T> out = {T(0)};
  for (int i = -e; i <= e; i += step) {
    out.push_back(T(std::pow(10.0, i)));
    out.push_back(-T(std::pow(10.0, i)));
  }
  return out;
}

/// Cameras at the corners of the parameter ranges.
template <class Model>
std::vector<typename Model::Params> extreme_cameras() {
  using T = typename Model::Scalar;
  std::vector<typename Model::Params> out;
  for (const T f : {T(1e-6), T(1), T(1e12)}) {
    for (const T c : {T(-1e12), T(0), T(1e12)}) {
      auto p = ordinary<Model>();
      p.template head<4>() << f, T(1e-6) + f / T(2), c, -c;
      if constexpr (kIsDs<Model>) {
        for (const T xi : {T(-1), T(0), T(1)}) {
          for (const T alpha : {T(0), T(0.5), T(1)}) {
            p.template tail<2>() << xi, alpha;
            out.push_back(p);
          }
        }
      } else if constexpr (kIsKb4<Model>) {
        for (const T k : {T(-100), T(0), T(100)}) {
          p.template tail<4>() << k, -k, k, k;
          out.push_back(p);
        }
      } else {
        out.push_back(p);
      }
    }
  }
  return out;
}

TYPED_TEST(CameraExtreme, TrueFlagMeansFiniteOutputsAtTheBounds) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  // About 50 values: every 25th power of ten in double, every 3rd in float.
  const std::vector<T> values = magnitudes<T>(std::numeric_limits<T>::max_exponent10 / 12);
  int valid_points = 0, valid_pixels = 0;
  for (const auto& params : extreme_cameras<Model>()) {
    const Model cam(params);
    ASSERT_TRUE(cam.params_valid()) << params.transpose();
    for (const T x : values) {
      for (const T y : {T(0), x, T(-1)}) {
        for (const T z : values) {
          const Eigen::Matrix<T, 3, 1> p(x, y, z);
          Eigen::Matrix<T, 2, 1> uv;
          Eigen::Matrix<T, 2, 3> d_uv_d_point;
          Eigen::Matrix<T, 2, Model::kNumParams> d_uv_d_params;
          if (cam.project(p, uv, &d_uv_d_point, &d_uv_d_params)) {
            ++valid_points;
            ASSERT_TRUE(uv.allFinite() && d_uv_d_point.allFinite() && d_uv_d_params.allFinite())
                << "params " << params.transpose() << " point " << p.transpose();
          }
        }
        // Pixels: raw values, and the principal point plus the focal length times them.
        for (const Eigen::Matrix<T, 2, 1>& uv :
             {Eigen::Matrix<T, 2, 1>(x, y),
              Eigen::Matrix<T, 2, 1>(params[2] + params[0] * x, params[3] + params[1] * y)}) {
          Eigen::Matrix<T, 3, 1> ray;
          Eigen::Matrix<T, 3, 2> d_ray_d_uv;
          Eigen::Matrix<T, 3, Model::kNumParams> d_ray_d_params;
          if (cam.unproject(uv, ray, &d_ray_d_uv, &d_ray_d_params)) {
            ++valid_pixels;
            ASSERT_TRUE(ray.allFinite() && d_ray_d_uv.allFinite() && d_ray_d_params.allFinite())
                << "params " << params.transpose() << " pixel " << uv.transpose();
          }
        }
      }
    }
  }
  // Not vacuous: many of the inputs are valid (a point in front at ordinary scale, at least).
  EXPECT_GT(valid_points, 100);
  EXPECT_GT(valid_pixels, 100);
}

// With alpha = 0.5 the domain of unprojection is the whole plane, and pixels far from the
// centre map to rays near the negative axis, where n = alpha d2 + (1 - alpha) k cancelled:
// 1e6 to 1e8 normalised units out the round trip missed by up to a relative 5e-2. Both directions
// are well-conditioned there (the pixel radius goes as 1 / the angle to the axis, and so does its
// derivative's inverse), so the round trip must keep the rounding of a few dozen operations.
TEST(DoubleSphereAlphaHalf, FarPixelsRoundTrip) {
  for (const double xi : {-1.0, -0.5, 0.0, 0.2, 0.9, 1.0}) {
    DoubleSphere<double>::Params p;
    p << 300, 300, 320, 240, xi, 0.5;
    const DoubleSphere<double> cam(p);
    double worst = 0;
    for (double r = 1; r < 1e9; r *= 1.3) {
      for (const double angle : {0.0, 0.7, 2.0, 3.5, 5.9}) {
        const Eigen::Vector2d m(r * std::cos(angle), r * std::sin(angle));
        const Eigen::Vector2d uv = Eigen::Vector2d(320, 240) + 300 * m;
        Eigen::Vector3d ray;
        Eigen::Vector2d back;
        if (!cam.unproject(uv, ray)) {
          // |xi| = 1: the pixels inside (xi = -1) or outside (xi = 1) the circle r = 1 / alpha,
          // where xi mz <= 0, are the image of no point.
          EXPECT_TRUE(std::abs(xi) == 1 && xi * (1 - 0.25 * r * r) <= 0) << xi << " " << r;
          continue;
        }
        if (!cam.project(ray, back)) continue;  // rays at the edge of the domain
        worst = std::max(worst, (back - uv).norm() / (300 * r));
      }
    }
    // 64 ulps: a few dozen roundings each way (measured: at most about 12).
    EXPECT_LE(worst, 64 * std::numeric_limits<double>::epsilon()) << "xi " << xi;
  }
}

// DS with |xi| = 1: the pixels where xi mz <= 0 (inside the circle r = 1 / alpha for xi = -1)
// are the image of no point. They unprojected to the axis with a true flag (k = 0), and on the
// circle itself (mz = 0) with a NaN Jacobian (fuzz_models: xi = -1, alpha = 0.3125, a pixel
// 3.2 focal lengths out, where alpha^2 r^2 = 1). Outside the circle the rays are valid and come
// back.
TEST(DoubleSphereXiMinusOne, PixelsThatNoPointProjectToAreInvalid) {
  DoubleSphere<double>::Params p;
  p << 158.28, 158.27, 1.1820290050954744e-125, 4.5767114681873503e-246, -1, 0.3125;
  const DoubleSphere<double> cam(p);
  Eigen::Vector3d ray;
  Eigen::Matrix<double, 3, 2> d_ray_d_uv;
  Eigen::Matrix<double, 3, 6> d_ray_d_params;
  EXPECT_FALSE(cam.unproject(Eigen::Vector2d(506.49599999631477, 0.0019320059227683924), ray,
                             &d_ray_d_uv, &d_ray_d_params));
  EXPECT_FALSE(cam.unproject(Eigen::Vector2d(0, 0), ray));
  EXPECT_FALSE(cam.unproject(Eigen::Vector2d(400, 100), ray));  // r = 2.6 < 1 / alpha = 3.2
  Points2<double> pixels(2, 3);
  pixels << 506.49599999631477, 0, 400, 0.0019320059227683924, 0, 100;
  Points3<double> rays(3, 3);
  ValidMask valid(3);
  EXPECT_EQ(unproject_points(cam, pixels, rays, valid), 0);
  for (const double r : {3.3, 5.0, 50.0, 1e4}) {
    const Eigen::Vector2d uv = 158.28 * r * Eigen::Vector2d(0.6, 0.8);
    ASSERT_TRUE(cam.unproject(uv, ray, &d_ray_d_uv, &d_ray_d_params)) << r;
    EXPECT_TRUE(d_ray_d_uv.allFinite() && d_ray_d_params.allFinite()) << r;
    Eigen::Vector2d back;
    ASSERT_TRUE(cam.project(ray, back)) << r;
    EXPECT_LT((back - uv).norm(), 1e-9 * uv.norm()) << r;
  }
}

// The batch kernel computes n the same way: flags and pixels as the scalar model's there.
TEST(DoubleSphereAlphaHalf, BatchEqualsScalarFarOut) {
  DoubleSphere<double>::Params p;
  p << 300, 300, 320, 240, 0.2, 0.5;
  const DoubleSphere<double> cam(p);
  const int n = 64;
  Points3<double> points(3, n);
  for (int i = 0; i < n; ++i) {
    const double angle = 1e-9 * std::pow(1.4, i);  // from the negative axis
    points.col(i) << std::sin(angle) * std::cos(i), std::sin(angle) * std::sin(i), -std::cos(angle);
  }
  Points2<double> uv(2, n);
  ValidMask valid(n);
  project_points(cam, points, uv, valid);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector2d expected;
    ASSERT_EQ(valid(i), cam.project(points.col(i), expected)) << i;
    if (!valid(i)) continue;
    // The same operations in the same order (no trigonometry in DS): equal to the bit unless
    // the compiler contracts multiply-adds differently (-march with FMA): then within 16 ulps
    // (about ten operations rounding once each, with room).
    const double scale = (expected - Eigen::Vector2d(320, 240)).norm();
    EXPECT_LE((uv.col(i) - expected).norm(), 16 * std::numeric_limits<double>::epsilon() * scale)
        << i;
  }
}

}  // namespace
}  // namespace fishproj
