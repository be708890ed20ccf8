// look_at, level_rotation, is_rotation and angle_between, for float, double and ceres::Jet.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fishproj/fishproj.hpp>
#include <random>

namespace {

template <class T>
class Geometry : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
TYPED_TEST_SUITE(Geometry, Scalars);

template <class T>
using Vec3 = Eigen::Matrix<T, 3, 1>;

/// Tolerance: a few hundred ulps of T for compositions of normalisations and cross products.
template <class T>
T tolerance() {
  return T(300) * Eigen::NumTraits<T>::epsilon();
}

/// look_at gives a proper rotation whose third row is the forward direction, whose x axis is
/// perpendicular to up (no roll) and whose y axis points away from up, for directions all over
/// the sphere and up vectors other than the default.
TYPED_TEST(Geometry, LookAtIsRollFree) {
  using T = TypeParam;
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 1);
  for (int i = 0; i < 2000; ++i) {
    const Vec3<T> forward = Vec3<double>(g(rng), g(rng), g(rng)).cast<T>() * T(3);
    const Vec3<T> up =
        i % 2 ? fishproj::image_up<T>() : Vec3<T>(Vec3<double>(g(rng), g(rng), g(rng)).cast<T>());
    if (fishproj::angle_between<T>(forward, up) < T(0.01) ||
        fishproj::angle_between<T>(forward, up) > T(M_PI - 0.01)) {
      continue;  // the fallback has its own test
    }
    const Eigen::Matrix<T, 3, 3> R = fishproj::look_at<T>(forward, up);
    ASSERT_TRUE(fishproj::is_rotation<T>(R, tolerance<T>()));
    EXPECT_LT((R * forward.normalized() - Vec3<T>(T(0), T(0), T(1))).norm(), tolerance<T>());
    EXPECT_LT(std::abs(R.row(0).dot(up.normalized())), tolerance<T>());
    EXPECT_LT(R.row(1).dot(up), T(0));
  }
}

/// Looking along the camera's own axis with the default up gives the identity.
TYPED_TEST(Geometry, LookAtAxisIsIdentity) {
  using T = TypeParam;
  const Eigen::Matrix<T, 3, 3> R = fishproj::look_at<T>(Vec3<T>(T(0), T(0), T(2)));
  EXPECT_LT((R - Eigen::Matrix<T, 3, 3>::Identity()).cwiseAbs().maxCoeff(), tolerance<T>());
}

/// Forward parallel to up: a valid rotation along forward, and the limit of looking ever
/// closer to up from the optical axis (the documented fallback).
TYPED_TEST(Geometry, LookAtParallelFallback) {
  using T = TypeParam;
  for (const T sign : {T(1), T(-1)}) {
    const Vec3<T> forward(T(0), -sign, T(0));  // along +up, then along -up
    const Eigen::Matrix<T, 3, 3> R = fishproj::look_at<T>(forward);
    ASSERT_TRUE(fishproj::is_rotation<T>(R, tolerance<T>()));
    EXPECT_LT((R.row(2).transpose() - forward).norm(), tolerance<T>());
    // Approach from the optical axis: tilt from +z towards forward by nearly 90 deg.
    const T a = T(M_PI / 2 - 1e-3);
    const Vec3<T> near = std::cos(a) * Vec3<T>(T(0), T(0), T(1)) + std::sin(a) * forward;
    const Eigen::Matrix<T, 3, 3> R_near = fishproj::look_at<T>(near);
    EXPECT_LT((R - R_near).cwiseAbs().maxCoeff(), T(2e-3));
  }
  // Optical axis parallel to up as well: up = z, looking along z.
  const Vec3<T> z(T(0), T(0), T(1));
  EXPECT_TRUE(fishproj::is_rotation<T>(fishproj::look_at<T>(z, z), tolerance<T>()));
}

TYPED_TEST(Geometry, IsRotation) {
  using T = TypeParam;
  const Eigen::Matrix<T, 3, 3> R =
      Eigen::AngleAxis<T>(T(0.8), Vec3<T>(T(1), T(2), T(-1)).normalized()).toRotationMatrix();
  EXPECT_TRUE(fishproj::is_rotation<T>(R, tolerance<T>()));
  EXPECT_FALSE(fishproj::is_rotation<T>(Eigen::Matrix<T, 3, 3>(-R), tolerance<T>()));  // det -1
  EXPECT_FALSE(fishproj::is_rotation<T>(Eigen::Matrix<T, 3, 3>(T(1.01) * R), T(1e-3)));
  Eigen::Matrix<T, 3, 3> nan = R;
  nan(1, 1) = std::numeric_limits<T>::quiet_NaN();
  EXPECT_FALSE(fishproj::is_rotation<T>(nan));
}

/// angle_between is accurate where acos is not: nearly parallel and antiparallel vectors,
/// down every power of ten; independent of the vectors' lengths.
TYPED_TEST(Geometry, AngleBetweenNearlyParallel) {
  using T = TypeParam;
  const Vec3<T> a(T(1), T(0), T(0));
  for (int e = 1; e <= (std::is_same_v<T, float> ? 30 : 300); e += 1) {
    const T angle = std::pow(T(10), -T(e));
    const Vec3<T> b(std::cos(angle), std::sin(angle), T(0));
    EXPECT_NEAR(fishproj::angle_between<T>(a, b) / angle, T(1),
                T(4) * Eigen::NumTraits<T>::epsilon())
        << "1e-" << e;
    const Vec3<T> c(-std::cos(angle), std::sin(angle), T(0));
    EXPECT_NEAR(T(M_PI) - fishproj::angle_between<T>(a, c), angle,
                T(4) * Eigen::NumTraits<T>::epsilon() * T(M_PI));
  }
  EXPECT_NEAR(fishproj::angle_between<T>(T(7) * a, Vec3<T>(T(0), T(0), T(0.01))), T(M_PI / 2),
              tolerance<T>());
}

/// Every function compiles and differentiates with ceres::Jet: d(angle)/d(tilt) = 1.
TEST(GeometryJet, Derivatives) {
  using J = ceres::Jet<double, 1>;
  const J t(0.3, 0);
  const Eigen::Matrix<J, 3, 1> a(J(1), J(0), J(0)), b(cos(t), sin(t), J(0));
  const J angle = fishproj::angle_between<J>(a, b);
  EXPECT_NEAR(angle.a, 0.3, 1e-15);
  EXPECT_NEAR(angle.v[0], 1.0, 1e-15);
  const Eigen::Matrix<J, 3, 3> R = fishproj::look_at<J>(b);
  EXPECT_NEAR(R(2, 0).a, std::cos(0.3), 1e-15);
  EXPECT_NEAR(R(2, 0).v[0], -std::sin(0.3), 1e-15);
  EXPECT_TRUE(fishproj::is_rotation<J>(R, J(1e-12)));
}

/// The level frame of a tilted camera is the rotation by -tilt about the camera's x axis
/// (p_level = R p_cam: the optical axis points `tilt` below the horizon, y down), over the
/// whole range of tilts, looking straight down and up included; for the image's up it is the
/// identity.
TYPED_TEST(Geometry, LevelRotationOfATilt) {
  using T = TypeParam;
  for (int deg = -90; deg <= 90; deg += 15) {
    const double t = deg * M_PI / 180;
    const Eigen::Matrix<T, 3, 3> R = fishproj::level_rotation<T>(fishproj::up_for_tilt<T>(T(t)));
    const Eigen::Matrix3d expected =
        Eigen::AngleAxisd(-t, Eigen::Vector3d::UnitX()).toRotationMatrix();
    EXPECT_LT((R.template cast<double>() - expected).cwiseAbs().maxCoeff(),
              10 * double(tolerance<T>()))
        << deg;
    // The optical axis in the level frame: elevation `tilt`, azimuth 0.
    const Vec3<T> axis = R * Vec3<T>(T(0), T(0), T(1));
    EXPECT_NEAR(double(axis.y()), std::sin(t), 10 * double(tolerance<T>()));
  }
  EXPECT_LT(
      (fishproj::level_rotation<T>(fishproj::image_up<T>()) - Eigen::Matrix<T, 3, 3>::Identity())
          .cwiseAbs()
          .maxCoeff(),
      tolerance<T>());
}

/// For any up: a rotation whose y row is the world's down and whose z row (the heading) is
/// horizontal and leans towards the optical axis; the heading of a camera looking straight
/// down or up is the limit of tilting towards it without roll (checked 1e-3 rad short of it).
TYPED_TEST(Geometry, LevelRotationOfAnyUp) {
  using T = TypeParam;
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 1);
  for (int i = 0; i < 2000; ++i) {
    const Vec3<T> up = Vec3<double>(g(rng), g(rng), g(rng)).cast<T>() * T(2);
    const Eigen::Matrix<T, 3, 3> R = fishproj::level_rotation<T>(up);
    ASSERT_TRUE(fishproj::is_rotation<T>(R, tolerance<T>()));
    EXPECT_LT((R.row(1).transpose() + up.normalized()).norm(), tolerance<T>());
    EXPECT_LT(std::abs(R.row(2).dot(up)), 10 * tolerance<T>());
    EXPECT_GE(R(2, 2), T(0));  // the heading does not point behind the camera
  }
  for (const double sign : {1.0, -1.0}) {
    const Eigen::Matrix<T, 3, 3> at = fishproj::level_rotation<T>(Vec3<T>(T(0), T(0), T(-sign)));
    const Eigen::Matrix<T, 3, 3> near =
        fishproj::level_rotation<T>(fishproj::up_for_tilt<T>(T(sign * (M_PI / 2 - 1e-3))));
    EXPECT_LT((at - near).cwiseAbs().maxCoeff(), T(2e-3)) << sign;
  }
}

}  // namespace
