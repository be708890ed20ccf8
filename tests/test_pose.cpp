// Tests of the absolute-pose solver (fishproj/pose/absolute_pose.hpp): exact recovery for every
// crop model, rays beyond 90 degrees, the pinhole and weak-perspective formulations, weights,
// fusion, residuals, bad input, and a ceres::Jet instantiation.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fishproj/pose/absolute_pose.hpp>
#include <fishproj/pose/extent.hpp>
#include <limits>
#include <random>
#include <vector>

#include "lenses.hpp"
#include "skeleton.hpp"

namespace fishproj {
namespace {

using examples::h36m::kNumJoints;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDeg = EIGEN_PI / 180.0;

template <class T>
using Joints = Eigen::Matrix<T, 3, kNumJoints>;
template <class T>
using Pixels = Eigen::Matrix<T, 2, kNumJoints>;

/// What a perfect crop network reports: each joint projected into the crop (exact 2D) and the
/// pose relative to the pelvis in the crop frame (exact 3D). False when a joint has no pixel.
template <class T>
bool oracle(const CropCamera<T>& crop, const Joints<double>& joints_cam, Pixels<T>& uv,
            Joints<T>& offsets) {
  const Joints<T> in_crop = crop.R_crop_cam * joints_cam.cast<T>();
  bool all = true;
  for (int j = 0; j < kNumJoints; ++j) {
    Eigen::Matrix<T, 2, 1> q;
    all = crop.camera.project(in_crop.col(j), q) && all;
    uv.col(j) = q;
  }
  offsets = in_crop.colwise() - in_crop.col(0);
  return all;
}

template <class T>
double a_mpjpe(const Joints<T>& pred, const Joints<double>& gt) {
  return (pred.template cast<double>() - gt).colwise().norm().mean();
}

struct Fixture {
  const examples::Lens& lens = examples::lens("mv_2p4mp_195");
  Eigen::Vector2i size{lens.width, lens.height};
};

// ---------------------------------------------------------------------------------------------

template <class T>
class ZeroNoise : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
TYPED_TEST_SUITE(ZeroNoise, Scalars);

// Every projection recovers the absolute pose from exact crop predictions, with the ray
// formulation, on the study's scenes (all set-ups, all pose kinds), including poses spanning
// more than 120 degrees. Bound: the solve is exact up to rounding, about cond * eps * distance
// (cond <= 1e3 here): < 1 mm (the requirement), and < 1e-6 mm in double.
TYPED_TEST(ZeroNoise, EveryProjectionRecoversTheAbsolutePose) {
  using T = TypeParam;
  const Fixture f;
  const auto input = f.lens.camera<T>();
  std::mt19937_64 rng(2024);
  int wide[5] = {0, 0, 0, 0, 0}, solved[5] = {0, 0, 0, 0, 0};
  const double exact_bound = std::is_same_v<T, double> ? 1e-6 : 0.5;
  // 240 scenes over every set-up and pose kind, then 120 of the widest kinds in the widest
  // set-ups (close-ups and upward cameras, lying / stretching / arms raised).
  for (int scene_index = 0; scene_index < 360; ++scene_index) {
    const bool wide_mix = scene_index >= 240;
    const auto setup = wide_mix ? (scene_index % 2 ? examples::CameraSetup::kCloseUp
                                                   : examples::CameraSetup::kUpwards)
                                : examples::kCameraSetups[scene_index % 6];
    const auto kind = wide_mix
                          ? std::array{examples::PoseKind::kLying, examples::PoseKind::kStretching,
                                       examples::PoseKind::kArmsRaised}[scene_index % 3]
                          : examples::kPoseKinds[(scene_index / 6) % 5];
    const examples::Scene scene = examples::random_scene(f.lens.camera(), f.size, setup, kind, rng);
    const double mpja_deg = mpja(scene.joints_cam) / kDeg;
    const Box box = examples::person_box(scene.uv, 0.15, f.size);
    for (Projection p : kProjections) {
      CropCamera<T> crop;
      try {
        crop = make_crop_camera(input, f.size, box, p);
      } catch (const std::invalid_argument&) {
        continue;  // a pinhole cannot see a box of 180 degrees or more
      }
      Pixels<T> uv;
      Joints<T> offsets;
      if (!oracle(crop, scene.joints_cam, uv, offsets)) continue;
      const auto result = solve_absolute_pose(crop, uv, offsets);
      ASSERT_TRUE(result.ok()) << to_string(result.status) << " " << short_name(p);
      const double err = a_mpjpe<T>(result.joints, scene.joints_cam);
      EXPECT_LT(err, 1.0) << short_name(p) << " MPJA " << mpja_deg;
      EXPECT_LT(err, exact_bound) << short_name(p) << " MPJA " << mpja_deg;
      EXPECT_LT(result.residuals.maxCoeff(), exact_bound);
      ++solved[int(p)];
      if (mpja_deg > 120) ++wide[int(p)];
    }
  }
  for (Projection p : kProjections) EXPECT_GE(solved[int(p)], 300) << short_name(p);
  for (Projection p :
       {Projection::kDoubleSphere, Projection::kEquidistant, Projection::kEquidistantCylindrical}) {
    EXPECT_GE(wide[int(p)], 15) << "too few poses spanning more than 120 degrees for "
                                << short_name(p);
  }
}

/// A ring of 17 points in the x-z plane spanning `span_deg` around +z at 1.5 m (+ some height),
/// seen by an equidistant crop looking along +z: the outer rays are more than 90 degrees off
/// the crop axis when span_deg > 180.
struct Ring {
  CropCamera<double> crop;
  Joints<double> joints_cam;
  Pixels<double> uv;
  Joints<double> offsets;
};
Ring make_ring(double span_deg) {
  Ring r;
  r.crop.camera = Equidistant<double>(Eigen::Vector4d(60, 60, 127.5, 127.5));
  r.crop.width = r.crop.height = 256;
  r.crop.projection = Projection::kEquidistant;
  r.crop.R_crop_cam = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  for (int j = 0; j < kNumJoints; ++j) {
    const double a = (-span_deg / 2 + span_deg * j / (kNumJoints - 1)) * kDeg;
    const Eigen::Vector3d crop_point(1500 * std::sin(a), 200.0 * std::sin(3.0 * j),
                                     1500 * std::cos(a));
    r.joints_cam.col(j) = r.crop.R_crop_cam.transpose() * crop_point;
  }
  EXPECT_TRUE(oracle(r.crop, r.joints_cam, r.uv, r.offsets));
  return r;
}

TEST(RayFormulation, RecoversRaysMoreThan90DegreesOffTheCropAxis) {
  const Ring ring = make_ring(240);
  const auto result = solve_absolute_pose(ring.crop, ring.uv, ring.offsets);
  ASSERT_TRUE(result.ok()) << to_string(result.status);
  EXPECT_LT(a_mpjpe<double>(result.joints, ring.joints_cam), 1e-6);
  EXPECT_EQ(result.num_used, kNumJoints);
}

// The pinhole and weak-perspective formulations are undefined for d_z <= 0: refused with a
// status, never silently used.
TEST(PinholeFormulation, RefusesRaysAtOrBeyond90Degrees) {
  const Ring ring = make_ring(240);
  for (PoseFormulation formulation :
       {PoseFormulation::kPinhole, PoseFormulation::kWeakPerspective}) {
    PoseOptions options;
    options.formulation = formulation;
    const auto result = solve_absolute_pose(ring.crop, ring.uv, ring.offsets, options);
    EXPECT_EQ(result.status, PoseStatus::kRayBehindCrop);
    EXPECT_FALSE(result.ok());
    EXPECT_TRUE(result.joints.array().isNaN().all());
    EXPECT_TRUE(result.translation.array().isNaN().all());
  }
  // Just beyond 90 degrees is refused too.
  const Ring edge = make_ring(182);
  PoseOptions options;
  options.formulation = PoseFormulation::kPinhole;
  EXPECT_EQ(solve_absolute_pose(edge.crop, edge.uv, edge.offsets, options).status,
            PoseStatus::kRayBehindCrop);
  // The same rays with weight 0 are ignored, and the rest solves.
  const Ring wide = make_ring(240);
  Eigen::Matrix<double, 1, kNumJoints> weights = Eigen::Matrix<double, 1, kNumJoints>::Ones();
  weights.head<3>().setZero();
  weights.tail<3>().setZero();
  const auto rest = solve_absolute_pose(wide.crop, wide.uv, wide.offsets, weights, options);
  ASSERT_TRUE(rest.ok()) << to_string(rest.status);
  EXPECT_LT(a_mpjpe<double>(rest.joints, wide.joints_cam), 1e-6);
}

// With every ray in front of the crop, the pinhole form is exact at zero noise too, on PH and
// on fisheye crops: parity with MeTRAbs.
TEST(PinholeFormulation, MatchesTheRayFormAtZeroNoise) {
  for (double span : {40.0, 120.0, 170.0}) {
    const Ring ring = make_ring(span);
    PoseOptions options;
    options.formulation = PoseFormulation::kPinhole;
    const auto pinhole = solve_absolute_pose(ring.crop, ring.uv, ring.offsets, options);
    const auto ray = solve_absolute_pose(ring.crop, ring.uv, ring.offsets);
    ASSERT_TRUE(pinhole.ok() && ray.ok());
    EXPECT_LT((pinhole.translation - ray.translation).norm(), 1e-6) << span;
    EXPECT_LT(a_mpjpe<double>(pinhole.joints, ring.joints_cam), 1e-6) << span;
  }
}

// Weak perspective is exact for a pose in a plane parallel to the crop's image plane; for a
// deep pose it is only an estimate (within 10 % of the depth here).
TEST(WeakPerspective, ExactForAFrontoParallelPose) {
  CropCamera<double> crop;
  crop.camera = Pinhole<double>(Eigen::Vector4d(300, 300, 127.5, 127.5));
  crop.width = crop.height = 256;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-400, 400);
  Joints<double> offsets;
  for (int j = 0; j < kNumJoints; ++j) offsets.col(j) = Eigen::Vector3d(u(rng), u(rng), 0);
  const Eigen::Vector3d t(150, -80, 3000);
  Pixels<double> uv;
  for (int j = 0; j < kNumJoints; ++j) {
    Eigen::Vector2d q;
    ASSERT_TRUE(crop.camera.project(Eigen::Vector3d(offsets.col(j) + t), q));
    uv.col(j) = q;
  }
  PoseOptions options;
  options.formulation = PoseFormulation::kWeakPerspective;
  const auto result = solve_absolute_pose(crop, uv, offsets, options);
  ASSERT_TRUE(result.ok()) << to_string(result.status);
  EXPECT_LT((result.translation - t).norm(), 1e-9 * t.norm());

  const Ring ring = make_ring(60);  // 3D: the ring's depth varies by 200 mm
  const auto deep = solve_absolute_pose(ring.crop, ring.uv, ring.offsets, options);
  const auto exact = solve_absolute_pose(ring.crop, ring.uv, ring.offsets);
  ASSERT_TRUE(deep.ok() && exact.ok());
  EXPECT_LT((deep.translation - exact.translation).norm(), 0.1 * exact.translation.norm());
  EXPECT_GT((deep.translation - exact.translation).norm(), 1.0);  // not exact: an estimate
}

// ---------------------------------------------------------------------------------------------

struct Noisy : ::testing::Test {
  const Ring ring = make_ring(100);
  Eigen::Matrix<double, 1, kNumJoints> ones = Eigen::Matrix<double, 1, kNumJoints>::Ones();
};

TEST_F(Noisy, ZeroWeightJointsDoNotMoveTheSolutionButGetAResidual) {
  Joints<double> offsets = ring.offsets;
  offsets.col(5) += Eigen::Vector3d(0, 0, 900);  // a gross 3D outlier along the crop axis
  Eigen::Matrix<double, 1, kNumJoints> weights = ones;
  weights(5) = 0;
  const auto result = solve_absolute_pose(ring.crop, ring.uv, offsets, weights);
  ASSERT_TRUE(result.ok());
  const auto clean = solve_absolute_pose(ring.crop, ring.uv, ring.offsets);
  EXPECT_LT((result.translation - clean.translation).norm(), 1e-9);
  EXPECT_FALSE(result.used(5));
  EXPECT_TRUE(result.has_ray(5));
  // Its residual: the distance of the moved point from its ray.
  const Eigen::Vector3d d = (ring.crop.R_crop_cam * ring.joints_cam.col(5)).normalized();
  const Eigen::Vector3d moved =
      ring.crop.R_crop_cam * ring.joints_cam.col(5) + Eigen::Vector3d(0, 0, 900);
  EXPECT_NEAR(result.residuals(5), d.cross(moved).norm(), 1e-6);
  for (int j = 0; j < kNumJoints; ++j) {
    if (j != 5) {
      EXPECT_LT(result.residuals(j), 1e-6) << j;  // the others stay on their rays
    }
  }
  // Output for that joint: P + t, not fused (unused), rotated back.
  EXPECT_LT((result.joints.col(5) -
             ring.crop.R_crop_cam.transpose() * (offsets.col(5) + result.translation))
                .norm(),
            1e-9);
}

TEST_F(Noisy, OutOfCropJointsCountWithATinyWeight) {
  // Move joint 3's 2D point outside the in-crop region and corrupt its 3D offset.
  Pixels<double> uv = ring.uv;
  Joints<double> offsets = ring.offsets;
  uv.col(3) = Eigen::Vector2d(5, 5);
  offsets.col(3) += Eigen::Vector3d(300, 0, 0);
  const auto result = solve_absolute_pose(ring.crop, uv, offsets, ones);
  ASSERT_TRUE(result.ok());
  EXPECT_FALSE(result.in_crop(3));
  EXPECT_TRUE(result.used(3));
  PoseOptions full;
  full.out_of_crop_weight = 1;
  const auto equal = solve_absolute_pose(ring.crop, uv, offsets, ones, full);
  const auto clean = solve_absolute_pose(ring.crop, ring.uv, ring.offsets);
  const double tiny = (result.translation - clean.translation).norm();
  const double big = (equal.translation - clean.translation).norm();
  EXPECT_LT(tiny, 1e-3 * big) << tiny << " vs " << big;
  EXPECT_GT(big, 1.0);
}

TEST_F(Noisy, InCropJointsAreFusedHalfAndHalfWithTheirRayPoint) {
  Pixels<double> uv = ring.uv;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0, 2);
  for (int j = 0; j < kNumJoints; ++j) uv.col(j) += Eigen::Vector2d(noise(rng), noise(rng));
  const auto result = solve_absolute_pose(ring.crop, uv, ring.offsets);
  ASSERT_TRUE(result.ok());
  PoseOptions no_fusion;
  no_fusion.fusion_3d_weight = 1;
  const auto plain = solve_absolute_pose(ring.crop, uv, ring.offsets, no_fusion);
  for (int j = 0; j < kNumJoints; ++j) {
    ASSERT_TRUE(result.in_crop(j) && result.used(j)) << j;
    Eigen::Vector3d d;
    ASSERT_TRUE(ring.crop.camera.unproject(uv.col(j), d));
    const Eigen::Vector3d X = ring.offsets.col(j) + result.translation;
    const Eigen::Vector3d expected = 0.5 * X + 0.5 * d * d.dot(X);
    EXPECT_LT((result.joints.col(j) - ring.crop.R_crop_cam.transpose() * expected).norm(), 1e-9);
    EXPECT_LT((plain.joints.col(j) - ring.crop.R_crop_cam.transpose() * X).norm(), 1e-9);
    EXPECT_NEAR(result.residuals(j), d.cross(X).norm(), 1e-9);
  }
}

// Shifting every offset by the same vector moves only t: the joints stay (checked with Jets,
// which also instantiates every line of the solver for ceres::Jet).
TEST(Jet, TheReferencePointOfTheOffsetsIsAbsorbedByT) {
  using J = ceres::Jet<double, 3>;
  const Ring ring = make_ring(100);
  const Eigen::Vector4d k = ring.crop.camera.params();
  const Equidistant<J> model(k.cast<J>());
  Joints<J> offsets = ring.offsets.cast<J>();
  for (int j = 0; j < kNumJoints; ++j) {
    for (int a = 0; a < 3; ++a) offsets(a, j).v[a] = 1;  // d/d(shift_a)
  }
  const auto result = solve_absolute_pose(model, Eigen::Matrix3d(ring.crop.R_crop_cam).cast<J>(),
                                          Eigen::Vector2i(256, 256), ring.uv.cast<J>(), offsets,
                                          Eigen::Matrix<double, 1, kNumJoints>::Ones());
  ASSERT_TRUE(result.ok());
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) EXPECT_NEAR(result.translation(a).v[b], a == b ? -1 : 0, 1e-9);
  }
  for (int j = 0; j < kNumJoints; ++j) {
    for (int a = 0; a < 3; ++a) EXPECT_LT(result.joints(a, j).v.norm(), 1e-9);
  }
}

// The ridge shrinks t towards the camera centre by about `ridge` relative, at any distance.
TEST(Ridge, ShrinksTheTranslationByAboutItsValue) {
  for (double distance : {1.0, 10.0}) {
    Ring ring = make_ring(distance == 1.0 ? 100 : 8);
    ring.joints_cam *= distance;
    ASSERT_TRUE(oracle(ring.crop, ring.joints_cam, ring.uv, ring.offsets));
    const auto exact = solve_absolute_pose(ring.crop, ring.uv, ring.offsets);
    ASSERT_TRUE(exact.ok());
    double previous = 0;
    for (double ridge : {1e-6, 1e-4, 1e-2 / kNumJoints}) {
      PoseOptions options;
      options.ridge = ridge;
      const auto damped = solve_absolute_pose(ring.crop, ring.uv, ring.offsets, options);
      ASSERT_TRUE(damped.ok());
      const double shrink = 1 - damped.translation.norm() / exact.translation.norm();
      EXPECT_GT(shrink, 0.1 * ridge) << ridge;
      EXPECT_LT(shrink, 3 * ridge) << ridge;
      EXPECT_GT(shrink, previous);
      previous = shrink;
    }
  }
}

TEST(DynamicSize, MatchesFixedSize) {
  const Ring ring = make_ring(100);
  const Eigen::Matrix2Xd uv = ring.uv;
  const Eigen::Matrix3Xd offsets = ring.offsets;
  const auto dynamic = solve_absolute_pose(ring.crop, uv, offsets);
  const auto fixed = solve_absolute_pose(ring.crop, ring.uv, ring.offsets);
  ASSERT_TRUE(dynamic.ok() && fixed.ok());
  EXPECT_EQ(dynamic.translation, fixed.translation);
  EXPECT_EQ(Eigen::Matrix3Xd(fixed.joints), dynamic.joints);
}

// ---------------------------------------------------------------------------------------------
// Bad input: a clear status, every output NaN, never a NaN pose reported as success.

template <class Result>
void expect_failure(const Result& result, PoseStatus status) {
  EXPECT_EQ(result.status, status) << to_string(result.status);
  EXPECT_FALSE(result.ok());
  EXPECT_TRUE(result.joints.array().isNaN().all());
  EXPECT_TRUE(result.translation.array().isNaN().all());
  EXPECT_TRUE(result.translation_cam.array().isNaN().all());
}

struct BadInput : ::testing::Test {
  const Ring ring = make_ring(100);
  Eigen::Matrix<double, 1, kNumJoints> ones = Eigen::Matrix<double, 1, kNumJoints>::Ones();
};

TEST_F(BadInput, FewerThanTwoUsableJoints) {
  Eigen::Matrix<double, 1, kNumJoints> weights = Eigen::Matrix<double, 1, kNumJoints>::Zero();
  expect_failure(solve_absolute_pose(ring.crop, ring.uv, ring.offsets, weights),
                 PoseStatus::kTooFewJoints);
  weights(4) = 1;
  expect_failure(solve_absolute_pose(ring.crop, ring.uv, ring.offsets, weights),
                 PoseStatus::kTooFewJoints);
  weights(9) = 1;
  EXPECT_TRUE(solve_absolute_pose(ring.crop, ring.uv, ring.offsets, weights).ok());
  const Eigen::Matrix2Xd one_uv = ring.uv.leftCols<1>();
  const Eigen::Matrix3Xd one_offset = ring.offsets.leftCols<1>();
  expect_failure(solve_absolute_pose(ring.crop, one_uv, one_offset), PoseStatus::kTooFewJoints);
  expect_failure(solve_absolute_pose(ring.crop, Eigen::Matrix2Xd(2, 0), Eigen::Matrix3Xd(3, 0)),
                 PoseStatus::kTooFewJoints);
}

TEST_F(BadInput, NonFiniteValues) {
  Pixels<double> uv = ring.uv;
  uv(1, 2) = kNaN;
  expect_failure(solve_absolute_pose(ring.crop, uv, ring.offsets), PoseStatus::kNonFinite);
  Joints<double> offsets = ring.offsets;
  offsets(2, 7) = std::numeric_limits<double>::infinity();
  expect_failure(solve_absolute_pose(ring.crop, ring.uv, offsets), PoseStatus::kNonFinite);
  Eigen::Matrix<double, 1, kNumJoints> weights = ones;
  weights(0) = kNaN;
  expect_failure(solve_absolute_pose(ring.crop, ring.uv, ring.offsets, weights),
                 PoseStatus::kNonFinite);
  // A NaN 2D point of a joint with weight 0 is allowed (not predicted): ignored.
  weights(0) = 1;
  weights(2) = 0;
  const auto ignored = solve_absolute_pose(ring.crop, uv, ring.offsets, weights);
  ASSERT_TRUE(ignored.ok());
  EXPECT_FALSE(ignored.has_ray(2));
  EXPECT_TRUE(std::isnan(ignored.residuals(2)));
  EXPECT_TRUE(ignored.joints.allFinite());
}

TEST_F(BadInput, InvalidArguments) {
  Eigen::Matrix<double, 1, kNumJoints> weights = ones;
  weights(3) = -1;
  expect_failure(solve_absolute_pose(ring.crop, ring.uv, ring.offsets, weights),
                 PoseStatus::kInvalidArgument);
  const Eigen::Matrix3Xd short_offsets = ring.offsets.leftCols<16>();
  expect_failure(solve_absolute_pose(ring.crop, Eigen::Matrix2Xd(ring.uv), short_offsets),
                 PoseStatus::kInvalidArgument);
  expect_failure(solve_absolute_pose(ring.crop, ring.uv, ring.offsets, Eigen::VectorXd::Ones(3)),
                 PoseStatus::kInvalidArgument);
  CropCamera<double> bad = ring.crop;
  bad.R_crop_cam(0, 0) += 0.1;  // not a rotation
  expect_failure(solve_absolute_pose(bad, ring.uv, ring.offsets), PoseStatus::kInvalidArgument);
  bad = ring.crop;
  bad.camera = Equidistant<double>(Eigen::Vector4d(-60, 60, 127.5, 127.5));
  expect_failure(solve_absolute_pose(bad, ring.uv, ring.offsets), PoseStatus::kInvalidArgument);
  bad = ring.crop;
  bad.width = 0;
  expect_failure(solve_absolute_pose(bad, ring.uv, ring.offsets), PoseStatus::kInvalidArgument);
  for (auto set : {+[](PoseOptions& o) { o.ridge = -1; }, +[](PoseOptions& o) { o.ridge = kNaN; },
                   +[](PoseOptions& o) { o.fusion_3d_weight = 1.5; },
                   +[](PoseOptions& o) { o.out_of_crop_weight = kNaN; },
                   +[](PoseOptions& o) { o.in_crop_border = 0.5; }}) {
    PoseOptions options;
    set(options);
    expect_failure(solve_absolute_pose(ring.crop, ring.uv, ring.offsets, options),
                   PoseStatus::kInvalidArgument);
  }
}

TEST_F(BadInput, RaysThatDoNotConstrainTheDepth) {
  // Every joint seen at the same pixel: one ray, the depth is free.
  Pixels<double> uv;
  uv.colwise() = Eigen::Vector2d(120, 140);
  for (PoseFormulation formulation :
       {PoseFormulation::kRay, PoseFormulation::kPinhole, PoseFormulation::kWeakPerspective}) {
    PoseOptions options;
    options.formulation = formulation;
    expect_failure(solve_absolute_pose(ring.crop, uv, ring.offsets, options),
                   PoseStatus::kDegenerate);
  }
  // Two pixels a hundred-millionth of a pixel apart: numerically one ray.
  uv.rightCols<8>().colwise() += Eigen::Vector2d(1e-8, 0);
  expect_failure(solve_absolute_pose(ring.crop, uv, ring.offsets), PoseStatus::kDegenerate);
}

TEST_F(BadInput, PixelsOutsideTheCropModelsDomainAreNotUsed) {
  // A double-sphere crop with alpha > 0.5 cannot unproject far outside its image circle.
  CropCamera<double> crop = ring.crop;
  Eigen::Matrix<double, 6, 1> k;
  k << 60, 60, 127.5, 127.5, -0.2, 0.6;
  crop.camera = DoubleSphere<double>(k);
  Pixels<double> uv;
  Joints<double> offsets;
  ASSERT_TRUE(oracle(crop, ring.joints_cam, uv, offsets));
  uv.col(6) = Eigen::Vector2d(5000, 5000);
  const auto result = solve_absolute_pose(crop, uv, offsets);
  ASSERT_TRUE(result.ok());
  EXPECT_FALSE(result.has_ray(6));
  EXPECT_FALSE(result.used(6));
  EXPECT_EQ(result.num_used, kNumJoints - 1);
  EXPECT_LT(a_mpjpe<double>(result.joints, ring.joints_cam), 1e-6);
}

}  // namespace
}  // namespace fishproj
