// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The per-person pipeline of the paper, over any crop network: choose the projection, build the
/// crop camera (from the person's box, or aligned to a detector's keypoints), warp, run the
/// network, unproject its 2D joints through the crop camera, solve the absolute pose and rotate
/// it into the input camera's frame; and the people of one image, each on its own, the failure
/// of one and a pose the network does not see a person in listed instead of ending the others.
///
/// A crop network is any type with
/// \code
///   fishproj::CropOptions crop_options() const;  // crop size and margin the network expects
///   fishproj::CropPrediction predict(const fishproj::ImageView<const std::uint8_t>& crop_rgb);
/// \endcode
/// `predict` gets an 8-bit RGB crop of crop_options()'s size (interleaved, 3 channels) and returns
/// per joint its 2D crop pixel, its metric 3D offset from a root (crop camera axes: x right,
/// y down, z forward; mm) and a confidence, and the network's presence score. It may throw
/// std::runtime_error (e.g. for an output layout it does not understand). The runtime adapters
/// (OpenCV DNN and others) live outside the library.
#pragma once

#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "fishproj/pose/absolute_pose.hpp"
#include "fishproj/pose/extent.hpp"
#include "fishproj/pose/hybrid.hpp"
#include "fishproj/warp/crop_camera.hpp"
#include "fishproj/warp/fused_warp.hpp"
#include "fishproj/warp/image_view.hpp"
#include "fishproj/warp/roi.hpp"

namespace fishproj {

/// What a crop network predicts for one crop of N joints.
struct CropPrediction {
  Eigen::Matrix2Xd uv_crop;       ///< crop pixels, pixel centres at integers
  Eigen::Matrix3Xd offsets_mm;    ///< metric 3D relative to a root, crop camera axes, mm
  Eigen::RowVectorXd confidence;  ///< per joint, in [0, 1]
  double presence = 0;            ///< the network's score that a person is in the crop, [0, 1]
};

/// Options of estimate_person().
struct PersonOptions {
  HybridRule rule;                       ///< the projection choice when `projection` is unset
  std::optional<Projection> projection;  ///< a fixed projection instead of the hybrid rule
  /// Defaults to AntiAlias::kPyramid: the crop samples the pyramid level of its zoom, built of
  /// the part of the image it covers. On BlazePose's crops of the sample (a 2.9x zoom-out) it
  /// was as accurate as 3x3 supersampling (consistency experiment, mean MPJPE over 4 angles and
  /// 5 projections: 30.7 against 31.1 mm; none: 30.0) at a seventh of the time (0.59 against
  /// 4.3 ms at -O3 -march=native; none: 0.09 ms), and unlike none it does not alias where the
  /// image has detail finer than the crop's pixels.
  WarpOptions warp;
  PoseOptions pose;  ///< the solver's (ray formulation by default)

  PersonOptions() { warp.anti_alias = AntiAlias::kPyramid; }
};

/// Wall-clock time of each stage of estimate_person(), in milliseconds.
struct StageTimes {
  double crop_camera_ms = 0, warp_ms = 0, network_ms = 0, solve_ms = 0;
};

/// A person to estimate: a box in the input image (its MBBA chooses the projection) and, where
/// a detector gave the person's keypoints, the region the crop is aligned to (roi.hpp);
/// without it the crop is the box's (make_crop_camera() of the box, the paper's rule).
struct PersonRegion {
  Box box;
  std::optional<RayRoi> roi;
};

/// One person's result.
struct PersonEstimate {
  Box box;
  std::optional<RayRoi> roi;  ///< the region the crop was aligned to, where one was given
  Projection projection = Projection::kPinhole;
  double mbba_rad = 0;           ///< mbba() of the box in the input camera
  CropCamera<double> crop;       ///< the crop camera the network saw
  Image<std::uint8_t> crop_rgb;  ///< the crop it saw
  CropPrediction prediction;     ///< its raw output
  PoseResult<double> pose;       ///< pose.joints: absolute joints, input camera frame, mm
  Eigen::Matrix2Xd uv_input;     ///< the network's 2D joints carried into input-image pixels
  Eigen::Array<bool, 1, Eigen::Dynamic> uv_valid;  ///< where that mapping exists
  StageTimes times;

  /// The root (the offsets' reference point) in the input camera frame, mm.
  Eigen::Vector3d root_mm() const { return pose.translation_cam; }
};

/// \brief Runs the pipeline for one person of `image` (8-bit RGB, seen by `input`).
///
/// The projection is options.projection or, unset, options.rule applied to the box's MBBA.
/// The crop camera is make_crop_camera() of region.roi where it is set, else of the box, with
/// the network's crop_options(); the crop is warp_crop() of the image; the network's 2D joints
/// and 3D offsets go to solve_absolute_pose() (every joint weighted 1; joints outside the crop
/// are down-weighted by the solver's in-crop rule), whose joints are in the input camera frame.
/// \throws std::invalid_argument for a box or region that make_crop_camera() or mbba() refuses
/// (not finite, outside the image, outside the lens's domain), std::runtime_error when the
/// network's output is malformed (sizes that differ, no joints, values that are not finite)
/// or the solve fails (with its reason), and whatever the network throws.
template <class Network, class InputCamera>
PersonEstimate estimate_person(Network& network, const InputCamera& input,
                               const ImageView<const std::uint8_t>& image,
                               const PersonRegion& region, const PersonOptions& options = {});

/// estimate_person() of the box alone.
template <class Network, class InputCamera>
PersonEstimate estimate_person(Network& network, const InputCamera& input,
                               const ImageView<const std::uint8_t>& image, const Box& box,
                               const PersonOptions& options = {}) {
  return estimate_person(network, input, image, PersonRegion{box, std::nullopt}, options);
}

/// Thrown by a network whose outputs cannot be read at all (their number or sizes are not what
/// its adapter expects): a wrong model, not one person's failure, so estimate_people() lets it
/// through instead of skipping every person with the same reason.
struct NetworkLayoutError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Options of estimate_people().
struct PeopleOptions {
  PersonOptions person;
  /// The least presence score of a pose that is kept (MediaPipe's min_pose_presence_confidence
  /// is 0.5), in [0, 1]; poses below it are skipped.
  double min_presence = 0.5;
};

/// A person estimate_people() left out, and why.
struct SkippedPerson {
  std::size_t index = 0;  ///< in the regions given
  Box box;
  std::string reason;
  /// The region itself was refused (std::invalid_argument: outside the image or the lens's
  /// domain, not finite), not a failure of the network or the solve.
  bool bad_region = false;
};

/// The people of one image.
struct PeopleEstimate {
  std::vector<PersonEstimate> people;  ///< in the order of the regions given
  std::vector<std::size_t> indices;    ///< each person's index in the regions given
  std::vector<SkippedPerson> skipped;  ///< the others, in that order too
};

/// \brief estimate_person() for each region, each on its own: a person whose region is refused,
/// whose network run or solve throws (whatever it throws), or whose pose has a presence below
/// options.min_presence goes into `skipped` with the reason, and the others go on.
/// \throws std::invalid_argument for an image that is not 8-bit RGB, or min_presence outside
/// [0, 1], and the network's NetworkLayoutError (not per person: nobody could be estimated).
template <class Network, class InputCamera>
PeopleEstimate estimate_people(Network& network, const InputCamera& input,
                               const ImageView<const std::uint8_t>& image,
                               const std::vector<PersonRegion>& regions,
                               const PeopleOptions& options = {});

// ---------------------------------------------------------------------------------------------

namespace detail {
inline double elapsed_ms(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - since)
      .count();
}
}  // namespace detail

template <class Network, class InputCamera>
PersonEstimate estimate_person(Network& network, const InputCamera& input,
                               const ImageView<const std::uint8_t>& image,
                               const PersonRegion& region, const PersonOptions& options) {
  using Clock = std::chrono::steady_clock;
  check_image(image, "estimate_person image");
  if (image.channels != 3) throw std::invalid_argument("estimate_person: the image must be RGB");
  const Box& box = region.box;
  PersonEstimate out;
  out.box = box;
  out.roi = region.roi;
  auto start = Clock::now();
  const Eigen::Vector2i image_size(image.width, image.height);
  if (!std::isfinite(box.x) || !std::isfinite(box.y) || !std::isfinite(box.width) ||
      !std::isfinite(box.height) || !(box.width > 0) || !(box.height > 0)) {
    throw std::invalid_argument("the box must be finite with positive width and height");
  }
  // The box's centre must lie on the image: a box mostly outside it shows no person.
  const Eigen::Vector2d c = box.center();
  if (!(c.x() >= -0.5 && c.y() >= -0.5 && c.x() <= image.width - 0.5 &&
        c.y() <= image.height - 0.5)) {
    throw std::invalid_argument("the box's centre lies outside the image");
  }
  out.mbba_rad = double(mbba(input, box));
  out.projection = options.projection ? *options.projection : options.rule.choose(out.mbba_rad);
  out.crop = region.roi
                 ? make_crop_camera(input, *region.roi, out.projection, network.crop_options())
                 : make_crop_camera(input, image_size, box, out.projection, network.crop_options());
  out.times.crop_camera_ms = detail::elapsed_ms(start);

  start = Clock::now();
  out.crop_rgb = warp_crop(image, out.crop, input, options.warp);
  out.times.warp_ms = detail::elapsed_ms(start);

  start = Clock::now();
  out.prediction = network.predict(std::as_const(out.crop_rgb).view());
  out.times.network_ms = detail::elapsed_ms(start);
  const CropPrediction& p = out.prediction;
  const Eigen::Index n = p.uv_crop.cols();
  if (n < 1 || p.offsets_mm.cols() != n || p.confidence.cols() != n) {
    throw std::runtime_error("the network returned " + std::to_string(p.uv_crop.cols()) +
                             " 2D joints, " + std::to_string(p.offsets_mm.cols()) +
                             " 3D joints and " + std::to_string(p.confidence.cols()) +
                             " confidences; they must be the same number, at least 1");
  }
  if (!p.uv_crop.allFinite() || !p.offsets_mm.allFinite() || !p.confidence.allFinite() ||
      !std::isfinite(p.presence)) {
    throw std::runtime_error("the network's output is not finite");
  }

  start = Clock::now();
  out.pose = solve_absolute_pose(out.crop, p.uv_crop, p.offsets_mm, options.pose);
  if (!out.pose.ok()) {
    throw std::runtime_error("the pose solve failed: " + std::string(to_string(out.pose.status)));
  }
  out.uv_input.resize(2, n);
  out.uv_valid.resize(1, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    Eigen::Vector2d uv;
    out.uv_valid[j] = crop_to_input(out.crop, input, Eigen::Vector2d(p.uv_crop.col(j)), uv);
    out.uv_input.col(j) = out.uv_valid[j] ? uv : Eigen::Vector2d::Constant(std::nan(""));
  }
  out.times.solve_ms = detail::elapsed_ms(start);
  return out;
}

template <class Network, class InputCamera>
PeopleEstimate estimate_people(Network& network, const InputCamera& input,
                               const ImageView<const std::uint8_t>& image,
                               const std::vector<PersonRegion>& regions,
                               const PeopleOptions& options) {
  check_image(image, "estimate_people image");
  if (image.channels != 3) throw std::invalid_argument("estimate_people: the image must be RGB");
  if (!(options.min_presence >= 0 && options.min_presence <= 1)) {
    throw std::invalid_argument("estimate_people: min_presence must be in [0, 1]");
  }
  PeopleEstimate out;
  for (std::size_t i = 0; i < regions.size(); ++i) {
    const auto skip = [&](const std::string& reason, bool bad_region) {
      out.skipped.push_back(SkippedPerson{i, regions[i].box, reason, bad_region});
    };
    try {
      PersonEstimate e = estimate_person(network, input, image, regions[i], options.person);
      if (!(e.prediction.presence >= options.min_presence)) {
        char reason[96];
        std::snprintf(reason, sizeof reason, "presence %.2f is below the minimum %.2f",
                      e.prediction.presence, options.min_presence);
        skip(reason, false);
        continue;
      }
      out.people.push_back(std::move(e));
      out.indices.push_back(i);
    } catch (const NetworkLayoutError&) {
      throw;
    } catch (const std::invalid_argument& e) {
      skip(e.what(), true);
    } catch (const std::exception& e) {
      skip(e.what(), false);
    } catch (...) {
      skip("the network or the solve failed with an exception that is no std::exception", false);
    }
  }
  return out;
}

}  // namespace fishproj
