// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// One person per person: the detections of one image (found in several views, which overlap,
/// or twice in one) merged into one per person, greedily by falling score. Two rules tell one
/// person's detections from two people's:
///  - by their boxes in the input image: the intersection over the smaller box, which a box
///    nested in another (a detection of part of a person) fills, where the intersection over
///    the union is only their area ratio;
///  - by their keypoints' rays, for detectors that give the hips' midpoint and the body's
///    circle (a RayRoi, fishproj/warp/roi.hpp): the same person where the hips' rays lie
///    within a share of the body's angular radius of each other and the radii agree, in ray
///    space, so that the lens's distortion of the boxes does not enter.
/// Pixel convention: boxes in input pixels, pixel centres at integers.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <vector>

#include "fishproj/geometry/look_at.hpp"
#include "fishproj/warp/crop_camera.hpp"
#include "fishproj/warp/roi.hpp"

namespace fishproj {

/// The rule that tells one person's detections from two people's.
enum class MergeRule {
  kSmallerBoxOverlap,  ///< box_ios() above MergeOptions::min_overlap
  /// The keypoints' rays where both detections have them (MergeOptions::max_center_share,
  /// max_radius_ratio), else the boxes as kSmallerBoxOverlap.
  kKeypointRays,
};

/// Options of merge_people(). The default rule and threshold were chosen by measurement: over
/// 18 detection runs (BlazePose's detector and HOG; panorama and pinhole views; up known and not;
/// three fisheye scenes with 2 to 8 people, 60 people in all), the boxes at 0.5 left 6
/// duplicates and merged no two people (0.3: 5 and 2; 0.7: 8 and 0), the keypoints' rays 15 to
/// 41 duplicates however loose (the detector's hips and radius move by up to a body's radius
/// between views, most for people cut by a border or near a view's rim).
struct MergeOptions {
  MergeRule rule = MergeRule::kSmallerBoxOverlap;
  /// kSmallerBoxOverlap: the least intersection over the smaller box of one person's boxes.
  double min_overlap = 0.5;
  /// kKeypointRays: the largest angle between the hips' rays of one person's detections, as a
  /// share of the smaller of their radii.
  double max_center_share = 0.5;
  /// kKeypointRays: the largest ratio of the larger radius to the smaller.
  double max_radius_ratio = 1.5;
};

/// A detection as merging sees it: its box, its score (higher is surer) and, where the
/// detector gives the keypoints, its region of interest (roi_from_keypoints()).
struct MergeCandidate {
  Box box;
  double score = 0;
  std::optional<RayRoi> roi;
};

/// The intersection of two boxes over the area of the smaller one, in [0, 1] (0 when either is
/// empty or not finite).
inline double box_ios(const Box& a, const Box& b) {
  for (const Box* x : {&a, &b}) {
    if (!std::isfinite(x->x) || !std::isfinite(x->y) || !std::isfinite(x->width) ||
        !std::isfinite(x->height)) {
      return 0;
    }
  }
  const double w = std::min(a.x + a.width, b.x + b.width) - std::max(a.x, b.x);
  const double h = std::min(a.y + a.height, b.y + b.height) - std::max(a.y, b.y);
  const double smaller = std::min(a.width * a.height, b.width * b.height);
  if (!(w > 0) || !(h > 0) || !(smaller > 0)) return 0;
  return std::min(1.0, w * h / smaller);
}

/// Whether `a` and `b` are detections of one person under `options` (the file's comment).
inline bool same_person(const MergeCandidate& a, const MergeCandidate& b,
                        const MergeOptions& options = {}) {
  if (options.rule == MergeRule::kKeypointRays && a.roi && b.roi) {
    const double small = std::min(a.roi->radius, b.roi->radius);
    const double large = std::max(a.roi->radius, b.roi->radius);
    return large <= options.max_radius_ratio * small &&
           angle_between(a.roi->center, b.roi->center) <= options.max_center_share * small;
  }
  return box_ios(a.box, b.box) > options.min_overlap;
}

/// \brief Greedy merging: the candidates by falling score (the order of equals kept), each
/// kept unless it is the same person as one kept before it. Returns the kept candidates'
/// indices, by falling score.
/// \throws std::invalid_argument for options out of range (min_overlap outside [0, 1),
/// max_center_share not positive, max_radius_ratio below 1, any of them not finite).
inline std::vector<std::size_t> merge_people(const std::vector<MergeCandidate>& candidates,
                                             const MergeOptions& options = {}) {
  if (!(options.min_overlap >= 0 && options.min_overlap < 1) || !(options.max_center_share > 0) ||
      !std::isfinite(options.max_center_share) || !(options.max_radius_ratio >= 1) ||
      !std::isfinite(options.max_radius_ratio)) {
    throw std::invalid_argument("fishproj::merge_people: options out of range");
  }
  std::vector<std::size_t> order(candidates.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) {
    return candidates[i].score > candidates[j].score;
  });
  std::vector<std::size_t> kept;
  for (const std::size_t i : order) {
    const bool duplicate = std::any_of(kept.begin(), kept.end(), [&](std::size_t k) {
      return same_person(candidates[k], candidates[i], options);
    });
    if (!duplicate) kept.push_back(i);
  }
  return kept;
}

}  // namespace fishproj
