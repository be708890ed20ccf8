// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Procedural people for synthetic studies: Human3.6M-style 17-joint skeletons with realistic
/// bone lengths (mm), random but plausible poses (standing, arms raised, crouching, lying,
/// stretching), placed around a camera in the paper's set-ups (horizontal, upwards, downwards,
/// tilted upwards / downwards) and in close-ups under 1 m.
///
/// Frames: the world has z up, the floor at z = 0 and the camera at the origin of the floor
/// plan looking along +y (turned by the set-up's pitch); a person's body frame has x to the
/// person's right, y forward, z up. Lengths in mm. Everything is drawn from the caller's random
/// engine, so a fixed seed gives the same people on the same standard library.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "fishproj/warp/crop_camera.hpp"

namespace fishproj::examples {

/// Human3.6M's 17-joint skeleton, in its order.
namespace h36m {
inline constexpr int kNumJoints = 17;
enum Joint : int {
  kPelvis,
  kRHip,
  kRKnee,
  kRAnkle,
  kLHip,
  kLKnee,
  kLAnkle,
  kSpine,
  kThorax,
  kNose,
  kHead,
  kLShoulder,
  kLElbow,
  kLWrist,
  kRShoulder,
  kRElbow,
  kRWrist,
};
inline constexpr std::array<int, kNumJoints> kParents{-1, 0, 1, 2,  0,  4, 5,  0, 7,
                                                      8,  9, 8, 11, 12, 8, 14, 15};
inline constexpr std::array<const char*, kNumJoints> kJointNames{
    "pelvis",  "r_hip",   "r_knee",     "r_ankle", "l_hip",  "l_knee",
    "l_ankle", "spine",   "thorax",     "nose",    "head",   "l_shoulder",
    "l_elbow", "l_wrist", "r_shoulder", "r_elbow", "r_wrist"};
}  // namespace h36m
using Pose = Eigen::Matrix<double, 3, h36m::kNumJoints>;

/// Length (mm) of the bone from kParents[j] to j, for each joint j (bone[kPelvis] unused).
struct Body {
  std::array<double, h36m::kNumJoints> bone;
};

/// Bone lengths of an average Human3.6M subject (means over the training subjects, rounded).
inline Body average_body() {
  return Body{{0, 133, 443, 454, 133, 443, 454, 233, 257, 121, 115, 151, 279, 252, 151, 279, 252}};
}

/// A random adult: overall scale in [0.88, 1.12] (about 1.55 to 1.95 m tall) and each bone
/// pair within 3 % of that, the left and right sides equal.
template <class Rng>
Body random_body(Rng& rng) {
  using namespace h36m;
  std::uniform_real_distribution<double> scale(0.88, 1.12), bone(0.97, 1.03);
  Body body = average_body();
  const double s = scale(rng);
  for (int j = 1; j < kNumJoints; ++j) body.bone[j] *= s;
  // Right-side bones (hip, knee, ankle, shoulder, elbow, wrist) and their left twins.
  const std::array<std::array<int, 2>, 6> pairs{{{kRHip, kLHip},
                                                 {kRKnee, kLKnee},
                                                 {kRAnkle, kLAnkle},
                                                 {kRShoulder, kLShoulder},
                                                 {kRElbow, kLElbow},
                                                 {kRWrist, kLWrist}}};
  for (const auto& [r, l] : pairs) body.bone[l] = body.bone[r] *= bone(rng);
  for (int j : {int(kSpine), int(kThorax), int(kNose), int(kHead)}) body.bone[j] *= bone(rng);
  return body;
}

enum class PoseKind { kStanding, kArmsRaised, kCrouching, kLying, kStretching };
inline constexpr std::array<PoseKind, 5> kPoseKinds{PoseKind::kStanding, PoseKind::kArmsRaised,
                                                    PoseKind::kCrouching, PoseKind::kLying,
                                                    PoseKind::kStretching};
inline const char* name(PoseKind k) {
  constexpr std::array<const char*, 5> names{"standing", "arms_raised", "crouching", "lying",
                                             "stretching"};
  return names[std::size_t(k)];
}

/// The joint angles (degrees) a pose is built from. A limb hangs straight down at 0; `flex`
/// swings it forward (+y), `abduct` out to its side; knees and elbows add their bend to the
/// flexion of the lower segment (knees backwards, elbows forwards).
struct PoseAngles {
  double leg_flex[2] = {0, 0}, leg_abduct[2] = {0, 0}, knee[2] = {0, 0};  // [right, left]
  double arm_flex[2] = {0, 0}, arm_abduct[2] = {0, 0}, elbow[2] = {0, 0};
  double lean = 0, side_bend = 0, twist = 0, head_pitch = 0;  // torso and head
};

namespace detail {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

/// A unit direction: straight down, swung forward by flex, then out to `side` (+1: +x, the
/// person's right; -1: the left) by abduct.
inline Eigen::Vector3d limb_direction(double flex_deg, double abduct_deg, double side) {
  const double f = flex_deg * kDeg, a = abduct_deg * kDeg;
  const Eigen::Vector3d swung(0, std::sin(f), -std::cos(f));
  return Eigen::AngleAxisd(-side * a, Eigen::Vector3d::UnitY()) * swung;
}

template <class Rng>
double uniform(Rng& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

/// Random angles for one pose kind (lying is drawn as a relaxed standing or stretching pose and
/// turned onto the floor by random_pose()).
template <class Rng>
PoseAngles random_angles(PoseKind kind, Rng& rng) {
  const auto u = [&](double lo, double hi) { return uniform(rng, lo, hi); };
  PoseAngles a;
  const auto relaxed_arms = [&](int s) {
    a.arm_flex[s] = u(-30, 45);
    a.arm_abduct[s] = u(5, 35);
    a.elbow[s] = u(0, 80);
  };
  const auto raised_arm = [&](int s) {
    if (u(0, 1) < 0.5) {
      a.arm_abduct[s] = u(120, 175);
      a.arm_flex[s] = u(-10, 25);
    } else {
      a.arm_flex[s] = u(110, 175);
      a.arm_abduct[s] = u(5, 40);
    }
    a.elbow[s] = u(0, 45);
  };
  for (int s = 0; s < 2; ++s) {
    a.leg_flex[s] = u(-15, 20);
    a.leg_abduct[s] = u(0, 10);
    a.knee[s] = u(0, 25);
    relaxed_arms(s);
  }
  a.lean = u(-5, 15);
  a.side_bend = u(-6, 6);
  a.twist = u(-20, 20);
  a.head_pitch = u(-20, 25);
  switch (kind) {
    case PoseKind::kStanding:
      break;
    case PoseKind::kArmsRaised:
      raised_arm(0);
      if (u(0, 1) < 0.7) raised_arm(1);
      break;
    case PoseKind::kCrouching:
      for (int s = 0; s < 2; ++s) {
        a.leg_flex[s] = u(70, 115);
        a.leg_abduct[s] = u(10, 35);
        a.knee[s] = u(90, 140);
        a.arm_flex[s] = u(10, 90);
        a.elbow[s] = u(20, 100);
      }
      a.lean = u(15, 55);
      break;
    case PoseKind::kLying:
      for (int s = 0; s < 2; ++s) {
        a.leg_flex[s] = u(-10, 40);
        a.knee[s] = u(0, 60);
        if (u(0, 1) < 0.4) raised_arm(s);
      }
      a.lean = u(-10, 10);
      break;
    case PoseKind::kStretching: {
      const double variant = u(0, 4);
      if (variant < 1) {  // star: wide stance, arms out
        for (int s = 0; s < 2; ++s) {
          a.leg_abduct[s] = u(15, 40);
          a.arm_abduct[s] = u(70, 110);
          a.elbow[s] = u(0, 20);
        }
      } else if (variant < 2) {  // side bend with the arms overhead
        a.side_bend = (u(0, 1) < 0.5 ? -1 : 1) * u(20, 40);
        raised_arm(0);
        raised_arm(1);
      } else if (variant < 3) {  // lunge
        const int front = u(0, 1) < 0.5 ? 0 : 1;
        a.leg_flex[front] = u(50, 90);
        a.knee[front] = u(60, 100);
        a.leg_flex[1 - front] = u(-40, -20);
        a.knee[1 - front] = u(0, 20);
        a.lean = u(-10, 10);
        raised_arm(0);
        raised_arm(1);
      } else {  // forward fold, arms towards the floor
        a.lean = u(70, 100);
        for (int s = 0; s < 2; ++s) {
          a.arm_flex[s] = u(-20, 30);
          a.elbow[s] = u(0, 20);
          a.knee[s] = u(0, 15);
        }
      }
      break;
    }
  }
  return a;
}

}  // namespace detail

/// The pose built from joint angles, in the body frame, pelvis at the origin.
inline Pose pose_from_angles(const PoseAngles& a, const Body& body) {
  using namespace h36m;
  using detail::kDeg;
  using detail::limb_direction;
  using Eigen::AngleAxisd;
  using Eigen::Vector3d;
  const auto& L = body.bone;
  const Eigen::Matrix3d torso = (AngleAxisd(a.twist * kDeg, Vector3d::UnitZ()) *
                                 AngleAxisd(a.side_bend * kDeg, Vector3d::UnitY()) *
                                 AngleAxisd(-a.lean * kDeg, Vector3d::UnitX()))
                                    .toRotationMatrix();
  const Eigen::Matrix3d head = torso * AngleAxisd(-a.head_pitch * kDeg, Vector3d::UnitX());
  Pose p;
  p.col(kPelvis).setZero();
  const std::array<int, 2> hip{kRHip, kLHip}, shoulder{kRShoulder, kLShoulder};
  p.col(kSpine) = L[kSpine] * (torso * Vector3d::UnitZ());
  p.col(kThorax) = p.col(kSpine) + L[kThorax] * (torso * Vector3d::UnitZ());
  p.col(kNose) = p.col(kThorax) + L[kNose] * (head * Vector3d(0, 0.25, 1).normalized());
  p.col(kHead) = p.col(kNose) + L[kHead] * (head * Vector3d(0, -0.2, 1).normalized());
  for (int s = 0; s < 2; ++s) {
    const double side = s == 0 ? 1.0 : -1.0;
    const int h = hip[s], k = h + 1, f = h + 2;
    p.col(h) = L[h] * Vector3d(side, 0, 0);
    p.col(k) = p.col(h) + L[k] * limb_direction(a.leg_flex[s], a.leg_abduct[s], side);
    p.col(f) = p.col(k) + L[f] * limb_direction(a.leg_flex[s] - a.knee[s], a.leg_abduct[s], side);
    const int sh = shoulder[s], el = sh + 1, wr = sh + 2;
    p.col(sh) = p.col(kThorax) + L[sh] * (torso * Vector3d(side, 0, 0));
    p.col(el) = p.col(sh) + L[el] * (torso * limb_direction(a.arm_flex[s], a.arm_abduct[s], side));
    p.col(wr) = p.col(el) +
                L[wr] * (torso * limb_direction(a.arm_flex[s] + a.elbow[s], a.arm_abduct[s], side));
  }
  return p;
}

/// A random pose of the given kind in the world, standing (or lying) on the floor with its
/// pelvis above the origin of the floor plan, facing a random direction.
template <class Rng>
Pose random_pose(PoseKind kind, const Body& body, Rng& rng) {
  using Eigen::AngleAxisd;
  using Eigen::Vector3d;
  using h36m::kPelvis;
  Pose p = pose_from_angles(detail::random_angles(kind, rng), body);
  if (kind == PoseKind::kLying) {
    // On the back, the front or a side: the body axis (z) turned horizontal.
    const double r = detail::uniform(rng, 0, 3);
    const Eigen::Matrix3d down = r < 1   ? AngleAxisd(-detail::kPi / 2, Vector3d::UnitX()).matrix()
                                 : r < 2 ? AngleAxisd(detail::kPi / 2, Vector3d::UnitX()).matrix()
                                         : AngleAxisd(detail::kPi / 2, Vector3d::UnitY()).matrix();
    p = down * p;
  }
  p = AngleAxisd(detail::uniform(rng, -detail::kPi, detail::kPi), Vector3d::UnitZ()).matrix() * p;
  const double lowest = p.row(2).minCoeff();
  const Vector3d lift(-p(0, kPelvis), -p(1, kPelvis), detail::uniform(rng, 50, 110) - lowest);
  return p.colwise() + lift;
}

/// The camera set-ups of the paper (Table I) and close-ups.
enum class CameraSetup {
  kHorizontal,
  kUpwards,
  kDownwards,
  kTiltedUpwards,
  kTiltedDownwards,
  kCloseUp
};
inline constexpr std::array<CameraSetup, 6> kCameraSetups{
    CameraSetup::kHorizontal,    CameraSetup::kUpwards,         CameraSetup::kDownwards,
    CameraSetup::kTiltedUpwards, CameraSetup::kTiltedDownwards, CameraSetup::kCloseUp};
inline const char* name(CameraSetup s) {
  constexpr std::array<const char*, 6> names{"horizontal",     "upwards",          "downwards",
                                             "tilted_upwards", "tilted_downwards", "close_up"};
  return names[std::size_t(s)];
}

/// R_world_cam of a camera looking along the floor plan's +y, pitched up by `pitch_deg`
/// (-90: straight down) and rolled about its optical axis by `roll_deg`:
/// p_world = R * p_cam + position.
inline Eigen::Matrix3d camera_orientation(double pitch_deg, double roll_deg = 0) {
  Eigen::Matrix3d level;  // columns: the camera's x (right), y (down), z (forward) in the world
  level << 1, 0, 0,       //
      0, 0, 1,            //
      0, -1, 0;
  return Eigen::AngleAxisd(pitch_deg * detail::kDeg, Eigen::Vector3d::UnitX()) * level *
         Eigen::AngleAxisd(roll_deg * detail::kDeg, Eigen::Vector3d::UnitZ());
}

/// A person seen by the camera.
struct Scene {
  Pose joints_cam;                                ///< mm, camera frame
  Eigen::Matrix<double, 2, h36m::kNumJoints> uv;  ///< the joints in the camera's image
  CameraSetup setup;
  PoseKind kind;
  int tries;  ///< draws until every joint was visible
};

/// \brief A random person in the given set-up, drawn until all 17 joints project validly into
/// the image (pixel centres 0 .. size - 1), are at least 150 mm from the camera, and, for a
/// close-up, the mean joint distance (CoMD) is under 1 m. Set-ups (heights and distances in m,
/// angles in degrees, azimuth of the person from the viewing direction):
/// horizontal: camera 0.8-1.6 high, pitch +-5, person 1.2-6 away, azimuth +-80;
/// upwards: camera 0.05-0.4 high looking up (pitch 70-90), person 0.2-2 away within 40 of
/// the image's long axis;
/// downwards: camera 2.3-3.2 high looking down, person 0-3.5 away;
/// tilted upwards: 0.05-0.5 high, pitch 35-55, person 0.8-4 away, azimuth +-70;
/// tilted downwards: 1.8-2.8 high, pitch -55 to -35, person 0.8-5 away, azimuth +-70;
/// close-up: 0.7-1.5 high, pitch +-25, roll +-90, person 0.3-1 away, azimuth +-45.
/// \throws std::runtime_error when 100000 draws were not enough (a camera that sees too little).
template <class Camera, class Rng>
Scene random_scene(const Camera& camera, const Eigen::Vector2i& image_size, CameraSetup setup,
                   PoseKind kind, Rng& rng) {
  using h36m::kNumJoints;
  const auto u = [&](double lo, double hi) { return detail::uniform(rng, lo, hi); };
  for (int tries = 1; tries <= 100000; ++tries) {
    double height = 0, pitch = 0, roll = 0, distance = 0, azimuth = 0;
    switch (setup) {
      case CameraSetup::kHorizontal:
        height = u(0.8, 1.6), pitch = u(-5, 5), distance = u(1.2, 6.0), azimuth = u(-80, 80);
        break;
      case CameraSetup::kUpwards:
        // People are seen along the image's long (x) axis, the world's x for this camera.
        height = u(0.05, 0.4), pitch = u(70, 90), distance = u(0.2, 2.0);
        azimuth = (u(0, 1) < 0.5 ? -90 : 90) + u(-40, 40);
        break;
      case CameraSetup::kDownwards:
        height = u(2.3, 3.2), pitch = u(-90, -85), distance = u(0, 3.5), azimuth = u(-180, 180);
        break;
      case CameraSetup::kTiltedUpwards:
        height = u(0.05, 0.5), pitch = u(35, 55), distance = u(0.8, 4.0), azimuth = u(-70, 70);
        break;
      case CameraSetup::kTiltedDownwards:
        height = u(1.8, 2.8), pitch = u(-55, -35), distance = u(0.8, 5.0), azimuth = u(-70, 70);
        break;
      case CameraSetup::kCloseUp:
        height = u(0.7, 1.5), pitch = u(-25, 25), roll = u(-90, 90), distance = u(0.3, 1.0);
        azimuth = u(-45, 45);
        break;
    }
    const Body body = random_body(rng);
    const Pose world = random_pose(kind, body, rng);
    const double az = azimuth * detail::kDeg;
    const Eigen::Vector3d person(1000 * distance * std::sin(az), 1000 * distance * std::cos(az), 0);
    const Eigen::Vector3d cam_pos(0, 0, 1000 * height);
    const Eigen::Matrix3d R_world_cam = camera_orientation(pitch, roll);
    Scene scene;
    scene.joints_cam = R_world_cam.transpose() * ((world.colwise() + person).colwise() - cam_pos);
    scene.setup = setup;
    scene.kind = kind;
    scene.tries = tries;
    bool visible = true;
    for (int j = 0; j < kNumJoints && visible; ++j) {
      Eigen::Vector2d uv;
      visible = scene.joints_cam.col(j).norm() >= 150 &&
                camera.project(scene.joints_cam.col(j), uv) && uv.x() >= 0 && uv.y() >= 0 &&
                uv.x() <= image_size.x() - 1 && uv.y() <= image_size.y() - 1;
      scene.uv.col(j) = uv;
    }
    if (!visible) continue;
    if (setup == CameraSetup::kCloseUp && scene.joints_cam.colwise().norm().mean() >= 1000)
      continue;
    return scene;
  }
  throw std::runtime_error(std::string("random_scene: no visible person in set-up ") + name(setup));
}

/// A random person in a uniformly drawn set-up and pose kind.
template <class Camera, class Rng>
Scene random_scene(const Camera& camera, const Eigen::Vector2i& image_size, Rng& rng) {
  std::uniform_int_distribution<int> setup(0, int(kCameraSetups.size()) - 1);
  std::uniform_int_distribution<int> kind(0, int(kPoseKinds.size()) - 1);
  const CameraSetup s = kCameraSetups[std::size_t(setup(rng))];
  return random_scene(camera, image_size, s, kPoseKinds[std::size_t(kind(rng))], rng);
}

/// The tight box of the image points grown by `margin` of its width and height on every side,
/// clipped to the image ([-0.5, size - 0.5], pixel centres at integers).
template <class D>
Box person_box(const Eigen::MatrixBase<D>& uv, double margin, const Eigen::Vector2i& image_size) {
  const Eigen::Vector2d lo = uv.rowwise().minCoeff(), hi = uv.rowwise().maxCoeff();
  const Eigen::Vector2d grow = margin * (hi - lo);
  const Eigen::Vector2d a = (lo - grow).cwiseMax(Eigen::Vector2d(-0.5, -0.5));
  const Eigen::Vector2d b =
      (hi + grow).cwiseMin(image_size.cast<double>() - Eigen::Vector2d(0.5, 0.5));
  return Box{a.x(), a.y(), b.x() - a.x(), b.y() - a.y()};
}

}  // namespace fishproj::examples
