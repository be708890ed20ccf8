// fishproj — wide-angle camera geometry. BSD-3-Clause.
// The unified (UCM), extended unified (EUCM), field-of-view (FOV), pinhole radial-tangential
// and omnidirectional (Mei) models, in float and double: closed-form Jacobians against
// ceres::Jet autodiff and central differences over each domain and near its boundary, round
// trips, the domain edges, NaN / infinite / out-of-range inputs and parameters, identities with
// the other models, every member run with ceres::Jet, and the two OpenCV models against
// cv::projectPoints / cv::undistortPoints and cv::omnidir.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <fishproj/camera/extended_unified.hpp>
#include <fishproj/camera/field_of_view.hpp>
#include <fishproj/camera/omnidirectional.hpp>
#include <fishproj/camera/pinhole_radtan.hpp>
#include <fishproj/camera/unified.hpp>
#include <fishproj/fishproj.hpp>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "camera_test_utils.hpp"

#ifdef FISHPROJ_HAVE_CV_OMNIDIR
#include <opencv2/ccalib/omnidir.hpp>
#endif

namespace fishproj::test {
namespace {
using Jet4 = ceres::Jet<double, 4>;
}  // namespace
}  // namespace fishproj::test

template class fishproj::UnifiedCamera<fishproj::test::Jet4>;
template class fishproj::ExtendedUnifiedCamera<fishproj::test::Jet4>;
template class fishproj::FieldOfView<fishproj::test::Jet4>;
template class fishproj::PinholeRadTan<fishproj::test::Jet4>;
template class fishproj::Omnidirectional<fishproj::test::Jet4>;

namespace fishproj::test {

/// w of the unified models' domain z > -w d: alpha / (1 - alpha) up to alpha = 0.5, then
/// (1 - alpha) / alpha.
inline double unified_w(double alpha) {
  return alpha <= 0.5 ? alpha / (1 - alpha) : (1 - alpha) / alpha;
}

/// The unified models' cone: z > -w |p| (UCM), z > -w sqrt(beta rho^2 + z^2) (EUCM): the
/// off-axis angle where cos(theta) = -w sqrt(beta sin^2 + cos^2), tan^2 = (1 - w^2) / (w^2 beta).
inline double unified_max_angle(double w, double beta) {
  // w as the papers state it (Usenko et al. 2018, Eq. (16); Khomutenko et al. 2016): not
  // taken from the models' projection_bound(), which is under test.
  if (w >= 1) return kPi;
  return kPi - std::atan(std::sqrt((1 - w * w) / (w * w * beta)));
}

template <>
struct Spec<UnifiedCamera<double>> {
  using Params = UnifiedCamera<double>::Params;
  static constexpr Shape kShape = Shape::kOptical;
  /// alpha above 0.5 (a fisheye, bounded image), below, and 0.5 (the parabola, w = 1).
  static std::vector<Params> param_sets() {
    return {make_params<Params>({300, 300, 640, 480, 0.65}),
            make_params<Params>({400, 390, 500, 400, 0.3}),
            make_params<Params>({250, 250, 320, 240, 0.5})};
  }
  static double max_angle(const Params& k) { return unified_max_angle(unified_w(k[4]), 1); }
  static Eigen::Vector2d sample_m(Rng& rng, const Params& k) {
    if (k[4] > 0.5) return uniform_disk(rng, kInside * std::sqrt(1 / (2 * k[4] - 1)));
    return Eigen::Vector2d(uniform(rng, -20, 20), uniform(rng, -20, 20));
  }
};

template <>
struct Spec<ExtendedUnifiedCamera<double>> {
  using Params = ExtendedUnifiedCamera<double>::Params;
  static constexpr Shape kShape = Shape::kOptical;
  static std::vector<Params> param_sets() {
    return {make_params<Params>({380, 380, 640, 480, 0.63, 1.1}),
            make_params<Params>({300, 310, 500, 400, 0.4, 0.8}),
            make_params<Params>({350, 350, 500, 400, 0.7, 0.5})};
  }
  static double max_angle(const Params& k) { return unified_max_angle(unified_w(k[4]), k[5]); }
  static Eigen::Vector2d sample_m(Rng& rng, const Params& k) {
    if (k[4] > 0.5) return uniform_disk(rng, kInside * std::sqrt(1 / (k[5] * (2 * k[4] - 1))));
    return Eigen::Vector2d(uniform(rng, -20, 20), uniform(rng, -20, 20));
  }
};

template <>
struct Spec<FieldOfView<double>> {
  using Params = FieldOfView<double>::Params;
  static constexpr Shape kShape = Shape::kOptical;
  static std::vector<Params> param_sets() {
    return {make_params<Params>({400, 400, 640, 480, 0.92}),
            make_params<Params>({250, 260, 500, 400, 2.0}),
            make_params<Params>({300, 300, 0, 0, 0.3})};
  }
  static double max_angle(const Params&) { return kPi; }
  static Eigen::Vector2d sample_m(Rng& rng, const Params& k) {
    return uniform_disk(rng, kInside * kPi / k[4]);
  }
};

/// The first zero of the slope of r -> r R(r^2) (R = 1 + k1 r^2 + k2 r^4 + k3 r^6), by a scan
/// and bisection (independent of the closed form in detail::RadTan); infinity where there is
/// none up to r = 100.
inline double radial_fold(double k1, double k2, double k3) {
  const auto slope = [&](double r) {
    const double s = r * r;
    return 1 + s * (3 * k1 + s * (5 * k2 + s * 7 * k3));
  };
  double lo = 0;
  for (int i = 1; i <= 100000; ++i) {
    double hi = 100.0 * i / 100000;
    if (slope(hi) <= 0) {
      for (int j = 0; j < 60; ++j) {
        const double mid = 0.5 * (lo + hi);
        (slope(mid) > 0 ? lo : hi) = mid;
      }
      return lo;
    }
    lo = hi;
  }
  return std::numeric_limits<double>::infinity();
}

/// Radial distortion without a fold up to 90 degrees is sampled up to this angle: beyond it
/// the image radius of the lenses below (growing as r^5) is tens of image widths out.
constexpr double kRadTanNoFoldAngle = 70 * kDeg;

template <>
struct Spec<PinholeRadTan<double>> {
  using Params = PinholeRadTan<double>::Params;
  static constexpr Shape kShape = Shape::kOptical;
  /// EuRoC's cam0 (Kalibr pinhole + radtan, k3 = 0; no fold), a strong barrel lens with k3
  /// that folds at 56 degrees, and a lens with k2 < 0 folding at 59 degrees with small
  /// tangential terms.
  static std::vector<Params> param_sets() {
    return {make_params<Params>({458.654, 457.296, 367.215, 248.375, -0.28340811, 0.07395907,
                                 0.00019359, 1.76187114e-05, 0}),
            make_params<Params>({520, 520, 320, 240, -0.35, 0.12, 0, 0, -0.02}),
            make_params<Params>({600, 600, 640, 360, 0.1, -0.05, 1e-4, -5e-5, 0})};
  }
  static double max_angle(const Params& k) {
    const double fold = radial_fold(k[4], k[5], k[8]);
    return std::isfinite(fold) ? std::atan(fold) : kRadTanNoFoldAngle;
  }
  static Eigen::Vector2d sample_m(Rng& rng, const Params& k) {
    const double r = std::tan(max_angle(k)) * kInside;
    const Eigen::Vector2d p = uniform_disk(rng, r);
    return PinholeRadTan<double>(k).distortion().distort(p);
  }
};

/// x' = sin / (cos + xi) of the off-axis angle: the inverse, by bisection on [0, theta_max).
inline double mei_angle(double xi, double r, double theta_max) {
  double lo = 0, hi = theta_max;
  for (int j = 0; j < 100; ++j) {
    const double mid = 0.5 * (lo + hi);
    (std::sin(mid) / (std::cos(mid) + xi) < r ? lo : hi) = mid;
  }
  return lo;
}

template <>
struct Spec<Omnidirectional<double>> {
  using Params = Omnidirectional<double>::Params;
  static constexpr Shape kShape = Shape::kOptical;
  /// xi > 1 with mild distortion (the shape of cv::omnidir calibrations of fisheyes), xi < 1
  /// with an unbounded image toward its cone (a k1 small enough that the image radius stays
  /// within float's range 1e-3 rad from the cone), and a distortion that folds inside the cone.
  static std::vector<Params> param_sets() {
    return {make_params<Params>({750, 750, 640, 480, 1.2, -0.2, 0.05, 1e-4, -2e-4}),
            make_params<Params>({500, 510, 640, 480, 0.8, 0.05, 0, 0, 0}),
            make_params<Params>({600, 600, 640, 480, 0.9, 0.1, -0.05, 0, 0})};
  }
  static double max_angle(const Params& k) {
    // Mei's xi is alpha / (1 - alpha) of the UCM.
    const double cone = unified_max_angle(unified_w(k[4] / (1 + k[4])), 1);
    const double fold = radial_fold(k[5], k[6], 0);
    return std::isfinite(fold) ? mei_angle(k[4], fold, cone) : cone;
  }
  static Eigen::Vector2d sample_m(Rng& rng, const Params& k) {
    const double theta = max_angle(k);
    const double r = std::sin(theta) / (std::cos(theta) + k[4]);
    // Far out where the cone's image is unbounded: as the unified models' square.
    const Eigen::Vector2d p = uniform_disk(rng, std::min(20.0, kInside * r));
    return Omnidirectional<double>(k).distortion().distort(p);
  }
};

namespace {

template <class T>
double eps() {
  return double(std::numeric_limits<T>::epsilon());
}

using ExtraModels =
    ::testing::Types<UnifiedCamera<float>, UnifiedCamera<double>, ExtendedUnifiedCamera<float>,
                     ExtendedUnifiedCamera<double>, FieldOfView<float>, FieldOfView<double>,
                     PinholeRadTan<float>, PinholeRadTan<double>, Omnidirectional<float>,
                     Omnidirectional<double>>;

template <class Model>
class ExtraModelsTest : public ::testing::Test {};
TYPED_TEST_SUITE(ExtraModelsTest, ExtraModels);

constexpr int kSamples = 600;  // per parameter set and band

/// Tolerances of the Jacobian checks, as the other models' (test_camera_jacobians.cpp):
/// closed form in T vs autodiff in long double: 16 eps of T times (1 + the conditioning of the
/// Jacobian); autodiff vs 5-point central differences with steps of 1e-6 of the input's scale:
/// rounding ~eps / 1e-6 = 2e-10, up to 1e-7 next to a boundary where the stencil shrinks.
template <class T>
double closed_form_tolerance() {
  return 16 * eps<T>();
}
constexpr double kCentralDifferenceTolerance = 1e-6;

template <class Op, class Model>
struct JacobianCheck {
  using T = typename Model::Scalar;
  MaxError closed_x, closed_k, numeric_x, numeric_k;
  int invalid = 0;
  void run(const Model& cam, const Eigen::Matrix<double, Op::kIn, 1>& input) {
    const Eigen::Matrix<double, Op::kIn, 1> x = input.template cast<T>().template cast<double>();
    const auto cam_d = cast_model<double>(cam);
    if constexpr (Op::kIn == 2) {
      // Pixels more than 1e3 focal lengths from the centre (a pinhole sees 89.94 degrees off its
      // axis there; the omni lens, whose image is unbounded toward its cone, reaches 1e10 px
      // 1e-3 rad from it) are beyond any image: there the r^3 growth of the distortion
      // amplifies the rounding of the parameter Jacobian (measured: 120 eps of float at 2.7e5
      // focal lengths, 120 eps of double at 4.7e5) and leaves no room for a central-difference
      // stencil (2.7e-4 relative at 9.5e5).
      const auto& k = cam_d.params();
      if (std::hypot((x[0] - k[2]) / k[0], (x[1] - k[3]) / k[1]) > 1e3) return;
    }
    const auto cf = closed_form<Op>(cam, x);
    const auto ad = autodiff<Op>(cam_d, x);
    const std::string where = "input " + str(x) + " params " + str(cam_d.params());
    if (!cf.valid || !ad.valid) {
      ++invalid;
      closed_x.update(std::numeric_limits<double>::infinity(), "invalid at " + where);
      return;
    }
    const Eigen::VectorXd ones = Eigen::VectorXd::Ones(Op::kIn);
    const Eigen::VectorXd k_scale = param_scale(cam_d.params());
    const double kappa = jacobian_condition<Op>(cam_d, x);
    closed_x.update(relative_error(cf.d_x, ad.d_x, ones) / (1 + kappa), where);
    closed_k.update(relative_error(cf.d_k, ad.d_k, k_scale) / (1 + kappa), where);
    if constexpr (std::is_same_v<T, double>) {
      const auto nd = central_differences<Op>(cam_d, x);
      if (!nd.valid) {
        numeric_x.update(std::numeric_limits<double>::infinity(), "no stencil at " + where);
        return;
      }
      numeric_x.update(relative_error(ad.d_x, nd.d_x, ones), where);
      numeric_k.update(relative_error(ad.d_k, nd.d_k, k_scale), where);
    }
  }
  void expect_within_tolerance() const {
    EXPECT_EQ(invalid, 0);
    EXPECT_LT(closed_x.value, closed_form_tolerance<T>()) << "d/d input, " << closed_x.where;
    EXPECT_LT(closed_k.value, closed_form_tolerance<T>()) << "d/d params, " << closed_k.where;
    EXPECT_LT(numeric_x.value, kCentralDifferenceTolerance) << "d/d input, " << numeric_x.where;
    EXPECT_LT(numeric_k.value, kCentralDifferenceTolerance) << "d/d params, " << numeric_k.where;
  }
};

TYPED_TEST(ExtraModelsTest, JacobiansAgreeWithAutodiffAndCentralDifferences) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  JacobianCheck<ProjectOp, Model> project;
  JacobianCheck<UnprojectOp, Model> unproject;
  Rng rng(20261218);
  for (const auto& k : SpecOf<Model>::param_sets()) {
    const Model cam(k.template cast<T>());
    const auto cam_d = cast_model<double>(cam);
    for (int i = 0; i < kSamples / 2; ++i) {
      project.run(cam, sample_point<Model>(rng, k, Band::kAll));
      project.run(cam, sample_point<Model>(rng, k, Band::kBoundary));
      unproject.run(cam, sample_pixel<Model>(rng, k));
      Eigen::Vector2d uv;
      ASSERT_TRUE(cam_d.project(sample_point<Model>(rng, k, Band::kBoundary), uv));
      unproject.run(cam, uv);
    }
    // On the axis and down every power of ten onto it (the series of FOV; the centre of the
    // others), with the principal point at the origin so that small offsets do not vanish.
    auto k0 = k;
    k0[2] = k0[3] = 0;
    const Model cam0(k0.template cast<T>());
    project.run(cam, Eigen::Vector3d(0, 0, 1));
    unproject.run(cam0, Eigen::Vector2d::Zero());
    // From 0.1 of the focal length (inside every domain here: the radtan folds are beyond it).
    for (double d = 0.1; T(d) > T(0); d *= 0.1) {
      project.run(cam, Eigen::Vector3d(0.6 * d, -0.8 * d, 1));
      unproject.run(cam0, Eigen::Vector2d(0.6 * d * k[0], -0.8 * d * k[1]));
    }
  }
  project.expect_within_tolerance();
  unproject.expect_within_tolerance();
}

/// Round trips, held to what rounding the input and output once each allows (in units of eps:
/// see project_error_scale / unproject_error_scale), times 64 for the handful of operations of
/// each model (the Newton solves of the radtan models end within an ulp of the root).
constexpr double kUlpTolerance = 64;

TYPED_TEST(ExtraModelsTest, RoundTripsOverTheDomain) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  MaxError ray_err, px_err;
  Rng rng(7);
  for (const auto& k : SpecOf<Model>::param_sets()) {
    const Model cam(k.template cast<T>());
    const auto cam_d = cast_model<double>(cam);
    for (const Band band : {Band::kAll, Band::kBoundary}) {
      for (int i = 0; i < kSamples; ++i) {
        const Eigen::Matrix<T, 3, 1> p = sample_point<Model>(rng, k, band).template cast<T>();
        Eigen::Matrix<T, 2, 1> uv;
        Eigen::Matrix<T, 3, 1> ray;
        ASSERT_TRUE(cam.project(p, uv)) << str(p.template cast<double>());
        ASSERT_TRUE(cam.unproject(uv, ray)) << str(uv.template cast<double>());
        EXPECT_NEAR(double(ray.norm()), 1.0, 4 * eps<T>()) << "a ray is unit";
        const Eigen::Vector3d p_d = p.template cast<double>();
        const Eigen::Vector2d uv_d = uv.template cast<double>();
        const double scale =
            unproject_error_scale(cam_d, uv_d) +
            closed_form<UnprojectOp>(cam_d, uv_d).d_x.norm() * project_error_scale(cam_d, p_d);
        ray_err.update((ray.template cast<double>() - p_d.normalized()).norm() / (eps<T>() * scale),
                       "point " + str(p_d));
      }
    }
    // Pixels over the unprojection domain project back onto themselves.
    for (int i = 0; i < kSamples; ++i) {
      const Eigen::Matrix<T, 2, 1> uv = sample_pixel<Model>(rng, k).template cast<T>();
      Eigen::Matrix<T, 3, 1> ray;
      Eigen::Matrix<T, 2, 1> uv2;
      ASSERT_TRUE(cam.unproject(uv, ray)) << str(uv.template cast<double>());
      ASSERT_TRUE(cam.project(ray, uv2)) << str(uv.template cast<double>());
      const Eigen::Vector2d uv_d = uv.template cast<double>();
      const Eigen::Vector3d ray_d = ray.template cast<double>();
      const double scale =
          project_error_scale(cam_d, ray_d) +
          closed_form<ProjectOp>(cam_d, ray_d).d_x.norm() * unproject_error_scale(cam_d, uv_d);
      px_err.update((uv2 - uv).template cast<double>().norm() / (eps<T>() * scale),
                    "pixel " + str(uv_d));
    }
  }
  EXPECT_LT(ray_err.value, kUlpTolerance) << ray_err.where;
  EXPECT_LT(px_err.value, kUlpTolerance) << px_err.where;
}

TYPED_TEST(ExtraModelsTest, NanInfinityOriginAndBadParametersAreInvalid) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  const T nan = std::numeric_limits<T>::quiet_NaN(), inf = std::numeric_limits<T>::infinity();
  Rng rng(8);
  for (const auto& k : SpecOf<Model>::param_sets()) {
    const Model cam(k.template cast<T>());
    const Eigen::Matrix<T, 3, 1> p = sample_point<Model>(rng, k, Band::kAll).template cast<T>();
    Eigen::Matrix<T, 2, 1> uv;
    Eigen::Matrix<T, 3, 1> ray;
    ASSERT_TRUE(cam.project(p, uv) && cam.unproject(uv, ray));
    EXPECT_FALSE(cam.project(Eigen::Matrix<T, 3, 1>::Zero(), uv)) << "the origin";
    for (const T bad : {nan, inf, -inf}) {
      for (int i = 0; i < 3; ++i) {
        Eigen::Matrix<T, 3, 1> q = p;
        q[i] = bad;
        EXPECT_FALSE(cam.project(q, uv));
      }
      for (int i = 0; i < 2; ++i) {
        Eigen::Matrix<T, 2, 1> w;
        cam.project(p, w);
        w[i] = bad;
        EXPECT_FALSE(cam.unproject(w, ray));
      }
      // Every parameter NaN or infinite.
      for (int i = 0; i < Model::kNumParams; ++i) {
        Model c = cam;
        c.params()[i] = bad;
        Eigen::Matrix<T, 2, 1> w;
        cam.project(p, w);
        EXPECT_FALSE(c.params_valid());
        EXPECT_FALSE(c.project(p, uv)) << "parameter " << i;
        EXPECT_FALSE(c.unproject(w, ray)) << "parameter " << i;
      }
    }
    // Out-of-range parameters: non-positive focal lengths and each model's own ranges.
    std::vector<std::pair<int, double>> out_of_range = {{0, 0.0}, {0, -1.0}, {1, -300.0}};
    using ModelD = RebindT<Model, double>;
    if constexpr (std::is_same_v<ModelD, UnifiedCamera<double>>) {
      out_of_range.insert(out_of_range.end(), {{4, -0.01}, {4, 1.01}});
    } else if constexpr (std::is_same_v<ModelD, ExtendedUnifiedCamera<double>>) {
      out_of_range.insert(out_of_range.end(), {{4, -0.01},
                                               {4, 1.01},
                                               {5, 0.0},
                                               {5, -1.0},
                                               {5, 0.0099},
                                               {5, 2e-309},
                                               {5, 1.01e6},
                                               {5, 1.6e29}});
    } else if constexpr (std::is_same_v<ModelD, FieldOfView<double>>) {
      out_of_range.insert(out_of_range.end(),
                          {{4, 0.0}, {4, -0.5}, {4, kPi}, {4, 4.0}, {4, 0.99e-6}, {4, 9.46e-31}});
    } else if constexpr (std::is_same_v<ModelD, Omnidirectional<double>>) {
      out_of_range.insert(out_of_range.end(), {{4, -0.01}, {4, 1000.01}, {4, 1.6e31}});
    }
    for (const auto& [i, value] : out_of_range) {
      Model c = cam;
      c.params()[i] = T(value);
      Eigen::Matrix<T, 2, 1> w;
      cam.project(p, w);
      EXPECT_FALSE(c.params_valid()) << "parameter " << i << " = " << value;
      EXPECT_FALSE(c.project(p, uv)) << "parameter " << i << " = " << value;
      EXPECT_FALSE(c.unproject(w, ray)) << "parameter " << i << " = " << value;
    }
    // The bounds themselves are in the range.
    std::vector<std::pair<int, double>> at_bounds;
    if constexpr (std::is_same_v<ModelD, ExtendedUnifiedCamera<double>>) {
      at_bounds = {{5, 0.01}, {5, 1e6}};
    }
    if constexpr (std::is_same_v<ModelD, FieldOfView<double>>) at_bounds = {{4, 1e-6}};
    if constexpr (std::is_same_v<ModelD, Omnidirectional<double>>) at_bounds = {{4, 1000}};
    for (const auto& [i, value] : at_bounds) {
      Model c = cam;
      c.params()[i] = T(value);
      EXPECT_TRUE(c.params_valid()) << "parameter " << i << " = " << value;
    }
  }
}

/// Just inside each domain is valid, just outside is not: directions 1e-3 rad either side of
/// the cone (unified models, the fold of the radtan polynomials), and the unprojection's rim.
TYPED_TEST(ExtraModelsTest, DomainEdges) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  using ModelD = RebindT<Model, double>;
  const auto dir = [](double theta, double phi) {
    return Eigen::Matrix<T, 3, 1>(T(std::sin(theta) * std::cos(phi)),
                                  T(std::sin(theta) * std::sin(phi)), T(std::cos(theta)));
  };
  for (const auto& k : SpecOf<Model>::param_sets()) {
    const Model cam(k.template cast<T>());
    const double edge = SpecOf<Model>::max_angle(k);
    const bool is_domain_edge =
        !(std::is_same_v<ModelD, PinholeRadTan<double>> && edge == kRadTanNoFoldAngle);
    Eigen::Matrix<T, 2, 1> uv;
    Eigen::Matrix<T, 3, 1> ray;
    for (const double phi : {0.0, 1.0, 2.5, -2.0}) {
      EXPECT_TRUE(cam.project(dir(edge - 1e-3, phi), uv)) << "inside, params " << str(k);
      if (is_domain_edge && edge < kPi - 1e-3) {
        EXPECT_FALSE(cam.project(dir(edge + 1e-3, phi), uv)) << "outside, params " << str(k);
      }
    }
    if constexpr (std::is_same_v<ModelD, FieldOfView<double>>) {
      EXPECT_FALSE(cam.project(Eigen::Matrix<T, 3, 1>(0, 0, -1), uv)) << "the negative axis";
      const double rim = kPi / k[4];
      EXPECT_TRUE(
          cam.unproject(Eigen::Matrix<T, 2, 1>(T(k[2] + k[0] * rim * (1 - 1e-4)), T(k[3])), ray));
      EXPECT_FALSE(
          cam.unproject(Eigen::Matrix<T, 2, 1>(T(k[2] + k[0] * rim * (1 + 1e-4)), T(k[3])), ray));
    }
    if constexpr (std::is_same_v<ModelD, UnifiedCamera<double>> ||
                  std::is_same_v<ModelD, ExtendedUnifiedCamera<double>>) {
      const double beta = std::is_same_v<ModelD, UnifiedCamera<double>> ? 1.0 : k[k.size() - 1];
      if (k[4] > 0.5) {
        const double rim = std::sqrt(1 / (beta * (2 * k[4] - 1)));
        const auto at = [&](double r) {
          return Eigen::Matrix<T, 2, 1>(T(k[2]), T(k[3] + k[1] * r));
        };
        EXPECT_TRUE(cam.unproject(at(rim * (1 - 1e-4)), ray));
        EXPECT_FALSE(cam.unproject(at(rim * (1 + 1e-4)), ray));
      }
    }
    if constexpr (std::is_same_v<ModelD, PinholeRadTan<double>>) {
      if (is_domain_edge) {
        // The two sides of the fold map to the same image radius: the far side is rejected
        // both ways, and the pixel beyond the fold's image radius too.
        const double r_fold = std::tan(edge);
        const auto dist = PinholeRadTan<double>(k).distortion();
        const double rd_fold = dist.distort(Eigen::Vector2d(r_fold, 0))[0];
        EXPECT_FALSE(
            cam.unproject(Eigen::Matrix<T, 2, 1>(T(k[2] + k[0] * rd_fold * 1.01), T(k[3])), ray));
        EXPECT_TRUE(
            cam.unproject(Eigen::Matrix<T, 2, 1>(T(k[2] + k[0] * rd_fold * 0.99), T(k[3])), ray));
      }
    }
  }
}

TEST(ExtraModelIdentities, UnifiedIsDoubleSphereWithZeroXiAndExtendedWithUnitBeta) {
  const UnifiedCamera<double> ucm(
      make_params<UnifiedCamera<double>::Params>({300, 310, 640, 480, 0.65}));
  DoubleSphere<double>::Params ds_k;
  ds_k << 300, 310, 640, 480, 0, 0.65;
  const DoubleSphere<double> ds(ds_k);
  ExtendedUnifiedCamera<double>::Params e_k;
  e_k << 300, 310, 640, 480, 0.65, 1;
  const ExtendedUnifiedCamera<double> eucm(e_k);
  Rng rng(9);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p = sample_point<UnifiedCamera<double>>(rng, ucm.params(), Band::kAll);
    Eigen::Vector2d a, b, c;
    ASSERT_TRUE(ucm.project(p, a) && ds.project(p, b) && eucm.project(p, c));
    // DS with xi = 0 forms the same n by other operations: a few ulps of the pixel.
    EXPECT_LT((a - b).norm(), 1e-12 * a.norm());
    EXPECT_EQ(a, c);
    Eigen::Vector3d ra, rb;
    ASSERT_TRUE(ucm.unproject(a, ra) && ds.unproject(a, rb));
    EXPECT_LT((ra - rb).norm(), 1e-12);
  }
}

TEST(ExtraModelIdentities, KalibrOmniMapsExactlyOntoTheUnifiedModel) {
  // Kalibr omni [xi fu fv pu pv]; the same camera as Omnidirectional without distortion.
  UnifiedCamera<double>::MeiParams mei;
  mei << 1.7, 1500, 1490, 640, 480;
  const UnifiedCamera<double> ucm = UnifiedCamera<double>::from_mei(mei);
  EXPECT_LT((ucm.to_mei() - mei).norm(), 1e-12 * mei.norm()) << "two roundings each way";
  Omnidirectional<double>::Params o;
  o << 1500, 1490, 640, 480, 1.7, 0, 0, 0, 0;
  const Omnidirectional<double> omni(o);
  Rng rng(10);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p = sample_point<UnifiedCamera<double>>(rng, ucm.params(), Band::kAll);
    Eigen::Vector2d a, b;
    ASSERT_TRUE(ucm.project(p, a) && omni.project(p, b));
    EXPECT_LT((a - b).norm(), 1e-12 * a.norm());
    Eigen::Vector3d ra, rb;
    ASSERT_TRUE(ucm.unproject(a, ra) && omni.unproject(a, rb));
    EXPECT_LT((ra - rb).norm(), 1e-12);
  }
}

TEST(ExtraModelIdentities, RadTanWithoutDistortionIsThePinholeAndOmniWithZeroXiIsRadTan) {
  const Pinhole<double> ph(Pinhole<double>::Params(500, 480, 320, 240));
  PinholeRadTan<double>::Params rk;
  rk << 500, 480, 320, 240, 0, 0, 0, 0, 0;
  const PinholeRadTan<double> rt0(rk);
  rk.tail<5>() << -0.2, 0.05, 1e-3, -2e-3, 0;
  const PinholeRadTan<double> rt(rk);
  Omnidirectional<double>::Params ok;
  ok << 500, 480, 320, 240, 0, -0.2, 0.05, 1e-3, -2e-3;
  const Omnidirectional<double> omni(ok);
  Rng rng(11);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, 1, 3));
    Eigen::Vector2d a, b, c, d;
    ASSERT_TRUE(ph.project(p, a) && rt0.project(p, b) && rt.project(p, c) && omni.project(p, d));
    EXPECT_LT((a - b).norm(), 1e-12 * a.norm());
    // z / |p| then x / z: two more roundings of x' than x / z directly.
    EXPECT_LT((c - d).norm(), 1e-12 * c.norm());
  }
}

/// Every member with ceres::Jet: the scalar parts are the double closed form, the Jet
/// derivatives of the outputs are the closed-form point Jacobians. Jet arithmetic rounds
/// differently (a / b is a * (1 / b)), 1e-11 relative leaves room for the conditioning at the
/// sample points and for the Newton solves, which stop at one ulp of different iterates.
template <class ModelD>
void expect_jet_model_matches_double(const ModelD& cam) {
  using J = Jet4;
  constexpr int kN = ModelD::kNumParams;
  const RebindT<ModelD, J> cam_j = cast_model<J>(cam);
  EXPECT_EQ(cam_j.params_valid(), cam.params_valid());
  const double tol = 1e-11;
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(kN);
  Rng rng(12);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d p = sample_point<ModelD>(rng, cam.params(), Band::kAll);
    Eigen::Matrix<J, 3, 1> p_j;
    for (int r = 0; r < 3; ++r) p_j[r] = J(p[r], r);
    Eigen::Matrix<J, 2, 1> uv_j;
    Eigen::Matrix<J, 2, 3> d_p_j;
    Eigen::Matrix<J, 2, kN> d_k_j;
    ASSERT_TRUE(cam_j.project(p_j, uv_j, &d_p_j, &d_k_j));
    const auto cf = closed_form<ProjectOp>(cam, p);
    Eigen::Matrix<double, 2, 3> d_uv_autodiff;
    for (int r = 0; r < 2; ++r) {
      EXPECT_NEAR(uv_j[r].a, cf.y[r], tol * cam.params().norm());
      d_uv_autodiff.row(r) = uv_j[r].v.template head<3>();
    }
    EXPECT_LT(relative_error(d_uv_autodiff, cf.d_x, ones.head<3>()), tol);
    Eigen::Matrix<J, 2, 1> uv_in;
    for (int r = 0; r < 2; ++r) uv_in[r] = J(cf.y[r], r);
    Eigen::Matrix<J, 3, 1> ray_j;
    Eigen::Matrix<J, 3, 2> d_uv_j;
    Eigen::Matrix<J, 3, kN> d_rk_j;
    ASSERT_TRUE(cam_j.unproject(uv_in, ray_j, &d_uv_j, &d_rk_j));
    const auto cu = closed_form<UnprojectOp>(cam, cf.y);
    Eigen::Matrix<double, 3, 2> d_ray_autodiff;
    for (int r = 0; r < 3; ++r) {
      EXPECT_NEAR(ray_j[r].a, cu.y[r], tol);
      d_ray_autodiff.row(r) = ray_j[r].v.template head<2>();
    }
    EXPECT_LT(relative_error(d_ray_autodiff, cu.d_x, ones.head<2>()), tol);
    ASSERT_TRUE(cam_j.project(p_j, uv_j));
    ASSERT_TRUE(cam_j.unproject(uv_in, ray_j));
  }
}

TEST(ExtraModelJets, EveryMemberRunsWithJets) {
  expect_jet_model_matches_double(
      UnifiedCamera<double>(Spec<UnifiedCamera<double>>::param_sets()[0]));
  expect_jet_model_matches_double(
      ExtendedUnifiedCamera<double>(Spec<ExtendedUnifiedCamera<double>>::param_sets()[0]));
  expect_jet_model_matches_double(FieldOfView<double>(Spec<FieldOfView<double>>::param_sets()[0]));
  expect_jet_model_matches_double(
      PinholeRadTan<double>(Spec<PinholeRadTan<double>>::param_sets()[1]));
  expect_jet_model_matches_double(
      Omnidirectional<double>(Spec<Omnidirectional<double>>::param_sets()[0]));
}

// ---- OpenCV ------------------------------------------------------------------------------------

/// |a - b| relative to the pixel's size |b - c| + |c| (c the principal point).
double pixel_relative(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                      const Eigen::Vector2d& c) {
  return (a - b).norm() / ((b - c).norm() + c.norm());
}

TEST(ExtraModelsOpenCv, RadTanMatchesProjectPointsAndUndistortPoints) {
  for (const auto& k : Spec<PinholeRadTan<double>>::param_sets()) {
    const PinholeRadTan<double> cam(k);
    const cv::Matx33d K(k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1);
    const cv::Mat D = (cv::Mat_<double>(1, 5) << k[4], k[5], k[6], k[7], k[8]);
    Rng rng(13);
    std::vector<cv::Point3d> pts;
    std::vector<Eigen::Vector2d> ours;
    for (int i = 0; i < 500; ++i) {
      const Eigen::Vector3d p = sample_point<PinholeRadTan<double>>(rng, k, Band::kAll);
      Eigen::Vector2d uv;
      ASSERT_TRUE(cam.project(p, uv));
      pts.emplace_back(p.x(), p.y(), p.z());
      ours.push_back(uv);
    }
    std::vector<cv::Point2d> cv_uv, cv_m, cv_back;
    cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, cv_uv);
    // OpenCV iterates x' = (m - tangential) / R by fixed-point steps; with enough of them and
    // a tiny epsilon it reaches the root where the iteration contracts. Where it does not
    // (far out, near a fold) it returns whatever it reached: there OpenCV is not valid, which
    // its own projectPoints of the result shows.
    cv::undistortPoints(
        cv_uv, cv_m, K, D, cv::noArray(), cv::noArray(),
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 10000, 1e-15));
    std::vector<cv::Point3d> cv_rays;
    for (const auto& m : cv_m) cv_rays.emplace_back(m.x, m.y, 1);
    cv::projectPoints(cv_rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, cv_back);
    const Eigen::Vector2d c(k[2], k[3]);
    double max_px = 0, max_m = 0;
    int compared = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
      const Eigen::Vector2d uv_cv(cv_uv[i].x, cv_uv[i].y);
      max_px = std::max(max_px, pixel_relative(uv_cv, ours[i], c));
      Eigen::Vector3d ray;
      ASSERT_TRUE(cam.unproject(ours[i], ray));
      if ((Eigen::Vector2d(cv_back[i].x, cv_back[i].y) - uv_cv).norm() > 1e-6) continue;
      ++compared;
      const Eigen::Vector2d m(ray.x() / ray.z(), ray.y() / ray.z());
      max_m = std::max(max_m, (Eigen::Vector2d(cv_m[i].x, cv_m[i].y) - m).norm() / (1 + m.norm()));
    }
    // The same polynomial evaluated in another order: a few ulps of the pixel.
    EXPECT_LT(max_px, 1e-9) << str(k);
    // Both at the root, each within a few ulps times the conditioning of the inversion
    // (1 / the slope of the radial map).
    EXPECT_LT(max_m, 1e-9) << str(k);
    // OpenCV's iteration converges over most of the sampled field (it needs |slope - 1| < 1).
    EXPECT_GT(compared, 250) << str(k);
    std::printf("radtan %s: %d of %zu points compared with cv::undistortPoints\n",
                str(k.head<5>()).c_str(), compared, pts.size());
  }
}

TEST(ExtraModelsOpenCv, OmnidirectionalMatchesCvOmnidir) {
#ifndef FISHPROJ_HAVE_CV_OMNIDIR
  GTEST_SKIP() << "OpenCV without the ccalib module (opencv-contrib)";
#else
  for (const auto& k : Spec<Omnidirectional<double>>::param_sets()) {
    const Omnidirectional<double> cam(k);
    const cv::Matx33d K(k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1);
    const cv::Mat D = (cv::Mat_<double>(1, 4) << k[5], k[6], k[7], k[8]);
    const double xi = k[4];
    Rng rng(14);
    std::vector<cv::Vec3d> pts;
    std::vector<Eigen::Vector2d> ours;
    for (int i = 0; i < 500; ++i) {
      const Eigen::Vector3d p = sample_point<Omnidirectional<double>>(rng, k, Band::kAll);
      Eigen::Vector2d uv;
      ASSERT_TRUE(cam.project(p, uv));
      pts.emplace_back(p.x(), p.y(), p.z());
      ours.push_back(uv);
    }
    std::vector<cv::Vec2d> cv_uv, cv_m, cv_back;
    cv::omnidir::projectPoints(pts, cv_uv, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, xi, D);
    // cv::omnidir::undistortPoints runs 20 fixed-point steps and returns the perspective
    // coordinates ray / ray_z of the rays (so only rays in front of the camera); it is valid
    // where its ray projects back onto the pixel (OpenCV's own projectPoints says so).
    cv::omnidir::undistortPoints(cv_uv, cv_m, K, D, cv::Mat(1, 1, CV_64F, cv::Scalar(xi)),
                                 cv::Matx33d::eye());
    std::vector<cv::Vec3d> cv_rays;
    for (const auto& m : cv_m) cv_rays.emplace_back(m[0], m[1], 1);
    cv::omnidir::projectPoints(cv_rays, cv_back, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, xi, D);
    const Eigen::Vector2d c(k[2], k[3]);
    double max_px = 0, max_m = 0;
    int compared = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
      const Eigen::Vector2d uv_cv(cv_uv[i][0], cv_uv[i][1]);
      max_px = std::max(max_px, pixel_relative(uv_cv, ours[i], c));
      Eigen::Vector3d ray;
      ASSERT_TRUE(cam.unproject(ours[i], ray));
      if (!(ray.z() > 0.1) ||
          !((Eigen::Vector2d(cv_back[i][0], cv_back[i][1]) - uv_cv).norm() < 1e-6))
        continue;
      ++compared;
      const Eigen::Vector2d m = ray.head<2>() / ray.z();
      max_m =
          std::max(max_m, (Eigen::Vector2d(cv_m[i][0], cv_m[i][1]) - m).norm() / (1 + m.norm()));
    }
    EXPECT_LT(max_px, 1e-9) << str(k);  // the same formulas: a few ulps
    EXPECT_LT(max_m, 1e-9) << str(k);   // see RadTanMatchesProjectPointsAndUndistortPoints
    EXPECT_GT(compared, 100) << str(k);
    std::printf("omni %s: %d of %zu points compared with cv::omnidir::undistortPoints\n",
                str(k.head<5>()).c_str(), compared, pts.size());
  }
#endif
}

}  // namespace
}  // namespace fishproj::test
