// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Track identities for a video's people: each frame's people are matched to tracks by the
/// angle between their root rays (seen from the camera centre, so the rule holds anywhere on a
/// fisheye) and/or the overlap of their boxes, gated; new people get new ids, lost tracks are
/// kept for a while, and two tracks that end up on one person are merged.
///
/// A frame's people come from two sources. A person found in a track's own crop (the crop made
/// from the track's last landmarks, as MediaPipe tracks) names that track (`from_track`) and
/// continues it. A person from the detector names none and is matched: to a track already
/// continued this frame when it is the same person (then it is a duplicate the caller drops),
/// else to a track that was not (a lost one or one that had no crop), else it starts a track.
///
/// Matching (Tracker::update()):
/// 1. Every track predicts its root ray at the frame's time by turning its last ray at its
///    angular velocity (a rotation vector per second, an exponential average of its last
///    observations; zero for a new track). The rotation is about the camera centre, so the
///    prediction is the same on any part of the lens.
/// 2. A person naming a live track continues it if it passes the track's gate (see step 4; of
///    two naming one track, the one that fits its prediction better; the other is a
///    duplicate). One that does not, or (RayCost::kLikelihood) that fits a track no person of
///    the frame names better by more than crop_drift_margin, is taken as detected: the crop
///    drifted onto someone else (e.g. onto a person who walked into it while the track's own
///    person was hidden, and whose own crop missed them).
/// 3. A detected person who is the same person (see below) as one of step 2 is a duplicate of
///    that track.
/// 4. The other detected people are assigned to the tracks not continued yet by
///    min_cost_assignment(): as many pairs as the gate allows, then the least total cost. The
///    gate: the angle between the person's root ray and the track's prediction up to gate_rad
///    (kRayAngle), the IoU of the person's box and the track's last box from min_iou on
///    (kOverlap), both (kRayAngleAndOverlap). The cost: the misfit of the ray, plus 1 - IoU where
///    boxes count, or 1 - IoU alone (kOverlap). The ray's misfit (RayCost::kLikelihood) is the
///    negative log-likelihood of the ray and, where both are known, of the root's distance, under
///    the prediction's uncertainty (the person's and the track's last measurement are both noisy,
///    and the prediction drifts with the time \f$\Delta t\f$ since the track was seen):
///    \f$\frac{\theta^2}{2\sigma^2} + \ln \sigma^2\f$ with
///    \f$\sigma^2 = 2\sigma_r^2 + (\dot\sigma_r \Delta t)^2\f$, plus
///    \f$\frac{\ln^2(d / d_t)}{2 s^2} + \ln s\f$ with
///    \f$s^2 = 2\sigma_d^2 + (\dot\sigma_d \Delta t)^2\f$ (ray_noise_rad, drift_rad_per_s,
///    distance_noise, distance_drift_per_s).
///    So a track seen on the last frame is preferred to one lost for a while at the same
///    angle, and of two people on nearly one ray the one at the track's distance is taken.
///    RayCost::kAngle takes the angle over the gate instead. With recent_first, the tracks
///    seen on the last frame are served first, then those missed on one frame, and so on.
/// 5. Two tracks continued this frame whose people are the same person are merged: the one
///    whose person fits its own prediction better (the lower id where equal) keeps the person;
///    the other's is marked duplicate and it counts as missed, so that it can come back
///    (MediaPipe's crops drift onto a neighbour when two people cross: the person in front is
///    then seen in both crops, while the one behind is hidden).
/// 6. Detected people matched to nothing start tracks with new ids (counting up from 0, never
///    reused); one who is the same person as another such person is a duplicate of it.
/// 7. A track not continued this frame is missed; after more than max_missed_frames frames in a
///    row it is dropped.
/// "The same person": root rays within merge_rad (kRayAngle), boxes of IoU at least merge_iou
/// (kOverlap), both (kRayAngleAndOverlap); where both distances are known and distance_noise
/// is > 0, also distances within a factor exp(3 distance_noise) of each other (two people on
/// one ray, one behind the other, are not merged).
///
/// A person who leaves the view and comes back: while the track is kept (at most
/// max_missed_frames frames missed in a row), a detected person within the gate of its
/// prediction (which goes on at the track's last angular velocity) gets the track's id again;
/// later, or elsewhere, a new id. Ids are not told apart by appearance: another person who
/// appears where a lost track expects its own within that time takes its id.
///
/// Deterministic: the result depends on the people and their sources only, not on the order
/// in which they are passed (they are sorted by a key of their contents first), so a frame's
/// people may be collected from threads in any order.
///
/// The defaults were chosen by measurement on simulated sequences of two people crossing in
/// TUM-VI's 195° fisheye, 5 scenes (one behind the other and side by side before a level
/// camera, before one tilted down 35°, towards the sensor's side, under a ceiling camera),
/// 10 seeds each, with the person behind hidden where the boxes overlap, clean and with three
/// levels of noise on the detections (tests/test_tracker.cpp, Tracker.CrossingAssociation-
/// Measurement, prints the table). Runs of 50 in which a person ever took the other's id:
///
/// | association | clean | real | noisy | heavy |
/// |---|---:|---:|---:|---:|
/// | ray angle, no prediction | 14 | 14 | 21 | 31 |
/// | ray angle, predicted | 2 | 4 | 12 | 39 |
/// | ray angle, predicted, recent first | 0 | 3 | 10 | 30 |
/// | ray likelihood, predicted | 0 | 0 | 11 | 40 |
/// | ray and distance likelihood, predicted (default) | 0 | 0 | 1 | 40 |
/// | box overlap | 25 | 24 | 26 | 26 |
/// | box overlap, recent first | 0 | 4 | 14 | 15 |
/// | ray angle and overlap, predicted | 0 | 4 | 6 | 24 |
/// | ray and distance likelihood and overlap, predicted | 0 | 4 | 5 | 24 |
///
/// Noise per detection (ray, box side, distance, misses, false detections): real 0.3°, 3 %,
/// 5 %, 5 %, 2 % (0.3° is 3 px of a 1920 x 1200 fisheye); noisy 1°, 5 %, 10 %, 10 %, 5 %;
/// heavy 2.5°, 10 %, 20 %, 20 %, 10 %. Under heavy noise the velocities are mostly noise, the
/// distances twice as noisy as distance_noise allows, and box overlap (recent first) keeps ids
/// best; without distances (NaN) the default is the ray likelihood row. The neighbours of the
/// default's parameters (velocity weight 0.25 and 1, ray noise 0.3° and 3°, drift 3 and
/// 30°/s, distance noise 0.03 and 0.3, gate 5° and 20°) swap in 0 or 1 runs of 50 on the
/// real sequences and 1 to 9 on the noisy ones. With the crops of a tracking program in the
/// loop (Tracker.CropsScheduleAndMergesAcrossACrossing: each followed track's crop finds the
/// person nearest its centre, the detector runs as DetectSchedule says at interval 10) no id
/// swaps on the clean and real sequences of any scene with crop_drift_margin 0, 0.5, 1 or 1.5
/// (the same ids for each; 2 and 3 let one swap through); the default is 1.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "fishproj/geometry/look_at.hpp"
#include "fishproj/pose/assignment.hpp"
#include "fishproj/warp/crop_camera.hpp"
#include "fishproj/warp/views.hpp"

namespace fishproj {

/// How people are matched to tracks.
enum class TrackMatch {
  kRayAngle,            ///< the angle between root rays
  kOverlap,             ///< the intersection over union of boxes (input pixels)
  kRayAngleAndOverlap,  ///< both
};

/// The cost of a person's root ray against a track's prediction.
enum class RayCost {
  kAngle,       ///< the angle (over the gate)
  kLikelihood,  ///< the angle against the prediction's uncertainty (see TrackerOptions)
};

/// Options of Tracker.
struct TrackerOptions {
  TrackMatch match = TrackMatch::kRayAngle;
  /// Predict each track's root ray at its angular velocity (else at its last ray).
  bool predict = true;
  /// Offer the detected people to the tracks seen most recently first (the tracks missed on
  /// no frame, then those missed on one, ...; DeepSORT's matching cascade), so that a lost
  /// track cannot take the person of a track that is still followed; else to all at once.
  bool recent_first = false;
  RayCost ray_cost = RayCost::kLikelihood;
  double ray_noise_rad = 1.0 * double(EIGEN_PI) / 180.0;  ///< a root ray's noise (kLikelihood)
  /// How fast a prediction's uncertainty grows with the time since the track was seen
  /// (kLikelihood).
  double drift_rad_per_s = 10.0 * double(EIGEN_PI) / 180.0;
  /// The relative noise of a root's distance (kLikelihood; 0: distances are not used), and how
  /// fast it grows with the time since the track was seen (per second).
  double distance_noise = 0.1;
  double distance_drift_per_s = 0.5;
  /// A person found in a track's crop who fits another track, one that no person of the frame
  /// names, better by more than this (in negative log-likelihood, kLikelihood) is taken as
  /// detected: the crop drifted onto that track's person, who its own crop missed.
  double crop_drift_margin = 1.0;
  /// The weight of the newest measurement in the angular velocity (an exponential average);
  /// 1 takes the last two observations alone.
  double velocity_weight = 0.5;
  double gate_rad = 10.0 * double(EIGEN_PI) / 180.0;  ///< largest angle to a track's prediction
  double min_iou = 0.1;                               ///< least overlap with a track's last box
  double merge_rad = 2.0 * double(EIGEN_PI) / 180.0;  ///< root rays closer: the same person
  double merge_iou = 0.7;                             ///< boxes overlapping more: the same person
  int max_missed_frames = 10;  ///< a track missed for more frames in a row is dropped
};

/// One person of a frame, as the tracker sees it.
struct TrackInput {
  /// The direction from the camera centre to the person's root (input camera frame; any
  /// length but 0, e.g. the root itself in mm).
  Eigen::Vector3d root_ray = Eigen::Vector3d::UnitZ();
  Box box;              ///< the person's box in input pixels (for kOverlap)
  int from_track = -1;  ///< the id of the track whose crop found the person; -1: the detector
  /// The root's distance from the camera centre (any unit, the same for every person), NaN
  /// where unknown: with RayCost::kLikelihood and distance_noise > 0 it tells apart two people
  /// on nearly one ray (one behind the other).
  double distance = std::numeric_limits<double>::quiet_NaN();
};

/// What update() made of one person.
struct TrackAssignment {
  int track_id = -1;  ///< the person's track; -1 for a person without a finite, non-zero ray
  /// The person is one that another entry of the frame already gives for this track (drop
  /// it), or whose track was merged into `track_id`'s.
  bool duplicate = false;
  bool new_track = false;  ///< the track started with this person
};

/// A track.
struct Track {
  int id = 0;
  Eigen::Vector3d ray = Eigen::Vector3d::UnitZ();              ///< last seen root ray (unit)
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  ///< rotation vector, rad/s
  Box box;                                                     ///< last seen box
  double distance = std::numeric_limits<double>::quiet_NaN();  ///< last known distance
  double last_time_s = 0;                                      ///< when it was last seen
  int missed = 0;  ///< frames missed in a row (0: seen in the last frame)
  int seen = 0;    ///< frames seen in all
};

/// \brief Track identities over a video's frames (see the file's documentation).
class Tracker {
 public:
  /// \throws std::invalid_argument for options that are not finite or out of range.
  explicit Tracker(const TrackerOptions& options = {});

  /// \brief The frame at `time_s` (seconds) with its people: assigns each one a track.
  /// Times should increase; a time not after a track's last one predicts no motion for it.
  /// \throws std::invalid_argument for a time that is not finite.
  std::vector<TrackAssignment> update(const std::vector<TrackInput>& people, double time_s);

  /// The live tracks, in id order (those seen in the last frame have missed == 0).
  const std::vector<Track>& tracks() const { return tracks_; }
  /// The track of that id, or nullptr.
  const Track* find(int id) const;
  /// The root ray `track` predicts at `time_s` (unit).
  Eigen::Vector3d predicted_ray(const Track& track, double time_s) const;
  /// True where the two people are one by the options' rule ("the same person").
  bool same_person(const TrackInput& a, const TrackInput& b) const;
  const TrackerOptions& options() const { return options_; }
  /// Drops every track; ids start again from 0.
  void reset() {
    tracks_.clear();
    next_id_ = 0;
  }

 private:
  TrackerOptions options_;
  std::vector<Track> tracks_;
  int next_id_ = 0;
};

// ---------------------------------------------------------------------------------------------

inline Tracker::Tracker(const TrackerOptions& options) : options_(options) {
  const auto fail = [](const char* what) {
    throw std::invalid_argument(std::string("fishproj::Tracker: ") + what);
  };
  const TrackerOptions& o = options_;
  if (!(o.gate_rad > 0 && o.gate_rad <= double(EIGEN_PI))) fail("gate_rad must be in (0, pi]");
  if (!(o.merge_rad >= 0 && o.merge_rad <= double(EIGEN_PI))) {
    fail("merge_rad must be in [0, pi]");
  }
  if (!(o.min_iou >= 0 && o.min_iou <= 1)) fail("min_iou must be in [0, 1]");
  if (!(o.merge_iou > 0 && o.merge_iou <= 1)) fail("merge_iou must be in (0, 1]");
  if (!(o.velocity_weight > 0 && o.velocity_weight <= 1)) {
    fail("velocity_weight must be in (0, 1]");
  }
  if (o.max_missed_frames < 0) fail("max_missed_frames must be >= 0");
  if (!(o.ray_noise_rad > 0 && std::isfinite(o.ray_noise_rad))) {
    fail("ray_noise_rad must be finite and > 0");
  }
  if (!(o.drift_rad_per_s >= 0 && std::isfinite(o.drift_rad_per_s))) {
    fail("drift_rad_per_s must be finite and >= 0");
  }
  if (!(o.distance_noise >= 0 && std::isfinite(o.distance_noise)) ||
      !(o.distance_drift_per_s >= 0 && std::isfinite(o.distance_drift_per_s))) {
    fail("distance_noise and distance_drift_per_s must be finite and >= 0");
  }
  if (!(o.crop_drift_margin >= 0 && std::isfinite(o.crop_drift_margin))) {
    fail("crop_drift_margin must be finite and >= 0");
  }
}

inline const Track* Tracker::find(int id) const {
  const auto it = std::lower_bound(tracks_.begin(), tracks_.end(), id,
                                   [](const Track& t, int i) { return t.id < i; });
  return it != tracks_.end() && it->id == id ? &*it : nullptr;
}

inline Eigen::Vector3d Tracker::predicted_ray(const Track& track, double time_s) const {
  const double dt = time_s - track.last_time_s;
  const double angle = track.angular_velocity.norm() * dt;
  if (!options_.predict || !(dt > 0) || !(angle > 0)) return track.ray;
  return (Eigen::AngleAxisd(angle, track.angular_velocity.normalized()) * track.ray).normalized();
}

inline bool Tracker::same_person(const TrackInput& a, const TrackInput& b) const {
  const double ratio = std::abs(std::log(a.distance / b.distance));
  if (options_.distance_noise > 0 && std::isfinite(ratio) && ratio > 3 * options_.distance_noise) {
    return false;
  }
  const bool rays = angle_between(a.root_ray, b.root_ray) < options_.merge_rad;
  const bool boxes = box_iou(a.box, b.box) >= options_.merge_iou;
  switch (options_.match) {
    case TrackMatch::kRayAngle:
      return rays;
    case TrackMatch::kOverlap:
      return boxes;
    case TrackMatch::kRayAngleAndOverlap:
      break;
  }
  return rays && boxes;
}

inline std::vector<TrackAssignment> Tracker::update(const std::vector<TrackInput>& people,
                                                    double time_s) {
  if (!std::isfinite(time_s)) {
    throw std::invalid_argument("fishproj::Tracker::update: the time must be finite");
  }
  const std::size_t n = people.size();
  std::vector<TrackAssignment> out(n);
  // The people with a usable ray, in a canonical order (their contents), so that the result does
  // not depend on the order they were collected in.
  std::vector<std::size_t> order;
  std::vector<Eigen::Vector3d> ray(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double norm = people[i].root_ray.norm();
    if (!people[i].root_ray.allFinite() || !(norm > 0)) continue;
    ray[i] = people[i].root_ray / norm;
    order.push_back(i);
  }
  const auto key = [&](std::size_t i) {
    const Box& b = people[i].box;
    return std::make_tuple(people[i].from_track, ray[i].x(), ray[i].y(), ray[i].z(), b.x, b.y,
                           b.width, b.height);
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return key(a) < key(b); });

  // The person continuing each track this frame (index into people), and its distance to the
  // track's prediction.
  const std::size_t nt = tracks_.size();
  std::vector<long> person_of(nt, -1);
  std::vector<double> error_of(nt, 0.0);
  std::vector<Eigen::Vector3d> predicted(nt);
  for (std::size_t t = 0; t < nt; ++t) predicted[t] = predicted_ray(tracks_[t], time_s);
  const auto track_index = [&](int id) -> long {
    const Track* tr = find(id);
    return tr ? long(tr - tracks_.data()) : -1;
  };
  const auto input_of = [&](std::size_t i) {
    TrackInput in = people[i];
    in.root_ray = ray[i];
    return in;
  };
  // How far person i lies from track t's prediction: the angle over the gate (kAngle), or the
  // negative log-likelihood of the ray and the distance under the prediction's uncertainty.
  const auto misfit = [&](std::size_t i, std::size_t t) {
    const double angle = angle_between(ray[i], predicted[t]);
    if (options_.ray_cost == RayCost::kAngle) return angle / options_.gate_rad;
    const double dt = std::max(0.0, time_s - tracks_[t].last_time_s);
    // Both the person's ray and the track's last one are noisy: twice the variance.
    const double s2 = 2 * options_.ray_noise_rad * options_.ray_noise_rad +
                      options_.drift_rad_per_s * options_.drift_rad_per_s * dt * dt;
    double cost = 0.5 * angle * angle / s2 + std::log(s2);
    const double d = people[i].distance, d_track = tracks_[t].distance;
    if (options_.distance_noise > 0 && d > 0 && d_track > 0 && std::isfinite(d) &&
        std::isfinite(d_track)) {
      const double ratio = std::log(d / d_track);
      const double r2 = 2 * options_.distance_noise * options_.distance_noise +
                        options_.distance_drift_per_s * options_.distance_drift_per_s * dt * dt;
      cost += 0.5 * ratio * ratio / r2 + 0.5 * std::log(r2);
    }
    return cost;
  };
  // Whether person i passes track t's gate, by the options' rule.
  const auto in_gate = [&](std::size_t i, std::size_t t) {
    const bool angle_ok = angle_between(ray[i], predicted[t]) <= options_.gate_rad;
    const bool iou_ok = box_iou(people[i].box, tracks_[t].box) >= options_.min_iou;
    switch (options_.match) {
      case TrackMatch::kRayAngle:
        return angle_ok;
      case TrackMatch::kOverlap:
        return iou_ok;
      case TrackMatch::kRayAngleAndOverlap:
        break;
    }
    return angle_ok && iou_ok;
  };

  // 2. People found in a track's own crop.
  std::vector<char> named(nt, 0);  // tracks that a person names
  for (const std::size_t i : order) {
    const long t = people[i].from_track >= 0 ? track_index(people[i].from_track) : -1;
    if (t >= 0) named[std::size_t(t)] = 1;
  }
  // The crop drifted onto someone else: the person is outside the track's gate, or (with the
  // likelihood) fits a track that no person names by more than crop_drift_margin better.
  const auto drifted = [&](std::size_t i, std::size_t t) {
    if (!in_gate(i, t)) return true;
    if (options_.ray_cost != RayCost::kLikelihood) return false;
    const double own = misfit(i, t);
    for (std::size_t u = 0; u < nt; ++u) {
      if (!named[u] && in_gate(i, u) && misfit(i, u) + options_.crop_drift_margin < own) {
        return true;
      }
    }
    return false;
  };
  std::vector<std::size_t> detected;
  for (const std::size_t i : order) {
    const long t = people[i].from_track >= 0 ? track_index(people[i].from_track) : -1;
    if (t < 0 || drifted(i, std::size_t(t))) {
      detected.push_back(i);
      continue;
    }
    const std::size_t tt = std::size_t(t);
    out[i].track_id = tracks_[tt].id;
    const double error = misfit(i, tt);
    if (person_of[tt] >= 0) {
      // A second person for the same crop: the one closer to the prediction continues it.
      if (!(error < error_of[tt])) {
        out[i].duplicate = true;
        continue;
      }
      out[std::size_t(person_of[tt])].duplicate = true;
    }
    person_of[tt] = long(i);
    error_of[tt] = error;
  }
  // 3. Detected people that a crop already found.
  std::vector<std::size_t> unmatched;
  for (const std::size_t i : detected) {
    long same = -1;
    for (std::size_t t = 0; t < nt && same < 0; ++t) {
      if (person_of[t] >= 0 && same_person(input_of(i), input_of(std::size_t(person_of[t])))) {
        same = long(t);
      }
    }
    if (same >= 0) {
      out[i].track_id = tracks_[std::size_t(same)].id;
      out[i].duplicate = true;
    } else {
      unmatched.push_back(i);
    }
  }
  // 4. The other detected people against the tracks not continued yet: those seen most
  // recently first (when recent_first), each group by the least cost.
  const double inf = std::numeric_limits<double>::infinity();
  const auto pair_cost = [&](std::size_t i, std::size_t t) {
    if (!in_gate(i, t)) return inf;
    const double overlap = 1 - box_iou(people[i].box, tracks_[t].box);
    switch (options_.match) {
      case TrackMatch::kRayAngle:
        return misfit(i, t);
      case TrackMatch::kOverlap:
        return overlap;
      case TrackMatch::kRayAngleAndOverlap:
        break;
    }
    return misfit(i, t) + overlap;
  };
  std::vector<int> levels;
  for (std::size_t t = 0; t < nt; ++t) {
    if (person_of[t] < 0) levels.push_back(options_.recent_first ? tracks_[t].missed : 0);
  }
  std::sort(levels.begin(), levels.end());
  levels.erase(std::unique(levels.begin(), levels.end()), levels.end());
  for (const int level : levels) {
    std::vector<std::size_t> free_tracks;
    for (std::size_t t = 0; t < nt; ++t) {
      if (person_of[t] < 0 && (!options_.recent_first || tracks_[t].missed == level)) {
        free_tracks.push_back(t);
      }
    }
    Eigen::MatrixXd cost(Eigen::Index(unmatched.size()), Eigen::Index(free_tracks.size()));
    for (std::size_t a = 0; a < unmatched.size(); ++a) {
      for (std::size_t b = 0; b < free_tracks.size(); ++b) {
        cost(Eigen::Index(a), Eigen::Index(b)) = pair_cost(unmatched[a], free_tracks[b]);
      }
    }
    const std::vector<int> match = min_cost_assignment(cost);
    std::vector<std::size_t> left;
    for (std::size_t a = 0; a < unmatched.size(); ++a) {
      const std::size_t i = unmatched[a];
      if (match[a] < 0) {
        left.push_back(i);
        continue;
      }
      const std::size_t t = free_tracks[std::size_t(match[a])];
      person_of[t] = long(i);
      error_of[t] = misfit(i, t);
      out[i].track_id = tracks_[t].id;
    }
    unmatched = left;
  }
  const std::vector<std::size_t>& newcomers = unmatched;
  // 5. Two continued tracks on one person: the one whose prediction is further off yields.
  for (std::size_t s = 0; s < nt; ++s) {
    for (std::size_t t = s + 1; t < nt && person_of[s] >= 0; ++t) {
      if (person_of[t] < 0) continue;
      const std::size_t ps = std::size_t(person_of[s]), pt = std::size_t(person_of[t]);
      if (!same_person(input_of(ps), input_of(pt))) continue;
      const bool s_keeps = error_of[s] <= error_of[t];
      const std::size_t keep = s_keeps ? s : t, yield = s_keeps ? t : s;
      const std::size_t dropped = std::size_t(person_of[yield]);
      out[dropped].track_id = tracks_[keep].id;
      out[dropped].duplicate = true;
      person_of[yield] = -1;
    }
  }
  // Continue the tracks that have a person.
  for (std::size_t t = 0; t < nt; ++t) {
    Track& tr = tracks_[t];
    if (person_of[t] < 0) {
      ++tr.missed;
      continue;
    }
    const std::size_t i = std::size_t(person_of[t]);
    const double dt = time_s - tr.last_time_s;
    if (dt > 0) {
      const Eigen::Vector3d axis = tr.ray.cross(ray[i]);
      const double sine = axis.norm();
      const Eigen::Vector3d omega =
          sine > 0 ? Eigen::Vector3d(axis * (angle_between(tr.ray, ray[i]) / sine / dt))
                   : Eigen::Vector3d::Zero();
      tr.angular_velocity =
          tr.seen < 2 ? omega
                      : Eigen::Vector3d(tr.angular_velocity +
                                        options_.velocity_weight * (omega - tr.angular_velocity));
      tr.last_time_s = time_s;
    }
    tr.ray = ray[i];
    tr.box = people[i].box;
    if (std::isfinite(people[i].distance) && people[i].distance > 0) {
      tr.distance = people[i].distance;
    }
    tr.missed = 0;
    ++tr.seen;
  }
  // 7. Drop the tracks lost too long (before the newcomers, which are appended in id order).
  tracks_.erase(
      std::remove_if(tracks_.begin(), tracks_.end(),
                     [&](const Track& tr) { return tr.missed > options_.max_missed_frames; }),
      tracks_.end());
  // 6. New tracks.
  std::vector<std::size_t> started;
  for (const std::size_t i : newcomers) {
    const auto same = std::find_if(started.begin(), started.end(), [&](std::size_t k) {
      return same_person(input_of(i), input_of(k));
    });
    if (same != started.end()) {
      out[i].track_id = out[*same].track_id;
      out[i].duplicate = true;
      continue;
    }
    Track tr;
    tr.id = next_id_++;
    tr.ray = ray[i];
    tr.box = people[i].box;
    if (std::isfinite(people[i].distance) && people[i].distance > 0) {
      tr.distance = people[i].distance;
    }
    tr.last_time_s = time_s;
    tr.seen = 1;
    tracks_.push_back(tr);
    out[i].track_id = tr.id;
    out[i].new_track = true;
    started.push_back(i);
  }
  return out;
}

}  // namespace fishproj
