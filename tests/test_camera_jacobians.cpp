// fishproj — wide-angle camera geometry. BSD-3-Clause.
// The closed-form Jacobians of every camera model, point and parameter, project and unproject,
// against ceres::Jet autodiff and central differences: at thousands of seeded points over the
// whole valid domain, within 1 degree of its boundary, and down every power of ten onto the
// optical axis. Also: the Jacobian arguments in Ceres's layout (row-major maps over raw
// arrays), and every member compiled and run with ceres::Jet.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <fishproj/fishproj.hpp>
#include <limits>
#include <string>

#include "camera_test_utils.hpp"

namespace fishproj::test {
namespace {

// Every member of every model compiles for ceres::Jet (Sophus test_so3 style); the member
// templates project / unproject are compiled for Jets with and without Jacobians by the
// JetsRunEveryMember test below.
using Jet4 = ceres::Jet<double, 4>;
}  // namespace
}  // namespace fishproj::test

template class fishproj::Pinhole<fishproj::test::Jet4>;
template class fishproj::Equidistant<fishproj::test::Jet4>;
template class fishproj::DoubleSphere<fishproj::test::Jet4>;
template class fishproj::CentralCylindrical<fishproj::test::Jet4>;
template class fishproj::EquidistantCylindrical<fishproj::test::Jet4>;
template class fishproj::KannalaBrandt4<fishproj::test::Jet4>;
template class fishproj::AnyCamera<fishproj::test::Jet4>;

namespace fishproj::test {
namespace {

template <class T>
constexpr bool kIsDouble = std::is_same_v<T, double>;

/// Tolerances, relative to the size of the Jacobian (see relative_error):
/// - closed form (in T) vs autodiff (in long double): both are exact derivatives, so they
///   differ by the rounding of T only. A term takes a few roundings (KB4's theta^8 about ten,
///   measured up to 7 eps), and the rounding is amplified by the conditioning kappa of the
///   Jacobian (see jacobian_condition: up to 3e5 next to the rim of the DS and KB4
///   unprojection, where d ray / d uv has a square-root singularity). The error divided by
///   (1 + kappa) stays below 16 eps of T; a wrong term, or a series one order short, is
///   thousands of eps.
/// - autodiff vs central differences (double): the 5-point stencil with steps of 1e-6 of the
///   input's scale has truncation error ~1e-24 times the fifth derivative and rounding error
///   ~eps / 1e-6 = 2e-10; next to a boundary, where its step shrinks to fit, it was measured
///   up to 7e-8.
template <class T>
double closed_form_tolerance() {
  return 16 * double(std::numeric_limits<T>::epsilon());
}
constexpr double kCentralDifferenceTolerance = 1e-6;

/// Checks one input three ways and keeps the largest errors.
template <class Op, class Model>
struct JacobianCheck {
  using T = typename Model::Scalar;
  using ModelD = RebindT<Model, double>;
  MaxError closed_x, closed_k, numeric_x, numeric_k;
  int invalid = 0, checked = 0;

  /// Central differences only where the stencil (1e-6 of the input's scale) cannot reach
  /// across a singularity that the validity flag does not mark.
  void run(const Model& cam, const Eigen::Matrix<double, Op::kIn, 1>& input,
           bool with_central_differences = true) {
    // The input as T sees it, so that rounding the input to float is not counted as error.
    const Eigen::Matrix<double, Op::kIn, 1> x = input.template cast<T>().template cast<double>();
    const ModelD cam_d = cast_model<double>(cam);
    const auto cf = closed_form<Op>(cam, x);
    const auto ad = autodiff<Op>(cam_d, x);
    const std::string where = "input " + str(x) + " params " + str(cam_d.params());
    ++checked;
    if (!cf.valid || !ad.valid) {
      ++invalid;
      closed_x.update(std::numeric_limits<double>::infinity(), "invalid at " + where);
      return;
    }
    const Eigen::VectorXd ones = Eigen::VectorXd::Ones(Op::kIn);
    const Eigen::VectorXd k_scale = param_scale(cam_d.params());
    // The closed form is held to the accuracy the conditioning at x allows.
    const double kappa = jacobian_condition<Op>(cam_d, x);
    closed_x.update(relative_error(cf.d_x, ad.d_x, ones) / (1 + kappa), where);
    closed_k.update(relative_error(cf.d_k, ad.d_k, k_scale) / (1 + kappa), where);
    if (kIsDouble<T> && with_central_differences) {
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
    EXPECT_EQ(invalid, 0) << "of " << checked << " inputs in the domain";
    EXPECT_LT(closed_x.value, closed_form_tolerance<T>()) << "d/d input, " << closed_x.where;
    EXPECT_LT(closed_k.value, closed_form_tolerance<T>()) << "d/d params, " << closed_k.where;
    EXPECT_LT(numeric_x.value, kCentralDifferenceTolerance) << "d/d input, " << numeric_x.where;
    EXPECT_LT(numeric_k.value, kCentralDifferenceTolerance) << "d/d params, " << numeric_k.where;
  }
};

template <class Model>
class CameraJacobians : public ::testing::Test {};
TYPED_TEST_SUITE(CameraJacobians, AllModels);

constexpr int kInteriorSamples = 1000;  // per parameter set, over the whole domain
constexpr int kBoundarySamples = 500;   // per parameter set, within 1 degree of the boundary

TYPED_TEST(CameraJacobians, ProjectAgreesWithAutodiffAndCentralDifferences) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  JacobianCheck<ProjectOp, Model> check;
  Rng rng(20240501);
  for (const auto& k : SpecOf<Model>::param_sets()) {
    const Model cam(k.template cast<T>());
    for (int i = 0; i < kInteriorSamples; ++i)
      check.run(cam, sample_point<Model>(rng, k, Band::kAll));
    for (int i = 0; i < kBoundarySamples; ++i)
      check.run(cam, sample_point<Model>(rng, k, Band::kBoundary));
  }
  check.expect_within_tolerance();
}

TYPED_TEST(CameraJacobians, UnprojectAgreesWithAutodiffAndCentralDifferences) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  using ModelD = RebindT<Model, double>;
  JacobianCheck<UnprojectOp, Model> check;
  Rng rng(20240502);
  for (const auto& k : SpecOf<Model>::param_sets()) {
    const Model cam(k.template cast<T>());
    const ModelD cam_d = cast_model<double>(cam);
    // Pixels over the whole unprojection domain, and the images of points near the boundary
    // of the projection domain.
    for (int i = 0; i < kInteriorSamples; ++i) check.run(cam, sample_pixel<Model>(rng, k));
    for (int i = 0; i < kBoundarySamples; ++i) {
      Eigen::Vector2d uv;
      ASSERT_TRUE(cam_d.project(sample_point<Model>(rng, k, Band::kBoundary), uv));
      check.run(cam, uv);
    }
  }
  check.expect_within_tolerance();
}

/// Offsets 10^-e for every e from 0 down to the smallest that T still represents.
template <class T>
std::vector<double> powers_of_ten_to_underflow() {
  std::vector<double> offsets;
  for (int e = 0; T(std::pow(10.0, -e)) > T(0); ++e) offsets.push_back(std::pow(10.0, -e));
  return offsets;
}

TYPED_TEST(CameraJacobians, DownEveryPowerOfTenOntoTheOpticalAxis) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  JacobianCheck<ProjectOp, Model> project_check;
  JacobianCheck<UnprojectOp, Model> unproject_check;
  for (const auto& k : SpecOf<Model>::param_sets()) {
    const Model cam(k.template cast<T>());
    // Pixel offsets from the principal point below the ulp of cx would vanish: the pixels
    // are taken with the principal point moved to the origin.
    auto k0 = k;
    k0[2] = k0[3] = 0;
    const Model cam0(k0.template cast<T>());
    // On the axis itself, then offsets in three directions (x only, y only, oblique).
    project_check.run(cam, Eigen::Vector3d(0, 0, 1));
    project_check.run(cam, Eigen::Vector3d(0, 0, 0.25));
    unproject_check.run(cam0, Eigen::Vector2d::Zero());
    for (double d : powers_of_ten_to_underflow<T>()) {
      for (const Eigen::Vector2d& dir :
           {Eigen::Vector2d(1, 0), Eigen::Vector2d(0, -1), Eigen::Vector2d(-0.6, 0.8)}) {
        project_check.run(cam, Eigen::Vector3d(d * dir[0], d * dir[1], 1));
        project_check.run(cam, Eigen::Vector3d(3 * d * dir[0], 3 * d * dir[1], 3));
        unproject_check.run(cam0, d * k[0] * dir);
      }
    }
  }
  project_check.expect_within_tolerance();
  unproject_check.expect_within_tolerance();
}

TYPED_TEST(CameraJacobians, DownEveryPowerOfTenOntoThePolesOfTheCylinder) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  if constexpr (SpecOf<Model>::kShape == Shape::kCylinder) {
    JacobianCheck<ProjectOp, Model> check;
    for (const auto& k : SpecOf<Model>::param_sets()) {
      const Model cam(k.template cast<T>());
      // Down to 1e3 eps off the pole (the domain ends at eps); the stencil of the central
      // differences would reach across the pole below 1e-3, where the 1-degree band ends.
      for (double d = 0.1; d > 1e3 * double(std::numeric_limits<T>::epsilon()); d *= 0.1) {
        for (const double y : {1.0, -1.0}) {
          check.run(cam, Eigen::Vector3d(0.6 * d, y, 0.8 * d), d >= kMargin);
          check.run(cam, Eigen::Vector3d(-d, 2 * y, 0), d >= kMargin);
        }
      }
    }
    check.expect_within_tolerance();
  }
}

/// Jacobians of every shape Ceres and users hand in give the same numbers through Op
/// (project or unproject): row-major maps over raw arrays (Ceres's layout), column-major
/// matrices, blocks of a larger matrix, dynamic matrices; either Jacobian alone; typed null
/// pointers (Ceres passes null for blocks it does not need). The output does not depend on
/// which Jacobians are asked for.
template <class Op, class Model>
void expect_every_layout_agrees(const Model& cam,
                                const Eigen::Matrix<typename Model::Scalar, Op::kIn, 1>& x) {
  using T = typename Model::Scalar;
  constexpr int kIn = Op::kIn, kOut = Op::kOut, kN = Model::kNumParams;
  using Y = Eigen::Matrix<T, kOut, 1>;
  using DX = Eigen::Matrix<T, kOut, kIn>;
  using DK = Eigen::Matrix<T, kOut, kN>;
  using RowMajorDX = Eigen::Matrix<T, kOut, kIn, Eigen::RowMajor>;
  using RowMajorDK = Eigen::Matrix<T, kOut, kN, Eigen::RowMajor>;
  Y y, y_plain;
  DX d_x;
  DK d_k;
  ASSERT_TRUE(Op::call(cam, x, y, &d_x, &d_k));
  ASSERT_TRUE(Op::call(cam, x, y_plain));
  EXPECT_EQ(y, y_plain);

  T raw_x[kOut * kIn], raw_k[kOut * kN], raw_y[kOut];
  Eigen::Map<RowMajorDX> map_x(raw_x);
  Eigen::Map<RowMajorDK> map_k(raw_k);
  Eigen::Map<Y> map_y(raw_y);
  ASSERT_TRUE(Op::call(cam, x, map_y, &map_x, &map_k));
  EXPECT_EQ(Y(map_y), y);
  EXPECT_EQ(RowMajorDX(map_x), RowMajorDX(d_x));
  EXPECT_EQ(RowMajorDK(map_k), RowMajorDK(d_k));

  Eigen::Matrix<T, kOut + 2, kIn + kN> big = Eigen::Matrix<T, kOut + 2, kIn + kN>::Zero();
  auto block_x = big.template block<kOut, kIn>(1, 0);
  auto block_k = big.template block<kOut, kN>(1, kIn);
  ASSERT_TRUE(Op::call(cam, x, y, &block_x, &block_k));
  EXPECT_EQ(block_x, d_x);
  EXPECT_EQ(block_k, d_k);
  EXPECT_TRUE(big.row(0).isZero(0) && big.row(kOut + 1).isZero(0)) << "wrote outside";

  DX only_x;
  Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> only_k(kOut, kN);
  ASSERT_TRUE(Op::call(cam, x, y, &only_x));
  EXPECT_EQ(only_x, d_x);
  ASSERT_TRUE(Op::call(cam, x, y, static_cast<DX*>(nullptr), &only_k));
  EXPECT_EQ(only_k, d_k);
  ASSERT_TRUE(Op::call(cam, x, y, static_cast<Eigen::Map<RowMajorDX>*>(nullptr),
                       static_cast<Eigen::Map<RowMajorDK>*>(nullptr)));
  EXPECT_EQ(y, y_plain);
}

TYPED_TEST(CameraJacobians, EveryJacobianLayoutGivesTheSameNumbers) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  Rng rng(20240503);
  for (const auto& k : SpecOf<Model>::param_sets()) {
    const Model cam(k.template cast<T>());
    for (int i = 0; i < 50; ++i) {
      const Eigen::Matrix<T, 3, 1> p = sample_point<Model>(rng, k, Band::kAll).template cast<T>();
      expect_every_layout_agrees<ProjectOp>(cam, p);
      Eigen::Matrix<T, 2, 1> uv;
      ASSERT_TRUE(cam.project(p, uv));
      expect_every_layout_agrees<UnprojectOp>(cam, uv);
    }
  }
}

/// The scalar parts of a Jet matrix.
template <class J, int R, int C>
Eigen::Matrix<double, R, C> scalar_part(const Eigen::Matrix<J, R, C>& m) {
  return m.unaryExpr([](const J& x) { return x.a; });
}

/// A model instantiated with ceres::Jet (explicitly above) runs every member: project and
/// unproject with both Jacobians, which then hold the double closed form in their scalar
/// parts; the Jet derivatives of the outputs are the closed-form point Jacobians.
template <class ModelD>
void expect_jet_model_matches_double(const ModelD& cam) {
  using J = Jet4;
  constexpr int kN = ModelD::kNumParams;
  using ModelJ = RebindT<ModelD, J>;
  const ModelJ cam_j = cast_model<J>(cam);
  EXPECT_EQ(cam_j.params_valid(), cam.params_valid());
  EXPECT_STREQ(ModelJ::kName, ModelD::kName);
  Rng rng(20240504);
  // Jet arithmetic rounds differently from double (a / b is a * (1 / b), and its atan2 and
  // sqrt take other paths): the scalar parts agree to a few ulp of the terms, 1e-12 relative
  // leaves room for cancellations at the sample points. The output derivatives are a second,
  // independent evaluation of the same Jacobian (see the autodiff tolerance above).
  const double tol = 1e-12;
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(kN);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d p = sample_point<ModelD>(rng, cam.params(), Band::kAll);
    Eigen::Matrix<J, 3, 1> p_j;
    for (int r = 0; r < 3; ++r) p_j[r] = J(p[r], r);
    Eigen::Matrix<J, 2, 1> uv_j;
    Eigen::Matrix<J, 2, 3> d_p_j;
    Eigen::Matrix<J, 2, kN> d_k_j;
    ASSERT_TRUE(cam_j.project(p_j, uv_j, &d_p_j, &d_k_j));
    const auto cf = closed_form<ProjectOp>(cam, p);
    EXPECT_LT((scalar_part(uv_j) - cf.y).norm(), tol * cam.params().norm());
    EXPECT_LT(relative_error(scalar_part(d_p_j), cf.d_x, ones.head<3>()), tol);
    EXPECT_LT(relative_error(scalar_part(d_k_j), cf.d_k, ones), tol);
    Eigen::Matrix<double, 2, 3> d_uv_autodiff;
    for (int r = 0; r < 2; ++r) d_uv_autodiff.row(r) = uv_j[r].v.template head<3>();
    EXPECT_LT(relative_error(d_uv_autodiff, cf.d_x, ones.head<3>()), tol);

    Eigen::Matrix<J, 2, 1> uv_in;
    for (int r = 0; r < 2; ++r) uv_in[r] = J(cf.y[r], r);
    Eigen::Matrix<J, 3, 1> ray_j;
    Eigen::Matrix<J, 3, 2> d_uv_j;
    Eigen::Matrix<J, 3, kN> d_rk_j;
    ASSERT_TRUE(cam_j.unproject(uv_in, ray_j, &d_uv_j, &d_rk_j));
    const auto cu = closed_form<UnprojectOp>(cam, cf.y);
    EXPECT_LT((scalar_part(ray_j) - cu.y).norm(), tol);
    EXPECT_LT(relative_error(scalar_part(d_uv_j), cu.d_x, ones.head<2>()), tol);
    EXPECT_LT(relative_error(scalar_part(d_rk_j), cu.d_k, ones), tol);
    Eigen::Matrix<double, 3, 2> d_ray_autodiff;
    for (int r = 0; r < 3; ++r) d_ray_autodiff.row(r) = ray_j[r].v.template head<2>();
    EXPECT_LT(relative_error(d_ray_autodiff, cu.d_x, ones.head<2>()), tol);
    // And without Jacobians.
    ASSERT_TRUE(cam_j.project(p_j, uv_j));
    ASSERT_TRUE(cam_j.unproject(uv_in, ray_j));
  }
}

TEST(CameraJets, EveryMemberRunsWithJets) {
  expect_jet_model_matches_double(Pinhole<double>(Spec<Pinhole<double>>::param_sets()[0]));
  expect_jet_model_matches_double(Equidistant<double>(Spec<Equidistant<double>>::param_sets()[0]));
  expect_jet_model_matches_double(
      DoubleSphere<double>(Spec<DoubleSphere<double>>::param_sets()[0]));
  expect_jet_model_matches_double(
      CentralCylindrical<double>(Spec<CentralCylindrical<double>>::param_sets()[0]));
  expect_jet_model_matches_double(
      EquidistantCylindrical<double>(Spec<EquidistantCylindrical<double>>::param_sets()[0]));
  expect_jet_model_matches_double(
      KannalaBrandt4<double>(Spec<KannalaBrandt4<double>>::param_sets()[0]));
  // DoubleSphere's extra member, and AnyCamera's.
  const auto ds = cast_model<Jet4>(DoubleSphere<double>(examples::lens("mv_2p4mp_195").params()));
  EXPECT_NEAR(ds.projection_bound().a,
              DoubleSphere<double>(examples::lens("mv_2p4mp_195").params()).projection_bound(),
              1e-15);
  const auto any = AnyCamera<Jet4>::from_name("ds", ds.params());
  EXPECT_EQ(any.name(), "ds");
  EXPECT_EQ(any.num_params(), 6);
  EXPECT_TRUE(any.params_valid());
  Eigen::Matrix<Jet4, 3, 1> p(Jet4(0.1, 0), Jet4(-0.2, 1), Jet4(1, 2));
  Eigen::Matrix<Jet4, 2, 1> uv_any, uv_ds;
  Eigen::Matrix<Jet4, 2, 3> d_p;
  Eigen::Matrix<Jet4, Eigen::Dynamic, Eigen::Dynamic> d_k;
  ASSERT_TRUE(any.project(p, uv_any, &d_p, &d_k));
  ASSERT_TRUE(ds.project(p, uv_ds));
  EXPECT_EQ(d_k.rows(), 2);
  EXPECT_EQ(d_k.cols(), 6);
  for (int r = 0; r < 2; ++r) EXPECT_EQ(uv_any[r], uv_ds[r]);
  Eigen::Matrix<Jet4, 3, 1> ray;
  Eigen::Matrix<Jet4, 3, 2> d_uv;
  Eigen::Matrix<Jet4, 3, Eigen::Dynamic> d_rk;
  ASSERT_TRUE(any.unproject(uv_any, ray, &d_uv, &d_rk));
  EXPECT_EQ(d_rk.cols(), 6);
}

}  // namespace
}  // namespace fishproj::test
