// Tests of the tracking logic: the optimal assignment (fishproj/pose/assignment.hpp) against
// every permutation, the tracker's identities (fishproj/pose/tracker.hpp) on hand-made frames
// and on simulated sequences of two people crossing in a real fisheye lens (TUM-VI's, walking
// Human3.6M skeletons projected through its double-sphere model, the person behind hidden where
// the boxes overlap, with noise, misses and false detections), and the detector's schedule
// (fishproj/pose/detect_schedule.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fishproj/pose/assignment.hpp>
#include <fishproj/pose/detect_schedule.hpp>
#include <fishproj/pose/landmark_roi.hpp>
#include <fishproj/pose/tracker.hpp>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "lenses.hpp"
#include "skeleton.hpp"

namespace fishproj {
namespace {

constexpr double kPi = EIGEN_PI;
constexpr double kDeg = kPi / 180.0;
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- min_cost_assignment ----------------------------------------------------------------------

/// The best assignment by trying every one: the most pairs, then the least cost.
std::pair<int, double> brute_force(const Eigen::MatrixXd& c) {
  const int rows = int(c.rows()), cols = int(c.cols());
  std::pair<int, double> best{-1, kInf};
  // Each row takes a column or none (-1); every choice with distinct columns is tried.
  std::vector<int> pick(std::size_t(rows), -1);
  const auto rec = [&](auto&& self, int r, int pairs, double cost, std::vector<bool>& used) {
    if (r == rows) {
      if (pairs > best.first || (pairs == best.first && cost < best.second - 1e-12)) {
        best = {pairs, cost};
      }
      return;
    }
    self(self, r + 1, pairs, cost, used);
    for (int j = 0; j < cols; ++j) {
      if (used[std::size_t(j)] || !std::isfinite(c(r, j))) continue;
      used[std::size_t(j)] = true;
      self(self, r + 1, pairs + 1, cost + c(r, j), used);
      used[std::size_t(j)] = false;
    }
  };
  std::vector<bool> used(std::size_t(cols), false);
  rec(rec, 0, 0, 0.0, used);
  return best;
}

/// Random matrices up to 6 x 6 of every shape, a third of the entries forbidden (infinite or
/// NaN), some costs negative: the assignment has distinct columns, only allowed pairs, and the
/// number of pairs and the cost of the best one.
TEST(Assignment, MatchesEveryPermutation) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> value(-1, 3), coin(0, 1);
  int trials = 0;
  for (int rows = 0; rows <= 6; ++rows) {
    for (int cols = 0; cols <= 6; ++cols) {
      for (int k = 0; k < 12; ++k, ++trials) {
        Eigen::MatrixXd c(rows, cols);
        for (Eigen::Index i = 0; i < c.size(); ++i) {
          const double u = coin(rng);
          c.data()[i] = u < 0.25 ? kInf : u < 0.33 ? std::nan("") : value(rng);
        }
        const std::vector<int> a = min_cost_assignment(c);
        ASSERT_EQ(a.size(), std::size_t(rows));
        std::vector<bool> used(std::size_t(cols), false);
        int pairs = 0;
        double cost = 0;
        for (int i = 0; i < rows; ++i) {
          const int j = a[std::size_t(i)];
          if (j < 0) continue;
          ASSERT_LT(j, cols);
          ASSERT_FALSE(used[std::size_t(j)]);
          ASSERT_TRUE(std::isfinite(c(i, j)));
          used[std::size_t(j)] = true;
          ++pairs;
          cost += c(i, j);
        }
        const auto best = brute_force(c);
        EXPECT_EQ(pairs, std::max(best.first, 0)) << c;
        if (best.first > 0) {
          EXPECT_NEAR(cost, best.second, 1e-9) << c;
        }
      }
    }
  }
  EXPECT_EQ(trials, 7 * 7 * 12);
}

/// The classic case where greedy matching is wrong: the cheapest pair blocks a second one.
TEST(Assignment, TakesMorePairsOverACheaperOne) {
  Eigen::MatrixXd c(2, 2);
  c << 0.1, 0.2,  //
      0.3, kInf;
  EXPECT_EQ(min_cost_assignment(c), (std::vector<int>{1, 0}));
}

// ---- Tracker on hand-made frames ----------------------------------------------------------------

/// A person at (azimuth, elevation) degrees, its box around where a 600 px/rad lens would put
/// it (only the overlap tests look at boxes).
TrackInput person_at(double azimuth_deg, double elevation_deg, int from_track = -1) {
  const double a = azimuth_deg * kDeg, e = elevation_deg * kDeg;
  TrackInput p;
  p.root_ray = Eigen::Vector3d(std::sin(a) * std::cos(e), -std::sin(e), std::cos(a) * std::cos(e));
  p.box = Box{960 + 600 * a - 50, 600 - 600 * e - 120, 100, 240};
  p.from_track = from_track;
  return p;
}

std::vector<int> ids(const std::vector<TrackAssignment>& a) {
  std::vector<int> out;
  for (const auto& x : a) out.push_back(x.track_id);
  return out;
}

/// New people get new ids from 0; the same people a little further on keep theirs; a third
/// gets the next id; a person without a usable ray gets none.
TEST(Tracker, NewPeopleGetNewIdsAndKeepThem) {
  Tracker tracker;
  auto a = tracker.update({person_at(-30, 0), person_at(20, 5)}, 0.0);
  EXPECT_EQ(ids(a), (std::vector<int>{0, 1}));
  EXPECT_TRUE(a[0].new_track && a[1].new_track);
  a = tracker.update({person_at(21, 5), person_at(-29, 0)}, 0.1);
  EXPECT_EQ(ids(a), (std::vector<int>{1, 0}));
  EXPECT_FALSE(a[0].new_track || a[1].new_track || a[0].duplicate || a[1].duplicate);
  TrackInput nowhere = person_at(0, 0);
  nowhere.root_ray.setZero();
  TrackInput nan = person_at(0, 0);
  nan.root_ray.x() = std::nan("");
  a = tracker.update({person_at(-28, 0), person_at(60, -10), nowhere, person_at(22, 5), nan}, 0.2);
  EXPECT_EQ(ids(a), (std::vector<int>{0, 2, -1, 1, -1}));
  EXPECT_TRUE(a[1].new_track);
  EXPECT_EQ(tracker.tracks().size(), 3u);
  EXPECT_THROW(tracker.update({}, std::nan("")), std::invalid_argument);
}

/// The prediction: a person moving 4 degrees a frame is matched at 8 degrees from its last
/// ray, further than the gate of 5 degrees, where its own track predicts it; without prediction
/// it is not.
TEST(Tracker, PredictionFollowsFastPeople) {
  for (const bool predict : {true, false}) {
    TrackerOptions o;
    o.predict = predict;
    o.gate_rad = 5 * kDeg;
    Tracker tracker(o);
    tracker.update({person_at(-40, 0)}, 0.0);
    tracker.update({person_at(-36, 0)}, 0.1);
    tracker.update({person_at(-32, 0)}, 0.2);
    // A missed frame: the track predicts 8 degrees on at the next.
    tracker.update({}, 0.3);
    const auto a = tracker.update({person_at(-24, 0)}, 0.4);
    EXPECT_EQ(a[0].track_id, predict ? 0 : 1) << predict;
    const Track& t = tracker.tracks().front();
    if (predict) {
      EXPECT_NEAR(t.angular_velocity.norm(), 40 * kDeg, 1e-9);
    }
  }
}

/// People found in a track's own crop continue it; a detection of the same person is a
/// duplicate of that track; a detection elsewhere is matched to a lost track or starts one; a
/// person a crop finds outside its track's gate (the crop drifted) is taken as detected.
TEST(Tracker, CropsContinueTheirTracksAndDetectionsOfThemAreDuplicates) {
  Tracker tracker;
  tracker.update({person_at(-30, 0), person_at(30, 0)}, 0.0);
  auto a =
      tracker.update({person_at(-26, 0, 0), person_at(30.5, 0, 1), person_at(-26.3, 0.3)}, 0.1);
  EXPECT_EQ(ids(a), (std::vector<int>{0, 1, 0}));
  EXPECT_FALSE(a[0].duplicate || a[1].duplicate);
  EXPECT_TRUE(a[2].duplicate);  // the detector found person 0 again
  // Track 1's crop loses its person; the detector finds it a little on: track 1 again.
  a = tracker.update({person_at(-22, 0, 0), person_at(31, 0)}, 0.2);
  EXPECT_EQ(ids(a), (std::vector<int>{0, 1}));
  EXPECT_FALSE(a[1].duplicate || a[1].new_track);
  // A second person for one crop is a duplicate (the one further from the prediction); a crop
  // naming a track that does not exist is a detection.
  a = tracker.update({person_at(-17, 0, 0), person_at(-18, 0, 0), person_at(60, 0, 99)}, 0.3);
  EXPECT_EQ(ids(a), (std::vector<int>{0, 0, 2}));
  EXPECT_TRUE(a[0].duplicate);
  EXPECT_FALSE(a[1].duplicate);
  EXPECT_TRUE(a[2].new_track);
  // Track 0's crop finds someone 25 degrees from where track 0 is expected: a new person.
  a = tracker.update({person_at(11, 0, 0)}, 0.4);
  EXPECT_EQ(a[0].track_id, 3);
  EXPECT_TRUE(a[0].new_track);
  EXPECT_EQ(tracker.find(0)->missed, 1);
}

/// Two crops that drift onto one person: the track whose prediction is further off yields and
/// counts as missed; when its person shows again where it predicts, the detector gives it back
/// its id. After more frames than max_missed_frames it is dropped.
TEST(Tracker, TracksOnOnePersonAreMergedAndTheOtherCanComeBack) {
  TrackerOptions o;
  o.max_missed_frames = 4;
  Tracker tracker(o);
  // Person 0 walks right 2 degrees a frame, person 1 left; they meet at 0.
  double t = 0;
  tracker.update({person_at(-10, 0), person_at(10, 0)}, t);
  for (int k = 1; k <= 4; ++k) {
    t = 0.1 * k;
    tracker.update({person_at(-10 + 2 * k, 0, 0), person_at(10 - 2 * k, 0, 1)}, t);
  }
  // Frame 5: both crops see person 0 (at 0.4, moving right), who hides person 1.
  t = 0.5;
  auto a = tracker.update({person_at(0.4, 0, 0), person_at(0.5, 0, 1)}, t);
  EXPECT_EQ(ids(a), (std::vector<int>{0, 0}));
  EXPECT_FALSE(a[0].duplicate);
  EXPECT_TRUE(a[1].duplicate);
  ASSERT_NE(tracker.find(1), nullptr);
  EXPECT_EQ(tracker.find(1)->missed, 1);
  // Frames 6, 7: only track 0 has a crop; person 1 is hidden.
  for (int k = 6; k <= 7; ++k) {
    t = 0.1 * k;
    a = tracker.update({person_at(-10 + 2 * k, 0, 0)}, t);
  }
  // Frame 8: the detector finds both, person 1 where its track predicts (10 - 16 = -6).
  t = 0.8;
  a = tracker.update({person_at(6.1, 0, 0), person_at(-6.2, 0)}, t);
  EXPECT_EQ(ids(a), (std::vector<int>{0, 1}));
  EXPECT_TRUE(a[1].duplicate == false && a[1].new_track == false);
  // Person 1 leaves for good: kept for 4 missed frames, then dropped.
  for (int k = 9; k <= 12; ++k) {
    tracker.update({person_at(-10 + 2 * k, 0, 0)}, 0.1 * k);
    EXPECT_NE(tracker.find(1), nullptr) << k;
  }
  tracker.update({person_at(16, 0, 0)}, 1.3);
  EXPECT_EQ(tracker.find(1), nullptr);
}

/// Two crops that find two people on nearly one ray, one 2.5 m and the other 4.5 m away, are
/// not merged: the distances tell them apart. At one distance they would be.
TEST(Tracker, PeopleOnOneRayAtTwoDistancesAreNotMerged) {
  for (const double far : {4500.0, 2600.0}) {
    Tracker tracker;
    TrackInput a = person_at(-5, 0), b = person_at(5, 0);
    a.distance = 2500, b.distance = far;
    tracker.update({a, b}, 0.0);
    a = person_at(-0.5, 0, 0), b = person_at(0.5, 0, 1);
    a.distance = 2500, b.distance = far;
    const auto got = tracker.update({a, b}, 0.1);
    EXPECT_EQ(ids(got), (std::vector<int>{0, far > 3000 ? 1 : 0})) << far;
    EXPECT_EQ(got[1].duplicate, far < 3000) << far;
  }
}

/// A person who leaves the view and comes back: within max_missed_frames, where the track
/// expects it, the same id; after that, or far from where it is expected, a new one.
TEST(Tracker, PersonWhoLeavesAndComesBack) {
  TrackerOptions o;
  o.max_missed_frames = 5;
  struct Case {
    int frames_away;
    double back_at_deg;  // where it reappears (it stood still at 40 before leaving)
    bool same_id;
  };
  for (const Case c :
       {Case{3, 40.5, true}, Case{5, 41, true}, Case{6, 40.5, false}, Case{3, 70, false}}) {
    Tracker tracker(o);
    tracker.update({person_at(0, 0), person_at(40, 0)}, 0.0);
    tracker.update({person_at(0, 0, 0), person_at(40, 0, 1)}, 0.1);
    double t = 0.1;
    for (int k = 0; k < c.frames_away; ++k) {
      t += 0.1;
      tracker.update({person_at(0, 0, 0)}, t);
    }
    t += 0.1;
    const auto a = tracker.update({person_at(0, 0, 0), person_at(c.back_at_deg, 0)}, t);
    EXPECT_EQ(a[1].track_id, c.same_id ? 1 : 2) << c.frames_away << " " << c.back_at_deg;
    EXPECT_EQ(a[1].new_track, !c.same_id);
  }
}

TEST(Tracker, BadOptionsThrow) {
  const auto with = [](auto change) {
    TrackerOptions o;
    change(o);
    return o;
  };
  EXPECT_THROW(Tracker(with([](TrackerOptions& o) { o.gate_rad = 0; })), std::invalid_argument);
  EXPECT_THROW(Tracker(with([](TrackerOptions& o) { o.gate_rad = std::nan(""); })),
               std::invalid_argument);
  EXPECT_THROW(Tracker(with([](TrackerOptions& o) { o.min_iou = 1.5; })), std::invalid_argument);
  EXPECT_THROW(Tracker(with([](TrackerOptions& o) { o.merge_iou = 0; })), std::invalid_argument);
  EXPECT_THROW(Tracker(with([](TrackerOptions& o) { o.velocity_weight = 0; })),
               std::invalid_argument);
  EXPECT_THROW(Tracker(with([](TrackerOptions& o) { o.max_missed_frames = -1; })),
               std::invalid_argument);
  EXPECT_THROW(Tracker(with([](TrackerOptions& o) { o.crop_drift_margin = -1; })),
               std::invalid_argument);
}

// ---- Two people crossing in a fisheye ---------------------------------------------------------

namespace ex = fishproj::examples;

/// A person walking in a straight line on the floor (m), with a gait.
struct Walk {
  Eigen::Vector2d from, to;
};

/// A crossing: the camera's height (m) and pitch (degrees) and two walks.
struct Crossing {
  const char* name;
  double height, pitch_deg;
  Walk a, b;
};

/// The scenes: people passing one behind the other and side by side in front of a level camera,
/// in front of one tilted down, towards the sensor's side (from 28 to 72 degrees off the axis;
/// the 512 x 512 sensor ends at 76), and under a ceiling camera.
std::vector<Crossing> crossings() {
  const double az = 50 * kDeg;
  const Eigen::Vector2d sight(std::sin(az), std::cos(az)), across(std::cos(az), -std::sin(az));
  return {
      {"level_behind", 1.2, 0, {{-3, 2.5}, {3, 2.5}}, {{3, 4.5}, {-3, 4.5}}},
      {"level_side_by_side", 1.2, 0, {{-3, 3.0}, {3, 3.0}}, {{3, 3.5}, {-3, 3.5}}},
      {"tilted_down", 2.5, -35, {{-2.5, 2.0}, {2.5, 2.0}}, {{2.5, 3.5}, {-2.5, 3.5}}},
      {"rim",
       1.2,
       0,
       {2.5 * sight - 1.0 * across, 2.5 * sight + 1.0 * across},
       {4.0 * sight + 1.0 * across, 4.0 * sight - 1.0 * across}},
      {"ceiling", 2.8, -90, {{-2, -0.25}, {2, -0.25}}, {{2, 0.25}, {-2, 0.25}}},
  };
}

/// The noise of the detections.
struct Noise {
  const char* name;
  double ray_sigma_deg = 0, box_sigma = 0, distance_sigma = 0, miss = 0, false_detection = 0;
};

/// Clean; "real": about a network's root (0.3 deg is 3 px of the sample's lens), 3 % of the
/// box per side, 5 % of the distance; then 3 and 8 times more, with more misses and false
/// detections.
const std::vector<Noise>& noises() {
  static const std::vector<Noise> n{{"clean", 0, 0, 0, 0, 0},
                                    {"real", 0.3, 0.03, 0.05, 0.05, 0.02},
                                    {"noisy", 1.0, 0.05, 0.10, 0.10, 0.05},
                                    {"heavy", 2.5, 0.10, 0.20, 0.20, 0.10}};
  return n;
}

/// One detected person of a frame (`who`: 0, 1, or -1 for a false detection).
struct Seen {
  TrackInput input;
  int who;
  double roi_radius = 0;  ///< roi_from_landmarks() of the person's joints (0: a false one)
};

/// The frames of a crossing at 10 frames/s, 5 s: each person seen where its pelvis projects
/// into the image with at least 12 of its 17 joints and it is not hidden (more than 40 % of its
/// box covered by the box of the person in front); then the noise.
std::vector<std::vector<Seen>> render(const Crossing& c, const Noise& noise, unsigned seed) {
  const ex::Lens& lens = ex::lens("tumvi_512_cam0");
  const auto camera = lens.camera();
  const Eigen::Vector2i size(lens.width, lens.height);
  const Eigen::Matrix3d R_world_cam = ex::camera_orientation(c.pitch_deg);
  const Eigen::Vector3d cam_pos(0, 0, 1000 * c.height);
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0, 1);
  std::uniform_real_distribution<double> uniform(0, 1);
  const ex::Body bodies[2] = {ex::random_body(rng), ex::random_body(rng)};
  const int frames = 51;
  std::vector<std::vector<Seen>> out(frames);
  for (int k = 0; k < frames; ++k) {
    const double s = double(k) / (frames - 1), t = k / 10.0;
    struct Person {
      TrackInput in;
      double distance;
      bool visible;
      double roi_radius;
    } people[2];
    for (int p = 0; p < 2; ++p) {
      const Walk& w = p == 0 ? c.a : c.b;
      const Eigen::Vector2d at = w.from + s * (w.to - w.from),
                            heading = (w.to - w.from).normalized();
      ex::PoseAngles gait;
      const double swing = 25 * std::sin(2 * kPi * 0.9 * t + p);
      gait.leg_flex[0] = swing, gait.leg_flex[1] = -swing;
      gait.knee[0] = 10 + 10 * std::max(0.0, std::sin(2 * kPi * 0.9 * t + p));
      gait.arm_flex[0] = -0.8 * swing, gait.arm_flex[1] = 0.8 * swing;
      gait.elbow[0] = gait.elbow[1] = 15;
      ex::Pose body = ex::pose_from_angles(gait, bodies[p]);
      const double yaw = std::atan2(-heading.x(), heading.y());
      body = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).matrix() * body;
      const Eigen::Vector3d lift(1000 * at.x(), 1000 * at.y(), 80 - body.row(2).minCoeff());
      const ex::Pose cam = R_world_cam.transpose() * ((body.colwise() + lift).colwise() - cam_pos);
      Eigen::Matrix2Xd uv(2, cam.cols());
      int inside = 0;
      bool pelvis_inside = false;
      for (int j = 0; j < cam.cols(); ++j) {
        Eigen::Vector2d q;
        const bool ok = camera.project(Eigen::Vector3d(cam.col(j)), q) && q.x() >= 0 &&
                        q.y() >= 0 && q.x() <= size.x() - 1 && q.y() <= size.y() - 1;
        if (ok) uv.col(inside++) = q;
        if (j == ex::h36m::kPelvis) pelvis_inside = ok;
      }
      people[p].distance = cam.col(ex::h36m::kPelvis).norm();
      people[p].visible = pelvis_inside && inside >= 12;
      people[p].in.root_ray = cam.col(ex::h36m::kPelvis).normalized();
      people[p].in.distance = people[p].distance;
      const auto roi = roi_from_landmarks(cam, LandmarkRoiOptions::h36m());
      people[p].roi_radius = roi ? roi->radius : 0;
      if (people[p].visible) people[p].in.box = ex::person_box(uv.leftCols(inside), 0.1, size);
    }
    for (int p = 0; p < 2; ++p) {
      const Box& mine = people[p].in.box;
      const Box& other = people[1 - p].in.box;
      if (!people[p].visible || !people[1 - p].visible ||
          people[p].distance < people[1 - p].distance) {
        continue;
      }
      const double w =
          std::min(mine.x + mine.width, other.x + other.width) - std::max(mine.x, other.x);
      const double h =
          std::min(mine.y + mine.height, other.y + other.height) - std::max(mine.y, other.y);
      if (w > 0 && h > 0 && w * h > 0.4 * mine.width * mine.height) people[p].visible = false;
    }
    for (int p = 0; p < 2; ++p) {
      if (!people[p].visible || uniform(rng) < noise.miss) continue;
      Seen seen{people[p].in, p, people[p].roi_radius};
      // The ray turned by a random small rotation; the box's sides moved.
      const Eigen::Vector3d r = seen.input.root_ray;
      const Eigen::Vector3d e1 = r.unitOrthogonal(), e2 = r.cross(e1);
      const double sigma = noise.ray_sigma_deg * kDeg;
      const double g1 = gauss(rng), g2 = gauss(rng);
      seen.input.root_ray = (r + sigma * g1 * e1 + sigma * g2 * e2).normalized();
      seen.input.distance *= std::exp(noise.distance_sigma * gauss(rng));
      Box& b = seen.input.box;
      const double dx0 = noise.box_sigma * b.width * gauss(rng),
                   dx1 = noise.box_sigma * b.width * gauss(rng);
      const double dy0 = noise.box_sigma * b.height * gauss(rng),
                   dy1 = noise.box_sigma * b.height * gauss(rng);
      b = Box{b.x + dx0, b.y + dy0, std::max(4.0, b.width - dx0 + dx1),
              std::max(4.0, b.height - dy0 + dy1)};
      out[std::size_t(k)].push_back(seen);
    }
    if (uniform(rng) < noise.false_detection) {
      // A box somewhere on the lens's image.
      for (;;) {
        const double qx = uniform(rng), qy = uniform(rng);
        const Eigen::Vector2d q(qx * (size.x() - 1), qy * (size.y() - 1));
        Eigen::Vector3d ray;
        if (!camera.unproject(q, ray)) continue;
        Seen fake{
            TrackInput{ray, Box{q.x() - 15, q.y() - 35, 30, 70}, -1, 1000 + 4000 * uniform(rng)},
            -1, 0};
        out[std::size_t(k)].push_back(fake);
        break;
      }
    }
  }
  return out;
}

/// What a tracker made of a sequence: frames on which a person had the other person's id (an
/// id is the person's who got it first), and changes of a person's id between its detections.
struct IdStats {
  int swaps = 0, switches = 0, runs_with_swaps = 0, runs = 0;
  void add(const IdStats& o) {
    swaps += o.swaps, switches += o.switches;
    runs_with_swaps += o.runs_with_swaps, runs += o.runs;
  }
};

IdStats track_ids(const std::vector<std::vector<Seen>>& frames, const TrackerOptions& options) {
  Tracker tracker(options);
  std::map<int, int> owner;  // track id -> the person who got it first
  int last_id[2] = {-1, -1};
  IdStats stats;
  stats.runs = 1;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const std::vector<Seen>& seen = frames[k];
    std::vector<TrackInput> in;
    for (const Seen& s : seen) in.push_back(s.input);
    const auto a = tracker.update(in, 0.1 * double(k));
    for (std::size_t i = 0; i < seen.size(); ++i) {
      const int who = seen[i].who, id = a[i].track_id;
      if (who < 0 || a[i].duplicate || id < 0) continue;
      const int first = owner.emplace(id, who).first->second;
      if (first != who) ++stats.swaps;
      if (last_id[who] >= 0 && last_id[who] != id) ++stats.switches;
      last_id[who] = id;
    }
  }
  stats.runs_with_swaps = stats.swaps > 0;
  return stats;
}

constexpr int kSeeds = 10;

/// The measurement behind TrackerOptions' default: every association (ray angle, box overlap,
/// both), with and without the prediction, on every crossing, clean and noisy, 10 seeds each;
/// the table goes to stdout. The default must keep every person's id: no frame with the other
/// person's id in any run.
TEST(Tracker, CrossingAssociationMeasurement) {
  struct Variant {
    std::string name;
    TrackerOptions options;
  };
  std::vector<Variant> variants;
  const auto variant = [&](const std::string& name, auto change) {
    TrackerOptions o;
    o.match = TrackMatch::kRayAngle;
    o.predict = false;
    o.recent_first = false;
    o.ray_cost = RayCost::kAngle;
    o.distance_noise = 0;
    change(o);
    variants.push_back({name, o});
  };
  using O = TrackerOptions;
  variant("ray angle", [](O&) {});
  variant("ray angle, predicted", [](O& o) { o.predict = true; });
  variant("ray angle, predicted, recent first", [](O& o) { o.predict = o.recent_first = true; });
  variant("ray likelihood, predicted", [](O& o) {
    o.predict = true;
    o.ray_cost = RayCost::kLikelihood;
  });
  variant("ray + distance likelihood, predicted", [](O& o) {
    o.predict = true;
    o.ray_cost = RayCost::kLikelihood;
    o.distance_noise = 0.1;
  });
  variant("overlap", [](O& o) { o.match = TrackMatch::kOverlap; });
  variant("overlap, recent first", [](O& o) {
    o.match = TrackMatch::kOverlap;
    o.recent_first = true;
  });
  variant("ray angle + overlap, predicted", [](O& o) {
    o.match = TrackMatch::kRayAngleAndOverlap;
    o.predict = true;
  });
  variant("ray + distance likelihood + overlap, pred.", [](O& o) {
    o.match = TrackMatch::kRayAngleAndOverlap;
    o.predict = true;
    o.ray_cost = RayCost::kLikelihood;
    o.distance_noise = 0.1;
  });
  // The default and its parameters' neighbours.
  variants.push_back({"default", TrackerOptions{}});
  const auto around = [&](const std::string& name, auto change) {
    TrackerOptions o;
    change(o);
    variants.push_back({"default, " + name, o});
  };
  around("velocity weight 0.25", [](O& o) { o.velocity_weight = 0.25; });
  around("velocity weight 1", [](O& o) { o.velocity_weight = 1; });
  around("ray noise 0.3 deg", [](O& o) { o.ray_noise_rad = 0.3 * kDeg; });
  around("ray noise 3 deg", [](O& o) { o.ray_noise_rad = 3 * kDeg; });
  around("drift 3 deg/s", [](O& o) { o.drift_rad_per_s = 3 * kDeg; });
  around("drift 30 deg/s", [](O& o) { o.drift_rad_per_s = 30 * kDeg; });
  around("distance noise 0.03", [](O& o) { o.distance_noise = 0.03; });
  around("distance noise 0.3", [](O& o) { o.distance_noise = 0.3; });
  around("gate 5 deg", [](O& o) { o.gate_rad = 5 * kDeg; });
  around("gate 20 deg", [](O& o) { o.gate_rad = 20 * kDeg; });
  std::printf("%-45s %-6s %22s %22s\n", "association", "noise", "swap frames (runs)", "id changes");
  std::vector<std::vector<std::vector<std::vector<Seen>>>> sequences(noises().size());
  for (std::size_t n = 0; n < noises().size(); ++n) {
    for (const Crossing& c : crossings()) {
      for (unsigned seed = 1; seed <= kSeeds; ++seed) {
        sequences[n].push_back(render(c, noises()[n], seed));
      }
    }
  }
  // Runs with a swap, per variant and noise.
  std::map<std::string, std::vector<int>> runs_with_swaps;
  for (const Variant& v : variants) {
    for (std::size_t n = 0; n < noises().size(); ++n) {
      IdStats all;
      for (const auto& frames : sequences[n]) all.add(track_ids(frames, v.options));
      std::printf("%-45s %-6s %14d (%2d/%2d) %22d\n", v.name.c_str(), noises()[n].name, all.swaps,
                  all.runs_with_swaps, all.runs, all.switches);
      runs_with_swaps[v.name].push_back(all.runs_with_swaps);
    }
  }
  // The default: no swap on the clean and the realistic sequences, and on those and the noisy
  // ones in no more runs than any other association (the heavy ones are measured only: there
  // box overlap keeps more ids, see the table).
  const std::vector<int>& chosen = runs_with_swaps.at("default");
  EXPECT_EQ(chosen[0], 0);
  EXPECT_EQ(chosen[1], 0);
  for (const auto& [name, runs] : runs_with_swaps) {
    if (name.rfind("default", 0) == 0) continue;  // the default's neighbours
    for (std::size_t n = 0; n < 3; ++n) {
      EXPECT_LE(chosen[n], runs[n]) << name << " " << noises()[n].name;
    }
  }
}

/// The crossings per scene for the default: ids never swap, clean and with realistic noise, and
/// on the clean sequences no person's id ever changes; the clean sequences are seen whole (both
/// people in view at the start and the end).
TEST(Tracker, CrossingPeopleNeverSwapIds) {
  for (const Crossing& c : crossings()) {
    for (std::size_t n = 0; n < 2; ++n) {
      const Noise& noise = noises()[n];
      IdStats all;
      for (unsigned seed = 1; seed <= kSeeds; ++seed) {
        const auto frames = render(c, noise, seed);
        if (noise.miss == 0) {
          ASSERT_EQ(frames.front().size(), 2u) << c.name;
          ASSERT_EQ(frames.back().size(), 2u) << c.name;
        }
        all.add(track_ids(frames, TrackerOptions{}));
      }
      EXPECT_EQ(all.swaps, 0) << c.name << " " << noise.name;
      if (noise.miss == 0) {
        EXPECT_EQ(all.switches, 0) << c.name << " " << noise.name;
      }
    }
  }
}

/// The pieces together, as a tracking program uses them: each followed track's next crop is
/// the region of its person's landmarks (roi_from_landmarks()), and the crop finds the visible
/// person whose root lies nearest its centre within two thirds of its radius (the body inside
/// the margin), or loses; the detector runs when DetectSchedule says (interval 10; after a frame
/// on which a kept track was not seen). When the person behind is hidden, both crops find the
/// one in front and the tracks merge; the hidden one's track is kept and found again when the
/// person comes out. Ids never swap on the clean and the realistic sequences, no id changes
/// on the clean ones, and the detector runs on under a third of the frames.
TEST(Tracker, CropsScheduleAndMergesAcrossACrossing) {
  int detector_frames = 0, frames = 0;
  for (const Crossing& c : crossings()) {
    for (std::size_t n = 0; n < 2; ++n) {
      IdStats all;
      for (unsigned seed = 1; seed <= kSeeds; ++seed) {
        // The frames' detections, and each person's truth where visible (the crops see the
        // same noisy measurements as the detector would: one draw per person and frame).
        const auto seq = render(c, noises()[n], seed);
        Tracker tracker;
        DetectSchedule schedule;
        std::map<int, double> radius_of;  // each track's last region radius
        std::map<int, int> owner;
        int last_id[2] = {-1, -1};
        IdStats stats;
        stats.runs = 1;
        for (std::size_t k = 0; k < seq.size(); ++k) {
          std::vector<Seen> in;
          for (const Track& tr : tracker.tracks()) {
            if (tr.missed > 0) continue;
            const double r = radius_of[tr.id];
            const Seen* best = nullptr;
            for (const Seen& s : seq[k]) {
              const double a = angle_between(s.input.root_ray, tr.ray);
              if (s.who >= 0 && a < r / 1.5 &&
                  (!best || a < angle_between(best->input.root_ray, tr.ray))) {
                best = &s;
              }
            }
            if (!best) continue;
            Seen hinted = *best;
            hinted.input.from_track = tr.id;
            in.push_back(hinted);
          }
          const DetectReason why = schedule.next();
          if (why != DetectReason::kNone) {
            for (const Seen& s : seq[k]) in.push_back(s);
          }
          std::vector<TrackInput> inputs;
          for (const Seen& s : in) inputs.push_back(s.input);
          const auto a = tracker.update(inputs, 0.1 * double(k));
          for (std::size_t i = 0; i < in.size(); ++i) {
            if (a[i].duplicate || a[i].track_id < 0) continue;
            radius_of[a[i].track_id] = in[i].roi_radius;
            const int who = in[i].who, id = a[i].track_id;
            if (who < 0) continue;
            if (owner.emplace(id, who).first->second != who) ++stats.swaps;
            if (last_id[who] >= 0 && last_id[who] != id) ++stats.switches;
            last_id[who] = id;
          }
          // Lost: a kept track not seen on this frame (its crop found nobody or someone else,
          // it yielded its person, or it had no crop).
          int followed = 0, lost = 0;
          for (const Track& tr : tracker.tracks()) {
            followed += tr.missed == 0;
            lost += tr.missed > 0;
          }
          schedule.record(FrameOutcome{why != DetectReason::kNone, followed, lost});
          detector_frames += why != DetectReason::kNone;
          ++frames;
        }
        stats.runs_with_swaps = stats.swaps > 0;
        all.add(stats);
      }
      std::printf("%-20s %-6s swap frames %3d (runs %2d/%2d), id changes %3d\n", c.name,
                  noises()[n].name, all.swaps, all.runs_with_swaps, all.runs, all.switches);
      EXPECT_EQ(all.swaps, 0) << c.name << " " << noises()[n].name;
      if (n == 0) {
        EXPECT_EQ(all.switches, 0) << c.name;
      }
    }
  }
  std::printf("the detector ran on %d of %d frames\n", detector_frames, frames);
  EXPECT_LT(detector_frames, frames / 3);
}

/// The order in which a frame's people are passed does not change any id.
TEST(Tracker, IdsDoNotDependOnTheOrderOfAFramesPeople) {
  for (const Crossing& c : crossings()) {
    const auto frames = render(c, noises()[2], 3);
    Tracker a, b;
    std::mt19937 rng(17);
    for (std::size_t k = 0; k < frames.size(); ++k) {
      std::vector<std::size_t> perm(frames[k].size());
      std::iota(perm.begin(), perm.end(), 0);
      std::shuffle(perm.begin(), perm.end(), rng);
      std::vector<TrackInput> in, shuffled;
      for (const Seen& s : frames[k]) in.push_back(s.input);
      for (const std::size_t i : perm) shuffled.push_back(frames[k][i].input);
      const auto x = a.update(in, 0.1 * double(k)), y = b.update(shuffled, 0.1 * double(k));
      for (std::size_t i = 0; i < perm.size(); ++i) {
        EXPECT_EQ(x[perm[i]].track_id, y[i].track_id) << c.name << " frame " << k;
        EXPECT_EQ(x[perm[i]].duplicate, y[i].duplicate) << c.name << " frame " << k;
      }
    }
  }
}

// ---- DetectSchedule
// -------------------------------------------------------------------------------

/// The first frame runs the detector (no tracks); then every `interval` frames while the
/// tracks hold; the frame after a lost track; every frame while nobody is followed.
TEST(DetectSchedule, RunsWithoutTracksAfterALossAndAtTheInterval) {
  DetectSchedule s(DetectScheduleOptions{3, 0.5});
  std::string log;
  // Per frame: tracks followed into the next frame and tracks lost on it.
  const int followed[] = {2, 2, 2, 2, 2, 1, 1, 1, 1, 0, 0, 1, 1, 1, 1};
  const int lost[] = {0, 0, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 0};
  for (int k = 0; k < 15; ++k) {
    const DetectReason r = s.next();
    log += r == DetectReason::kNone ? "." : std::string(1, to_string(r)[0]);
    s.record(FrameOutcome{r != DetectReason::kNone, followed[k], lost[k]});
  }
  // n: no tracks, t: a track lost, i: the interval.
  EXPECT_EQ(log, "n..i..t..inn..i");
  EXPECT_TRUE(s.lost(0.49));
  EXPECT_TRUE(s.lost(std::nan("")));
  EXPECT_FALSE(s.lost(0.5));
  s.reset();
  EXPECT_EQ(s.next(), DetectReason::kNoTracks);
}

/// Interval 1 runs the detector on every frame; frames_until_interval() counts down.
TEST(DetectSchedule, IntervalOneAndTheCountdown) {
  DetectSchedule every(DetectScheduleOptions{1, 0.5});
  for (int k = 0; k < 5; ++k) {
    EXPECT_NE(every.next(), DetectReason::kNone);
    every.record(FrameOutcome{true, 3, 0});
  }
  DetectSchedule s(DetectScheduleOptions{4, 0.5});
  s.record(FrameOutcome{true, 1, 0});
  for (const int left : {3, 2, 1, 0}) {
    EXPECT_EQ(s.frames_until_interval(), left);
    EXPECT_EQ(s.next(), left == 0 ? DetectReason::kInterval : DetectReason::kNone);
    if (left > 0) s.record(FrameOutcome{false, 1, 0});
  }
  EXPECT_THROW(DetectSchedule(DetectScheduleOptions{0, 0.5}), std::invalid_argument);
  EXPECT_THROW(DetectSchedule(DetectScheduleOptions{-2, 0.5}), std::invalid_argument);
  EXPECT_THROW(DetectSchedule(DetectScheduleOptions{5, 1.5}), std::invalid_argument);
}

}  // namespace
}  // namespace fishproj
