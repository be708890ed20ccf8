// fishproj — wide-angle camera geometry. BSD-3-Clause.
// What every camera model accepts and rejects, in float and double: the origin, NaN and Inf,
// parameters out of range, inputs just inside and just outside the domain; a valid flag never
// comes with a non-finite or inaccurate output, whatever the input's magnitude. And the
// AnyCamera wrapper: the same numbers as the models, and clear errors from its factory and
// for parameter Jacobians of the wrong shape.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <fishproj/fishproj.hpp>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "camera_test_utils.hpp"
#include "lenses.hpp"

namespace fishproj::test {
namespace {

template <class T>
double eps() {
  return double(std::numeric_limits<T>::epsilon());
}

template <class Model>
class CameraValidity : public ::testing::Test {};
TYPED_TEST_SUITE(CameraValidity, AllModels);

/// The flag of Op (project or unproject) at x, which is the same with and without Jacobians.
template <class Op, class Model, class X>
bool flag(const Model& cam, const X& x) {
  using T = typename Model::Scalar;
  Eigen::Matrix<T, Op::kOut, 1> y;
  Eigen::Matrix<T, Op::kOut, Op::kIn> d_x;
  Eigen::Matrix<T, Op::kOut, Model::kNumParams> d_k;
  const bool plain = Op::call(cam, x, y);
  EXPECT_EQ(plain, Op::call(cam, x, y, &d_x, &d_k)) << str(x.template cast<double>());
  return plain;
}

template <class Model, class P>
bool project_flag(const Model& cam, const P& p) {
  return flag<ProjectOp>(cam, p);
}

template <class Model, class U>
bool unproject_flag(const Model& cam, const U& uv) {
  return flag<UnprojectOp>(cam, uv);
}

TYPED_TEST(CameraValidity, OriginNanAndInfinityAreInvalid) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  const T nan = std::numeric_limits<T>::quiet_NaN(), inf = std::numeric_limits<T>::infinity();
  Rng rng(10);
  for (const auto& k : SpecOf<Model>::param_sets()) {
    const Model cam(k.template cast<T>());
    EXPECT_FALSE(project_flag(cam, Eigen::Matrix<T, 3, 1>::Zero().eval())) << "the origin";
    const Eigen::Matrix<T, 3, 1> p = sample_point<Model>(rng, k, Band::kAll).template cast<T>();
    Eigen::Matrix<T, 2, 1> uv;
    ASSERT_TRUE(cam.project(p, uv));
    ASSERT_TRUE(unproject_flag(cam, uv));
    for (const T bad : {nan, inf, -inf}) {
      for (int i = 0; i < 3; ++i) {
        Eigen::Matrix<T, 3, 1> q = p;
        q[i] = bad;
        EXPECT_FALSE(project_flag(cam, q)) << str(q.template cast<double>());
      }
      for (int i = 0; i < 2; ++i) {
        Eigen::Matrix<T, 2, 1> w = uv;
        w[i] = bad;
        EXPECT_FALSE(unproject_flag(cam, w)) << str(w.template cast<double>());
      }
    }
  }
}

TYPED_TEST(CameraValidity, ParametersOutOfRangeAreInvalid) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  const T nan = std::numeric_limits<T>::quiet_NaN(), inf = std::numeric_limits<T>::infinity();
  Rng rng(11);
  for (const auto& k : SpecOf<Model>::param_sets()) {
    const Model good(k.template cast<T>());
    ASSERT_TRUE(good.params_valid());
    const Eigen::Matrix<T, 3, 1> p = sample_point<Model>(rng, k, Band::kAll).template cast<T>();
    Eigen::Matrix<T, 2, 1> uv;
    ASSERT_TRUE(good.project(p, uv));
    auto expect_invalid = [&](const typename Model::Params& bad, const std::string& what) {
      const Model cam(bad);
      EXPECT_FALSE(cam.params_valid()) << what;
      EXPECT_FALSE(project_flag(cam, p)) << what;
      EXPECT_FALSE(unproject_flag(cam, uv)) << what;
    };
    for (int i = 0; i < 2; ++i) {  // fx, fy
      for (const T f : {T(0), T(-0.0), -good.params()[i], nan, inf, -inf}) {
        auto bad = good.params();
        bad[i] = f;
        expect_invalid(bad, "f" + std::to_string(i) + " = " + std::to_string(double(f)));
      }
    }
    for (int i = 2; i < Model::kNumParams; ++i) {  // every other parameter: only finite
      for (const T f : {nan, inf, -inf}) {
        auto bad = good.params();
        bad[i] = f;
        expect_invalid(bad, "param " + std::to_string(i) + " = " + std::to_string(double(f)));
      }
    }
    if constexpr (std::is_same_v<RebindT<Model, double>, DoubleSphere<double>>) {
      // xi in [-1, 1], alpha in [0, 1], closed.
      const T just = T(1) + std::numeric_limits<T>::epsilon();
      for (const auto& [i, value] : std::vector<std::pair<int, T>>{
               {4, just}, {4, -just}, {5, T(-std::numeric_limits<T>::denorm_min())}, {5, just}}) {
        auto bad = good.params();
        bad[i] = value;
        expect_invalid(bad, "param " + std::to_string(i) + " = " + std::to_string(double(value)));
      }
      for (const auto& [i, value] :
           std::vector<std::pair<int, T>>{{4, T(1)}, {4, T(-1)}, {5, T(0)}, {5, T(1)}}) {
        auto edge = good.params();
        edge[i] = value;
        EXPECT_TRUE(Model(edge).params_valid()) << i << " = " << double(value);
      }
    }
  }
}

/// A unit direction theta off +z, azimuth phi.
Eigen::Vector3d direction(double theta, double phi) {
  return Eigen::Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                         std::cos(theta));
}

/// Inputs a thousand ulp inside each edge of the domain are valid, a thousand ulp outside
/// are not (a thousand ulp: far enough from the edge that rounding cannot decide).
TYPED_TEST(CameraValidity, JustInsideTheDomainIsValidJustOutsideIsNot) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  using ModelD = RebindT<Model, double>;
  const double d = 1e3 * eps<T>();
  for (const auto& k : SpecOf<Model>::param_sets()) {
    SCOPED_TRACE(str(k));
    const Model cam(k.template cast<T>());
    auto valid_at = [&](const Eigen::Vector3d& p) {
      return project_flag(cam, p.template cast<T>().eval());
    };
    // Pixel at normalised coordinates m.
    auto valid_at_m = [&](double mx, double my) {
      return unproject_flag(
          cam, Eigen::Vector2d(k[0] * mx + k[2], k[1] * my + k[3]).template cast<T>().eval());
    };
    if constexpr (SpecOf<Model>::kShape == Shape::kOptical) {
      // KB4 projects up to pi, past a fold of its polynomial (max_angle is that fold).
      constexpr bool kIsKb4 = std::is_same_v<ModelD, KannalaBrandt4<double>>;
      const double max_angle = kIsKb4 ? kPi : SpecOf<Model>::max_angle(k);
      for (const double phi : {0.0, 0.7, -2.0}) {
        EXPECT_TRUE(valid_at(direction(max_angle - d, phi)));
        if (max_angle < kPi) {
          EXPECT_FALSE(valid_at(direction(max_angle + d, phi)));
        }
        EXPECT_TRUE(valid_at(direction(0, phi)));  // the axis itself
      }
      EXPECT_FALSE(valid_at(Eigen::Vector3d(0, 0, -1))) << "straight behind";
    } else {
      for (const double y : {1.0, -1.0}) {
        EXPECT_FALSE(valid_at(Eigen::Vector3d(0, y, 0))) << "a pole";
        EXPECT_TRUE(valid_at(Eigen::Vector3d(0, y * std::cos(d), std::sin(d))));
      }
      EXPECT_TRUE(valid_at(Eigen::Vector3d(0, 0, -1))) << "straight behind";
    }
    // The unprojection domain.
    if constexpr (std::is_same_v<ModelD, Equidistant<double>>) {
      EXPECT_TRUE(valid_at_m(0, 0));
      EXPECT_TRUE(valid_at_m(kPi * (1 - d), 0));
      EXPECT_FALSE(valid_at_m(0, kPi * (1 + d)));
    } else if constexpr (std::is_same_v<ModelD, DoubleSphere<double>>) {
      if (k[5] > 0.5) {
        const double r = std::sqrt(1 / (2 * k[5] - 1));
        EXPECT_TRUE(valid_at_m(0.6 * r * (1 - d), 0.8 * r * (1 - d)));
        EXPECT_FALSE(valid_at_m(0.6 * r * (1 + d), 0.8 * r * (1 + d)));
      } else {
        EXPECT_TRUE(valid_at_m(1e6, -1e6)) << "alpha <= 0.5: the whole plane";
      }
    } else if constexpr (std::is_same_v<ModelD, CentralCylindrical<double>> ||
                         std::is_same_v<ModelD, EquidistantCylindrical<double>>) {
      EXPECT_TRUE(valid_at_m(kPi * (1 - d), 0));
      EXPECT_TRUE(valid_at_m(-kPi * (1 - d), 0));
      EXPECT_FALSE(valid_at_m(kPi * (1 + d), 0));
      EXPECT_FALSE(valid_at_m(-kPi * (1 + d), 0));
      if constexpr (std::is_same_v<ModelD, EquidistantCylindrical<double>>) {
        EXPECT_TRUE(valid_at_m(0, kPi / 2 * (1 - d)));
        EXPECT_FALSE(valid_at_m(0, kPi / 2 * (1 + d)));
      } else {
        EXPECT_TRUE(valid_at_m(0, 1e6)) << "the cylinder is unbounded along its axis";
      }
    } else if constexpr (std::is_same_v<ModelD, KannalaBrandt4<double>>) {
      const double max_angle = SpecOf<Model>::max_angle(k);
      const double rim = kb4_theta_d(k, max_angle);
      EXPECT_TRUE(valid_at_m(0.6 * rim * (1 - d), 0.8 * rim * (1 - d)));
      if (max_angle < kPi) {
        EXPECT_FALSE(valid_at_m(0.6 * rim * (1 + d), 0.8 * rim * (1 + d)))
            << "beyond the fold of theta_d(theta)";
      } else {
        EXPECT_FALSE(valid_at_m(0, rim * (1 + d))) << "theta would pass pi";
      }
    } else {
      static_assert(std::is_same_v<ModelD, Pinhole<double>>);
      EXPECT_TRUE(valid_at_m(1e6, -1e6)) << "the whole plane";
    }
  }
}

/// A number for fuzzing: a normal magnitude most of the time, else anything from the smallest
/// subnormal to the largest finite value of T, or zero, or one of the special values.
template <class T>
T fuzz_number(Rng& rng) {
  using L = std::numeric_limits<T>;
  const double sign = uniform(rng, 0, 1) < 0.5 ? -1.0 : 1.0;
  const double pick = uniform(rng, 0, 1);
  if (pick < 0.4) return T(sign * uniform(rng, 0, 10));
  if (pick < 0.85) {
    const double e =
        uniform(rng, std::log10(double(L::denorm_min())), std::log10(double(L::max())));
    return T(sign * std::pow(10.0, e));
  }
  const T special[] = {T(0), L::denorm_min(), L::min(), L::max(), L::epsilon(), T(1)};
  return T(sign) * special[std::uniform_int_distribution<int>(0, 5)(rng)];
}

/// A Jacobian in T against the same closed form in long double, columns weighted by
/// param_scale() where they are parameters: within sqrt(eps) of T relative to its size, or to
/// the size `floor` of the terms it is the sum of where those cancel (the DS unprojection far
/// out, where the ray has all but reached its limit). The Jacobian tests measure the accuracy;
/// this catches what extreme magnitudes break: entries that underflow to zero or overflow.
template <class A, class B, class C>
bool jacobian_close(const A& a, const B& b, const C& col_scale, long double floor) {
  using T = typename A::Scalar;
  const auto scale = col_scale.template cast<long double>().asDiagonal();
  const long double nb = (b * scale).norm();
  const long double err = ((a.template cast<long double>() - b) * scale).norm();
  return err <= std::sqrt(eps<T>()) * (nb + floor);
}

/// Fuzzing every model with inputs of every magnitude: whenever the flag is true, the outputs
/// and both Jacobians are finite, the ray is unit and the output agrees with a long double
/// evaluation to the accuracy of the accuracy tests (rounding_error() below 4), the
/// Jacobians to sqrt(eps) — never a "valid" NaN, overflow or half-precise result.
TYPED_TEST(CameraValidity, ValidNeverComesWithANonFiniteOrInaccurateOutput) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  using ModelL = RebindT<Model, long double>;
  constexpr int kN = Model::kNumParams;
  Rng rng(12);
  int valid_project = 0, valid_unproject = 0;
  for (const auto& k : SpecOf<Model>::param_sets()) {
    const Model cam(k.template cast<T>());
    const ModelL cam_l = cast_model<long double>(cam);
    const Eigen::VectorXd k_scale = param_scale(k);
    const Eigen::Vector3d ones3 = Eigen::Vector3d::Ones();
    const Eigen::Vector2d ones2 = Eigen::Vector2d::Ones();
    for (int i = 0; i < 8000; ++i) {
      Eigen::Matrix<T, 3, 1> p(fuzz_number<T>(rng), fuzz_number<T>(rng), fuzz_number<T>(rng));
      if (i % 4 == 0) p = sample_point<Model>(rng, k, Band::kAll).template cast<T>() * p[0];
      Eigen::Matrix<T, 2, 1> uv;
      Eigen::Matrix<T, 2, 3> d_p;
      Eigen::Matrix<T, 2, kN> d_k;
      if (cam.project(p, uv, &d_p, &d_k)) {
        ++valid_project;
        const std::string at = "point " + str(p.template cast<double>());
        ASSERT_TRUE(uv.allFinite() && d_p.allFinite() && d_k.allFinite()) << at;
        ASSERT_LE(rounding_error<ProjectOp>(cam, p), 4) << at;
        const Eigen::Matrix<long double, 3, 1> p_l = p.template cast<long double>();
        Eigen::Matrix<long double, 2, 1> uv_l;
        Eigen::Matrix<long double, 2, 3> d_p_l;
        Eigen::Matrix<long double, 2, kN> d_k_l;
        cam_l.project(p_l, uv_l, &d_p_l, &d_k_l);
        ASSERT_TRUE(jacobian_close(d_p, d_p_l, ones3, 0) && jacobian_close(d_k, d_k_l, k_scale, 0))
            << at;
      }
      Eigen::Matrix<T, 2, 1> pixel = cam.params().template segment<2>(2);
      pixel += Eigen::Matrix<T, 2, 1>(fuzz_number<T>(rng), fuzz_number<T>(rng));
      Eigen::Matrix<T, 3, 1> ray;
      Eigen::Matrix<T, 3, 2> d_uv;
      Eigen::Matrix<T, 3, kN> d_rk;
      if (cam.unproject(pixel, ray, &d_uv, &d_rk)) {
        ++valid_unproject;
        const std::string at = "pixel " + str(pixel.template cast<double>());
        ASSERT_TRUE(ray.allFinite() && d_uv.allFinite() && d_rk.allFinite()) << at;
        ASSERT_NEAR(double(ray.norm()), 1.0, 4 * eps<T>()) << at;
        ASSERT_LE(rounding_error<UnprojectOp>(cam, pixel), 4) << at;
        const Eigen::Matrix<long double, 2, 1> pixel_l = pixel.template cast<long double>();
        Eigen::Matrix<long double, 3, 1> ray_l;
        Eigen::Matrix<long double, 3, 2> d_uv_l;
        Eigen::Matrix<long double, 3, kN> d_rk_l;
        cam_l.unproject(pixel_l, ray_l, &d_uv_l, &d_rk_l);
        // A unit ray moves by about 1 / (1 + |m|) when m moves by 1 (fx pixels).
        const long double m = ((pixel_l - cam_l.params().template segment<2>(2)).array() /
                               cam_l.params().template head<2>().array())
                                  .matrix()
                                  .norm();
        const long double floor = 1 / (1 + m);
        ASSERT_TRUE(jacobian_close(d_uv, d_uv_l, ones2, floor / cam_l.params()[0]) &&
                    jacobian_close(d_rk, d_rk_l, k_scale, floor))
            << at;
      }
    }
  }
  // The fuzzing reached valid inputs of both kinds (not only rejections).
  EXPECT_GT(valid_project, 1000);
  EXPECT_GT(valid_unproject, 1000);
}

// ---- AnyCamera -------------------------------------------------------------------------------

template <class Model>
class AnyCameraWraps : public ::testing::Test {};
TYPED_TEST_SUITE(AnyCameraWraps, AllModels);

/// from_name() builds every model; the wrapper then gives exactly the model's numbers, with
/// fixed, dynamic and row-major-map Jacobians.
TYPED_TEST(AnyCameraWraps, TheSameNumbersAsTheModel) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  using Any = AnyCamera<T>;
  constexpr int kN = Model::kNumParams;
  Rng rng(13);
  for (const auto& k : SpecOf<Model>::param_sets()) {
    const Model cam(k.template cast<T>());
    const Any any = Any::from_name(Model::kName, typename Any::ParamsX(cam.params()));
    EXPECT_EQ(any.name(), Model::kName);
    EXPECT_EQ(any.num_params(), kN);
    EXPECT_EQ(any.params(), typename Any::ParamsX(cam.params()));
    EXPECT_TRUE(any.params_valid());
    ASSERT_NE(any.template get_if<Model>(), nullptr);
    EXPECT_EQ(any.template get_if<Model>()->params(), cam.params());
    const Any wrapped = cam;  // implicit from a model
    EXPECT_EQ(wrapped.name(), Model::kName);
    for (int i = 0; i < 20; ++i) {
      const Eigen::Matrix<T, 3, 1> p = sample_point<Model>(rng, k, Band::kAll).template cast<T>();
      Eigen::Matrix<T, 2, 1> uv, uv_any;
      Eigen::Matrix<T, 2, 3> d_p, d_p_any;
      Eigen::Matrix<T, 2, kN> d_k;
      Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> d_k_any;
      ASSERT_TRUE(cam.project(p, uv, &d_p, &d_k));
      ASSERT_TRUE(any.project(p, uv_any, &d_p_any, &d_k_any));
      EXPECT_EQ(uv_any, uv);
      EXPECT_EQ(d_p_any, d_p);
      EXPECT_EQ(d_k_any, d_k);
      T raw[2 * kN];
      Eigen::Map<Eigen::Matrix<T, 2, Eigen::Dynamic, Eigen::RowMajor>> map_k(raw, 2, kN);
      ASSERT_TRUE(any.project(p, uv_any, static_cast<Eigen::Matrix<T, 2, 3>*>(nullptr), &map_k));
      EXPECT_EQ((Eigen::Matrix<T, 2, kN>(map_k)), d_k);
      ASSERT_TRUE(any.project(p, uv_any));
      EXPECT_EQ(uv_any, uv);

      Eigen::Matrix<T, 3, 1> ray, ray_any;
      Eigen::Matrix<T, 3, 2> d_uv, d_uv_any;
      Eigen::Matrix<T, 3, kN> d_rk;
      Eigen::Matrix<T, 3, Eigen::Dynamic> d_rk_any;
      ASSERT_TRUE(cam.unproject(uv, ray, &d_uv, &d_rk));
      ASSERT_TRUE(any.unproject(uv, ray_any, &d_uv_any, &d_rk_any));
      EXPECT_EQ(ray_any, ray);
      EXPECT_EQ(d_uv_any, d_uv);
      EXPECT_EQ(d_rk_any, d_rk);
    }
    // Invalid inputs stay invalid through the wrapper.
    Eigen::Matrix<T, 2, 1> uv;
    EXPECT_FALSE(any.project(Eigen::Matrix<T, 3, 1>::Zero().eval(), uv));
  }
}

/// "what went wrong" in the message, for every mistake from_name() and the Jacobians catch.
void expect_invalid_argument(const std::function<void()>& f,
                             const std::vector<std::string>& fragments) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    for (const auto& fragment : fragments) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos)
          << "'" << e.what() << "' lacks '" << fragment << "'";
    }
  }
}

TEST(AnyCameraFactory, WrongNameOrParameterCountIsAClearError) {
  using Any = AnyCamera<double>;
  const Any::ParamsX four = Eigen::Vector4d(300, 300, 320, 240);
  for (const std::string name : {"fisheye", "DS", "", "pinhole "}) {
    expect_invalid_argument([&] { Any::from_name(name, four); },
                            {"unknown camera model '" + name + "'", "'pinhole'", "'equidistant'",
                             "'ds'", "'cc'", "'ec'", "'kb4'"});
  }
  expect_invalid_argument([&] { Any::from_name("ds", four); },
                          {"'ds'", "takes 6 parameters", "got 4"});
  expect_invalid_argument([&] { Any::from_name("pinhole", Any::ParamsX(0)); },
                          {"'pinhole'", "takes 4 parameters", "got 0"});
  expect_invalid_argument([&] { Any::from_name("kb4", Eigen::VectorXd::Ones(9)); },
                          {"'kb4'", "takes 8 parameters", "got 9"});
  // Every name with its own count works.
  for (const auto& [name, n] : std::vector<std::pair<std::string, int>>{
           {"pinhole", 4}, {"equidistant", 4}, {"ds", 6}, {"cc", 4}, {"ec", 4}, {"kb4", 8}}) {
    Any::ParamsX k = Any::ParamsX::Zero(n);
    k.head<4>() << 300, 300, 320, 240;
    EXPECT_EQ(Any::from_name(name, k).name(), name);
  }
}

TEST(AnyCameraFactory, AParameterJacobianOfTheWrongShapeIsAClearError) {
  const auto any = AnyCamera<double>::from_name("ds", examples::lens("mv_2p4mp_195").params());
  Eigen::Vector2d uv;
  Eigen::Vector3d ray;
  double raw[3 * 8];
  Eigen::Map<Eigen::Matrix<double, 2, Eigen::Dynamic, Eigen::RowMajor>> too_small(raw, 2, 4);
  expect_invalid_argument(
      [&] {
        any.project(Eigen::Vector3d(0.1, 0.2, 1), uv,
                    static_cast<Eigen::Matrix<double, 2, 3>*>(nullptr), &too_small);
      },
      {"parameter Jacobian is 2x4", "'ds' needs 2x6"});
  Eigen::Map<Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>> too_large(raw, 3, 8);
  expect_invalid_argument(
      [&] {
        any.unproject(Eigen::Vector2d(900, 600), ray,
                      static_cast<Eigen::Matrix<double, 3, 2>*>(nullptr), &too_large);
      },
      {"parameter Jacobian is 3x8", "'ds' needs 3x6"});
}

}  // namespace
}  // namespace fishproj::test
