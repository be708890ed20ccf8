// Tests of the spatial-extent metrics and the hybrid choice (fishproj/pose/extent.hpp,
// fishproj/pose/hybrid.hpp) against closed-form angles.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fishproj/pose/extent.hpp>
#include <fishproj/pose/hybrid.hpp>
#include <limits>
#include <random>
#include <stdexcept>

#include "lenses.hpp"

namespace fishproj {
namespace {

constexpr double kPi = EIGEN_PI;
constexpr double kDeg = kPi / 180.0;

Eigen::Vector3d in_xz_plane(double angle_deg, double distance) {
  return distance * Eigen::Vector3d(std::sin(angle_deg * kDeg), 0, std::cos(angle_deg * kDeg));
}

TEST(Mpja, ClosedFormAngles) {
  Eigen::Matrix3Xd joints(3, 5);
  for (int j = 0; j < 5; ++j) joints.col(j) = in_xz_plane(-50 + 30.0 * j, 800 + 300.0 * j);
  EXPECT_NEAR(mpja(joints), 120 * kDeg, 1e-15);
  // Beyond 180 degrees of arc the widest pair is the one closest to opposite.
  joints.col(4) = in_xz_plane(200, 1000);
  EXPECT_NEAR(mpja(joints), 170 * kDeg, 1e-14);  // 10 and 200
  // Accurate near 0 and pi, where acos(a . b) is not (it loses half the digits).
  Eigen::Matrix<double, 3, 2> pair;
  pair << 1, -1, 0, 1e-7, 0, 0;
  EXPECT_NEAR(mpja(pair), kPi - 1e-7, 1e-15);
  pair << 2, 3, 0, 3e-9, 0, 0;
  EXPECT_NEAR(mpja(pair), 1e-9, 1e-24);
}

TEST(Mpja, BadInputThrows) {
  Eigen::Matrix3Xd joints = Eigen::Matrix3Xd::Ones(3, 3);
  EXPECT_THROW(mpja(Eigen::Matrix3Xd(joints.leftCols<1>())), std::invalid_argument);
  joints.col(1).setZero();  // a joint at the camera centre has no direction
  EXPECT_THROW(mpja(joints), std::invalid_argument);
  joints.col(1) << 1, std::numeric_limits<double>::quiet_NaN(), 1;
  EXPECT_THROW(mpja(joints), std::invalid_argument);
}

TEST(Comd, MeanDistance) {
  Eigen::Matrix3d joints;
  joints.col(0) = in_xz_plane(10, 1000);
  joints.col(1) = Eigen::Vector3d(0, -2000, 0);
  joints.col(2) = Eigen::Vector3d(1800, 0, 2400);  // 3000
  EXPECT_DOUBLE_EQ(comd(joints), 2000);
  EXPECT_THROW(comd(Eigen::Matrix3Xd(3, 0)), std::invalid_argument);
}

/// A box of half-size (a, b) px centred on the principal point (cx, cy).
Box centred_box(double cx, double cy, double a, double b) {
  return Box{cx - a, cy - b, 2 * a, 2 * b};
}

TEST(Mbba, PinholeInputOppositeCorners) {
  const Pinhole<double> camera(Eigen::Vector4d(500, 500, 499.5, 399.5));
  const double a = 300, b = 200;
  // Opposite corners, (+-a, +-b, f): 2 atan(|(a, b)| / f); wider than the side midpoints'
  // 2 atan(a / f).
  EXPECT_NEAR(mbba(camera, centred_box(499.5, 399.5, a, b)), 2 * std::atan(std::hypot(a, b) / 500),
              1e-15);
}

TEST(Mbba, EquidistantInputAngleIsProportionalToRadius) {
  const double f = 300;
  const Equidistant<double> camera(Eigen::Vector4d(f, f, 640, 480));
  // Corner radius a sqrt(2) = f * 80 deg: the opposite corners span 160 degrees.
  const double a = f * 80 * kDeg / std::sqrt(2.0);
  EXPECT_NEAR(mbba(camera, centred_box(640, 480, a, a)), 160 * kDeg, 1e-13);
  // A wide, flat box: the corner angle is |(a, b)| / f each side.
  EXPECT_NEAR(mbba(camera, centred_box(640, 480, 400, 30)), 2 * std::hypot(400.0, 30.0) / f, 1e-13);
  // Corners 100 degrees off the axis: opposite corners, 200 degrees of arc, are 160 apart;
  // still wider than the side midpoints (2 * 100 / sqrt(2) = 141.4) and adjacent corners
  // (spherical law of cosines: cos g = cos^2 t + sin^2 t cos 90, 88.3).
  const double t = 100 * kDeg, side = f * t / std::sqrt(2.0);
  const double adjacent = std::acos(std::cos(t) * std::cos(t));
  const double expected = std::max({2 * kPi - 2 * t, 2 * t / std::sqrt(2.0), adjacent});
  EXPECT_NEAR(mbba(camera, centred_box(640, 480, side, side)), expected, 1e-13);
}

// Why MBBA includes the side midpoints: a flat box whose side midpoints are 90 degrees off the
// axis left and right (antipodal rays, 180 degrees) while its corners, 100 degrees off, wrap
// around to 160.
TEST(Mbba, SideMidpointsCanBeWiderThanCorners) {
  const double f = 300;
  const Equidistant<double> camera(Eigen::Vector4d(f, f, 640, 480));
  const double a = f * 90 * kDeg, b = std::sqrt(std::pow(f * 100 * kDeg, 2) - a * a);
  const Box box = centred_box(640, 480, a, b);
  EXPECT_NEAR(mbba(camera, box), kPi, 1e-12);
  Eigen::Matrix<double, 3, 4> corners;
  for (int k = 0; k < 4; ++k) {
    Eigen::Vector3d ray;
    ASSERT_TRUE(camera.unproject(box.corners()[k], ray));
    corners.col(k) = ray;
  }
  EXPECT_NEAR(max_pairwise_angle(corners), 160 * kDeg, 1e-12);
}

TEST(Mbba, BadInputThrows) {
  const auto lens = examples::lens("mv_2p4mp_195").camera();
  EXPECT_THROW(mbba(lens, Box{0, 0, 0, 10}), std::invalid_argument);
  EXPECT_THROW(mbba(lens, Box{std::numeric_limits<double>::quiet_NaN(), 0, 10, 10}),
               std::invalid_argument);
  // Far outside the double sphere's image circle (alpha > 0.5): no ray.
  EXPECT_THROW(mbba(lens, Box{-5000, -5000, 100, 100}), std::invalid_argument);
  EXPECT_GT(mbba(lens, Box{100, 100, 1700, 1000}), 100 * kDeg);
}

/// A 195 deg circular fisheye: the TUM-VI lens's DS shape (xi = -0.172, alpha = 0.593) at
/// f = 267 px on a 1920 x 1200 sensor, whose image circle (97.5 deg off the axis, 538 px) lies
/// inside the sensor. Its unprojection ends at r^2 = 1 / (2 alpha - 1) (619 px, 126 deg off
/// the axis); the sensor's corners (1131 px) lie beyond.
DoubleSphere<double> circular_fisheye() {
  DoubleSphere<double>::Params k;
  k << 267, 267, 959.5, 599.5, -0.172, 0.593;
  return DoubleSphere<double>(k);
}

/// Where the segment from `from` (inside) to `to` (outside) crosses the rim of a DS camera's
/// domain of unprojection (fx = fy), and the ray there, from the unprojection of DESIGN.md at
/// its rim (1 - (2 alpha - 1) r^2 = 0): independent of the camera's own unproject().
Eigen::Vector3d ds_rim_ray(const DoubleSphere<double>& cam, const Eigen::Vector2d& from,
                           const Eigen::Vector2d& to) {
  const auto& k = cam.params();
  const double f = k[0], xi = k[4], alpha = k[5], r2 = 1 / (2 * alpha - 1);
  const Eigen::Vector2d a = (from - k.segment<2>(2)) / f, d = (to - from) / f;
  // |a + t d|^2 = r2, the root in (0, 1).
  const double qa = d.squaredNorm(), qb = 2 * a.dot(d), qc = a.squaredNorm() - r2;
  const double t = (-qb + std::sqrt(qb * qb - 4 * qa * qc)) / (2 * qa);
  const Eigen::Vector2d m = a + t * d;
  const double mz = (1 - alpha * alpha * r2) / (1 - alpha);
  const double s = (mz * xi + std::sqrt(mz * mz + (1 - xi * xi) * r2)) / (mz * mz + r2);
  return Eigen::Vector3d(s * m.x(), s * m.y(), s * mz - xi).normalized();
}

// A box at the top-left rim of a circular fisheye (a person lying close to the camera): its
// top-left corner lies beyond the lens's domain of unprojection, its centre and side midpoints
// inside. MBBA takes that corner where the box's half diagonal leaves the domain; the widest
// pair, 119 degrees, runs from there to the opposite corner.
TEST(Mbba, CornerBeyondTheDomainOfACircularFisheye) {
  const DoubleSphere<double> cam = circular_fisheye();
  const Box box{380, 150, 500, 500};
  Eigen::Vector3d ray;
  const auto corners = box.corners(), sides = box.side_midpoints();
  ASSERT_FALSE(cam.unproject(corners[0], ray));
  Eigen::Matrix<double, 3, 8> rays;
  rays.col(0) = ds_rim_ray(cam, box.center(), corners[0]);
  for (int k = 1; k < 4; ++k) {
    ASSERT_TRUE(cam.unproject(corners[std::size_t(k)], ray));
    rays.col(k) = ray;
  }
  for (int k = 0; k < 4; ++k) {
    ASSERT_TRUE(cam.unproject(sides[std::size_t(k)], ray));
    rays.col(4 + k) = ray;
  }
  // The reference: every pair by acos (far from 0 and pi here); the widest pair must involve
  // the corner beyond the domain, or this test would not see how it is taken.
  double expected = 0;
  int widest = -1;
  for (int i = 0; i < 8; ++i) {
    for (int j = i + 1; j < 8; ++j) {
      const double a = std::acos(std::clamp(rays.col(i).dot(rays.col(j)), -1.0, 1.0));
      if (a > expected) {
        expected = a;
        widest = i;
      }
    }
  }
  ASSERT_EQ(widest, 0);
  // Tolerance: the bisection ends within 3e-7 px of the rim, where the ray moves as the square
  // root of the distance to it (d ray / d uv is infinite there): about 3e-5 rad.
  EXPECT_NEAR(mbba(cam, box), expected, 1e-4);
  EXPECT_NEAR(expected, 118.8 * kDeg, 0.1 * kDeg);

  // No jump where the corner crosses the rim: the box moved right by 0.01 px at a time, from
  // its corner beyond the domain to inside it. Near the rim the corner's ray moves by up to
  // 2e-3 rad per 0.01 px (the square root); leaving the corner out, or a wrong replacement,
  // would jump by degrees.
  Box moving = box;
  while (!cam.unproject(moving.corners()[0], ray)) moving.x += 0.25;
  moving.x -= 0.3;
  double previous = mbba(cam, moving);
  for (int i = 0; i < 60; ++i) {
    moving.x += 0.01;
    const double now = mbba(cam, moving);
    EXPECT_LT(std::abs(now - previous), 5e-3) << "at x = " << moving.x;
    previous = now;
  }

  // The points the crop needs must unproject: a box whose left side midpoint lies beyond the
  // domain (785 px from the centre) has no MBBA.
  EXPECT_THROW(mbba(cam, Box{200, 150, 500, 500}), std::invalid_argument);
}

TEST(Hybrid, SwitchesAtTheThreshold) {
  const HybridRule rule;  // PH below 110 degrees, DS from 110 on
  EXPECT_EQ(rule.choose(109.999 * kDeg), Projection::kPinhole);
  EXPECT_EQ(rule.choose(110 * kDeg), Projection::kDoubleSphere);
  EXPECT_EQ(rule.choose(150 * kDeg), Projection::kDoubleSphere);
  EXPECT_EQ(rule.choose(0), Projection::kPinhole);
  EXPECT_THROW(rule.choose(std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);

  const HybridRule custom =
      HybridRule::degrees(135, Projection::kEquidistant, Projection::kEquidistantCylindrical);
  EXPECT_EQ(custom.choose(134.9 * kDeg), Projection::kEquidistant);
  EXPECT_EQ(custom.choose(135.1 * kDeg), Projection::kEquidistantCylindrical);
  EXPECT_EQ(hybrid_name(rule), "H_MBBA_110");
  EXPECT_EQ(hybrid_name(HybridRule::degrees(135)), "H_MBBA_135");
  EXPECT_EQ(hybrid_name(custom, "MPJA"), "H_MPJA_135_EF_EC");

  // From a box, through MBBA: an equidistant input where MBBA = 2 * corner radius / f.
  const double f = 300;
  const Equidistant<double> camera(Eigen::Vector4d(f, f, 640, 480));
  const auto box_of = [&](double mbba_deg) {
    const double a = f * mbba_deg / 2 * kDeg / std::sqrt(2.0);
    return centred_box(640, 480, a, a);
  };
  EXPECT_EQ(choose_projection(rule, camera, box_of(109.9)), Projection::kPinhole);
  EXPECT_EQ(choose_projection(rule, camera, box_of(110.1)), Projection::kDoubleSphere);
  EXPECT_EQ(choose_projection(HybridRule::degrees(135), camera, box_of(134.9)),
            Projection::kPinhole);
  EXPECT_EQ(choose_projection(HybridRule::degrees(135), camera, box_of(135.1)),
            Projection::kDoubleSphere);
}

}  // namespace
}  // namespace fishproj
