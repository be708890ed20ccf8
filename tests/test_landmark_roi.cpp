// Tests of the region of interest from a tracked person's landmarks
// (fishproj/pose/landmark_roi.hpp): Human3.6M skeletons standing and lying around a camera,
// anywhere on the sphere, against the region worked out here from the scene (the pelvis's ray,
// the world's up turned into the image, the widest joint); rays in place of 3D joints;
// invariance under rotations; and the cases without a region.
#include <gtest/gtest.h>

#include <cmath>
#include <fishproj/pose/landmark_roi.hpp>
#include <limits>
#include <random>
#include <stdexcept>

#include "skeleton.hpp"

namespace fishproj {
namespace {

namespace ex = fishproj::examples;
constexpr double kPi = EIGEN_PI;
constexpr double kDeg = kPi / 180.0;

/// A standing person (Human3.6M's joints in mm, camera frame) with the pelvis at `pelvis_cam`,
/// upright along `up_cam` (the world's up in the camera frame), and facing a random way.
ex::Pose standing_at(const Eigen::Vector3d& pelvis_cam, const Eigen::Vector3d& up_cam,
                     std::mt19937& rng) {
  ex::Pose body = ex::pose_from_angles(ex::PoseAngles{}, ex::random_body(rng));  // z up
  // A rotation taking the body's z onto up_cam, then a turn about it.
  const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), up_cam);
  const double turn = std::uniform_real_distribution<double>(-kPi, kPi)(rng);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(turn, up_cam.normalized()) * q.toRotationMatrix();
  return (R * body).colwise() + pelvis_cam;
}

/// Upright people all over the sphere around the camera, in front of it, beside it (90 deg) and
/// behind it (up to 160 deg off the axis), 1.5 to 6 m away, the world's up tilted every way:
/// the centre is the pelvis's ray (the hips are symmetric about it), up is the world's up
/// turned into the tangent at the centre (a standing person's shoulders are straight above
/// the pelvis), the radius 1.5 times the widest angle of a joint from the pelvis.
TEST(LandmarkRoi, StandingPeopleAllAroundTheCamera) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1, 1), dist(1500, 6000);
  int checked = 0;
  for (int k = 0; k < 300; ++k) {
    const double ux = u(rng), uy = u(rng), uz = u(rng);
    const Eigen::Vector3d up = Eigen::Vector3d(ux, uy, uz).normalized();
    // Directions with off-axis angles spread over [0, 160] degrees.
    const double off = 160 * kDeg * (k / 299.0), around = 2 * kPi * u(rng);
    const Eigen::Vector3d dir(std::sin(off) * std::cos(around), std::sin(off) * std::sin(around),
                              std::cos(off));
    if (std::abs(dir.dot(up)) > 0.95) continue;  // seen from above or below: see Degenerate
    const ex::Pose joints = standing_at(dist(rng) * dir, up, rng);
    const auto roi = roi_from_landmarks(joints, LandmarkRoiOptions::h36m());
    ASSERT_TRUE(roi) << k;
    const Eigen::Vector3d pelvis = joints.col(ex::h36m::kPelvis).normalized();
    EXPECT_LT(angle_between(roi->center, pelvis), 1e-12) << k;
    const Eigen::Vector3d want_up = (up - up.dot(pelvis) * pelvis).normalized();
    EXPECT_LT(angle_between(roi->up, want_up), 1e-9) << k;
    EXPECT_NEAR(roi->up.norm(), 1, 1e-12);
    EXPECT_NEAR(roi->up.dot(roi->center), 0, 1e-12);
    double widest = 0;
    for (int j = 0; j < joints.cols(); ++j) {
      const Eigen::Vector3d d = joints.col(j).normalized();
      widest = std::max(widest, std::acos(std::min(1.0, d.dot(pelvis))));
    }
    EXPECT_NEAR(roi->radius, 1.5 * widest, 1e-7) << k;
    ++checked;
  }
  EXPECT_GT(checked, 250);
}

/// A person lying on the floor, seen level from the side: the body's axis is horizontal, so
/// up in the crop is along the image's x (towards the head).
TEST(LandmarkRoi, LyingPersonIsRolled) {
  std::mt19937 rng(4);
  // The world's up is the camera's -y; the body lies along the camera's x, head to the right
  // (+x), 3 m ahead and 1 m below the camera.
  const ex::Pose joints =
      standing_at(Eigen::Vector3d(0, 1000, 3000), Eigen::Vector3d(1, 0, 0), rng);
  const auto roi = roi_from_landmarks(joints, LandmarkRoiOptions::h36m());
  ASSERT_TRUE(roi);
  const Eigen::Vector3d c = roi->center;
  const Eigen::Vector3d want = (Eigen::Vector3d::UnitX() - c.x() * c).normalized();
  EXPECT_LT(angle_between(roi->up, want), 1e-9);
}

/// The landmarks as unit rays in place of the 3D joints: the centre is then the hips' bisector
/// instead of the ray of their midpoint, which differ by about (d1 - d2) / (d1 + d2) of half the
/// angle between the hips (here under 0.2 deg: hips 0.27 m apart, 2.6 m away, turned at
/// random), and up and the radius follow.
TEST(LandmarkRoi, RaysInPlaceOfJoints) {
  std::mt19937 rng(6);
  const ex::Pose joints =
      standing_at(Eigen::Vector3d(800, 200, 2500), -Eigen::Vector3d::UnitY(), rng);
  const Eigen::Matrix3Xd rays = joints.colwise().normalized();
  const auto a = roi_from_landmarks(joints, LandmarkRoiOptions::h36m());
  const auto b = roi_from_landmarks(rays, LandmarkRoiOptions::h36m());
  ASSERT_TRUE(a && b);
  EXPECT_LT(angle_between(a->center, b->center), 0.2 * kDeg);
  EXPECT_LT(angle_between(a->up, b->up), 0.5 * kDeg);
  EXPECT_NEAR(a->radius, b->radius, 0.3 * kDeg);
}

/// Turning every landmark by a rotation turns the centre and up by it and keeps the radius: the
/// region does not depend on where on the sphere the person is.
TEST(LandmarkRoi, RotationInvariance) {
  std::mt19937 rng(8);
  const ex::Pose joints =
      standing_at(Eigen::Vector3d(-500, 300, 2000), -Eigen::Vector3d::UnitY(), rng);
  const auto roi = roi_from_landmarks(joints, LandmarkRoiOptions::h36m());
  ASSERT_TRUE(roi);
  std::normal_distribution<double> g(0, 1);
  for (int k = 0; k < 20; ++k) {
    double q[4];
    for (double& x : q) x = g(rng);
    const Eigen::Matrix3d R =
        Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
    const auto turned = roi_from_landmarks(R * joints, LandmarkRoiOptions::h36m());
    ASSERT_TRUE(turned);
    EXPECT_LT(angle_between(turned->center, Eigen::Vector3d(R * roi->center)), 1e-12);
    EXPECT_LT(angle_between(turned->up, Eigen::Vector3d(R * roi->up)), 1e-9);
    EXPECT_NEAR(turned->radius, roi->radius, 1e-12);
  }
}

/// The scale, BlazePose's indices, and landmarks that are NaN or zero (left out of the extent).
TEST(LandmarkRoi, ScaleIndicesAndBadLandmarks) {
  // BlazePose's layout: 33 landmarks; hips 23, 24 at +-5 deg, shoulders 11, 12 above, one
  // landmark (a foot, 31) 20 deg below the centre, the others on the centre ray.
  Eigen::Matrix3Xd d = Eigen::Matrix3Xd::Zero(3, 33);
  d.row(2).setOnes();
  const auto ray = [](double x_deg, double y_deg) {
    return Eigen::Vector3d(std::tan(x_deg * kDeg), std::tan(y_deg * kDeg), 1);
  };
  d.col(23) = ray(-5, 0), d.col(24) = ray(5, 0);
  d.col(11) = ray(-4, -12), d.col(12) = ray(4, -12);
  d.col(31) = ray(0, 20);
  LandmarkRoiOptions o = LandmarkRoiOptions::blazepose();
  auto roi = roi_from_landmarks(d, o);
  ASSERT_TRUE(roi);
  EXPECT_LT(angle_between(roi->center, Eigen::Vector3d(0, 0, 1)), 1e-15);
  EXPECT_LT(angle_between(roi->up, Eigen::Vector3d(0, -1, 0)), 1e-15);
  EXPECT_NEAR(roi->radius, 1.5 * 20 * kDeg, 1e-12);
  o.scale = 1.25;  // the detector's region
  EXPECT_NEAR(roi_from_landmarks(d, o)->radius, 1.25 * 20 * kDeg, 1e-12);
  // A NaN and a zero landmark are left out; a NaN hip leaves the other.
  d.col(0) = Eigen::Vector3d(std::nan(""), 0, 1);
  d.col(1).setZero();
  d.col(24) = Eigen::Vector3d::Constant(std::nan(""));
  roi = roi_from_landmarks(d, LandmarkRoiOptions::blazepose());
  ASSERT_TRUE(roi);
  EXPECT_LT(angle_between(roi->center, Eigen::Vector3d(ray(-5, 0))), 1e-14);
  EXPECT_THROW(roi_from_landmarks(d, LandmarkRoiOptions{{23}, {11}, 0.0, std::nullopt}),
               std::invalid_argument);
}

/// No region: no usable hip or shoulder (NaN, out of range), opposite hips, every landmark on
/// one ray, a radius reaching pi; a person seen from straight above (shoulders on the hips'
/// ray) has one only with a fallback up.
TEST(LandmarkRoi, Degenerate) {
  Eigen::Matrix3Xd d(3, 4);
  d.col(0) = Eigen::Vector3d(-0.1, 0, 1), d.col(1) = Eigen::Vector3d(0.1, 0, 1);  // hips
  d.col(2) = Eigen::Vector3d(0, -0.3, 1), d.col(3) = Eigen::Vector3d(0, 0.4, 1);  // shoulder, foot
  const LandmarkRoiOptions o{{0, 1}, {2}, 1.5, std::nullopt};
  ASSERT_TRUE(roi_from_landmarks(d, o));
  EXPECT_FALSE(roi_from_landmarks(d, LandmarkRoiOptions{{0, 1}, {7}, 1.5, std::nullopt}));
  EXPECT_FALSE(roi_from_landmarks(d, LandmarkRoiOptions{{-1}, {2}, 1.5, std::nullopt}));
  Eigen::Matrix3Xd bad = d;
  bad.col(2).setConstant(std::nan(""));
  EXPECT_FALSE(roi_from_landmarks(bad, o));
  bad = d;
  bad.col(1) = -bad.col(0);  // the hips' rays cancel
  EXPECT_FALSE(roi_from_landmarks(bad, o));
  const Eigen::Matrix3Xd same = Eigen::Matrix3Xd::Constant(3, 4, 1.0);
  EXPECT_FALSE(roi_from_landmarks(same, LandmarkRoiOptions{{0, 1}, {2}, 1.5, std::nullopt}));
  bad = d;
  bad.col(3) = Eigen::Vector3d(0, 0, -1);  // a landmark behind the camera: 1.5 x 180 deg
  EXPECT_FALSE(roi_from_landmarks(bad, o));
  // From straight above: the shoulders on the hips' ray (the person's axis along the view).
  Eigen::Matrix3Xd above = d;
  above.col(2) = 0.8 * (above.col(0) + above.col(1));
  EXPECT_FALSE(roi_from_landmarks(above, o));
  LandmarkRoiOptions with = o;
  with.fallback_up = Eigen::Vector3d(1, -1, 0);
  const auto roi = roi_from_landmarks(above, with);
  ASSERT_TRUE(roi);
  const Eigen::Vector3d c = roi->center;
  EXPECT_LT(angle_between(
                roi->up,
                Eigen::Vector3d((*with.fallback_up - with.fallback_up->dot(c) * c).normalized())),
            1e-12);
}

}  // namespace
}  // namespace fishproj
