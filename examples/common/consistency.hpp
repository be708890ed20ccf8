// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The consistency experiment: the network on the original photo (pinhole camera, a PH crop) is
/// the reference; the photo is rotated into the double-sphere lens with the full-view person's
/// box centre at a given angle off the axis (towards the image's side, sample::towards_side()),
/// upright, every projection and the
/// hybrid are run there, each result is rotated back into the photo's frame and compared with
/// the reference: MPJPE (both poses centred on the mean of the 33 landmarks) and A-MPJPE in mm,
/// and the mean 2D distance in photo pixels between the result's absolute joints projected into
/// the photo and the reference network's 2D joints.
///
/// The rolled experiment (run_rolled()): the person is rolled in the image too, by 0, 90, 180
/// and 270 deg about its own centre ray, in the mv_5p1mp_185 lens (its sensor holds the person
/// lying across at 60 deg off the axis), and three crops are compared per projection: the
/// paper's box crop with the image's up (what a camera of unknown orientation gets), the box
/// crop with the world's up (--up), and the crop aligned to the keypoints of BlazePose's
/// detector (run on the photo and carried through the rotation, so that every configuration
/// gets the same detection). Each error is the mean over jitters() of the box and keypoints,
/// beside the network's own scatter under the same jitters.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <fishproj/geometry/look_at.hpp>
#include <fishproj/pose/metrics.hpp>
#include <fishproj/pose/pipeline.hpp>
#include <fishproj/warp/roi.hpp>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "sample.hpp"

namespace fishproj::examples::consistency {

struct Row {
  double angle_deg = 0;           ///< the box centre's angle off the fisheye's axis
  std::string method;             ///< "PH" ... "EC", or "H" (the hybrid) with its choice
  double mbba_deg = 0;            ///< the box's MBBA in the fisheye
  double mpjpe = 0, a_mpjpe = 0;  ///< mm, against the reference
  double error_2d = 0;            ///< photo pixels, against the reference's 2D joints
  bool in_box = false;            ///< every reprojected joint lies in the person's photo box
  double outside_px = 0;          ///< how far the farthest reprojected joint lies outside it
  bool cut = false;               ///< part of the person lies off the sensor (the box is clipped)
  PersonEstimate estimate;        ///< the run (its crop, for the pictures)
};

/// The reference: the network on the photo itself, PH crop of the full-view box (supersampled).
template <class Network>
PersonEstimate reference(Network& net, const ImageView<const std::uint8_t>& photo) {
  PersonOptions o;
  o.projection = Projection::kPinhole;
  o.warp.anti_alias = AntiAlias::kSupersample;  // the most careful resampling, whatever is tried
  return estimate_person(net, sample::photo_camera(), photo, sample::full_view_box(), o);
}

/// The 2D joints of absolute joints (photo frame) in the photo; NaN where none.
inline Eigen::Matrix2Xd photo_pixels(const Eigen::Matrix3Xd& joints_photo) {
  Eigen::Matrix2Xd uv(2, joints_photo.cols());
  const Pinhole<double> cam = sample::photo_camera();
  for (Eigen::Index j = 0; j < joints_photo.cols(); ++j) {
    Eigen::Vector2d q;
    uv.col(j) = cam.project(Eigen::Vector3d(joints_photo.col(j)), q)
                    ? q
                    : Eigen::Vector2d::Constant(std::nan(""));
  }
  return uv;
}

/// Whether every point lies in the box (pixel edges: [x, x + w] x [y, y + h]).
inline bool inside(const Eigen::Matrix2Xd& uv, const Box& b) {
  return uv.allFinite() && (uv.row(0).array() >= b.x).all() &&
         (uv.row(0).array() <= b.x + b.width).all() && (uv.row(1).array() >= b.y).all() &&
         (uv.row(1).array() <= b.y + b.height).all();
}

/// How far the farthest point lies outside the box (photo pixels, 0 when all are inside;
/// infinite where a point is not finite).
inline double outside_by(const Eigen::Matrix2Xd& uv, const Box& b) {
  if (!uv.allFinite()) return std::numeric_limits<double>::infinity();
  double worst = 0;
  for (Eigen::Index j = 0; j < uv.cols(); ++j) {
    const double dx = std::max({b.x - uv(0, j), uv(0, j) - (b.x + b.width), 0.0});
    const double dy = std::max({b.y - uv(1, j), uv(1, j) - (b.y + b.height), 0.0});
    worst = std::max(worst, std::hypot(dx, dy));
  }
  return worst;
}

/// The rows of one angle: PH, EF, DS, CC, EC and the hybrid (options.rule).
template <class Network>
std::vector<Row> run_angle(Network& net, const ImageView<const std::uint8_t>& photo,
                           const PersonEstimate& ref, double angle_deg,
                           const PersonOptions& options = {}) {
  const Eigen::Matrix3d R_fish_photo = sample::rotation_onto(
      sample::photo_ray(sample::full_view_box().center()), sample::towards_side(angle_deg));
  const Image<std::uint8_t> fish = sample::render_fisheye(photo, R_fish_photo);
  const Box whole = sample::fisheye_box(sample::full_view_box(), R_fish_photo, false);
  const Box box = sample::clip_to_sensor(whole);
  const bool cut = box.width < whole.width || box.height < whole.height;
  const DoubleSphere<double> lens = sample::fisheye_camera();
  MetricOptions metric;
  metric.centering = Centering::kMean;
  std::vector<Row> rows;
  std::vector<std::optional<Projection>> methods(kProjections.begin(), kProjections.end());
  methods.push_back(std::nullopt);
  for (const auto& m : methods) {
    PersonOptions o = options;
    o.projection = m;
    Row row;
    row.angle_deg = angle_deg;
    row.cut = cut;
    row.estimate = estimate_person(net, lens, fish.view(), box, o);
    row.method = m ? std::string(short_name(*m))
                   : "H (" + std::string(short_name(row.estimate.projection)) + ")";
    row.mbba_deg = row.estimate.mbba_rad * 180.0 / double(EIGEN_PI);
    const Eigen::Matrix3Xd back = R_fish_photo.transpose() * row.estimate.pose.joints;
    const MetricSummary s = sample_metrics(back, ref.pose.joints, metric);
    row.mpjpe = s.mpjpe;
    row.a_mpjpe = s.a_mpjpe;
    const Eigen::Matrix2Xd uv = photo_pixels(back);
    row.error_2d = (uv - ref.uv_input).colwise().norm().mean();
    row.in_box = inside(uv, sample::full_view_box());
    row.outside_px = outside_by(uv, sample::full_view_box());
    rows.push_back(std::move(row));
  }
  return rows;
}

// --- the rolled experiment ------------------------------------------------------------------

/// A jitter of the person's box and keypoints in the photo: a shift in pixels and a scale
/// about the box's centre (the keypoints: about the hips).
struct Jitter {
  double dx = 0, dy = 0, scale = 1;
};

/// The jitters of the experiment: none, 10 px right, 10 px down, 5 % larger, 5 % smaller.
inline std::vector<Jitter> jitters() {
  return {{0, 0, 1}, {10, 0, 1}, {0, 10, 1}, {0, 0, 1.05}, {0, 0, 0.95}};
}

inline Box jittered(const Box& b, const Jitter& j) {
  const Eigen::Vector2d c = b.center() + Eigen::Vector2d(j.dx, j.dy);
  return Box{c.x() - j.scale * b.width / 2, c.y() - j.scale * b.height / 2, j.scale * b.width,
             j.scale * b.height};
}

/// The hips' midpoint and the body's circle point of the detector, jittered.
inline std::array<Eigen::Vector2d, 2> jittered(const std::array<Eigen::Vector2d, 2>& k,
                                               const Jitter& j) {
  const Eigen::Vector2d hip = k[0] + Eigen::Vector2d(j.dx, j.dy);
  return {hip, hip + j.scale * (k[1] - k[0])};
}

/// MPJPE (mean-centred, mm) between two poses in one frame.
inline double mpjpe(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b) {
  MetricOptions metric;
  metric.centering = Centering::kMean;
  return sample_metrics(a, b, metric).mpjpe;
}

/// The network's own scatter on the photo: the mean MPJPE between the reference and the PH
/// crops of the jittered boxes (the jitters other than none).
template <class Network>
double photo_scatter(Network& net, const ImageView<const std::uint8_t>& photo,
                     const PersonEstimate& ref) {
  PersonOptions o;
  o.projection = Projection::kPinhole;
  o.warp.anti_alias = AntiAlias::kSupersample;
  double sum = 0;
  int n = 0;
  for (const Jitter& j : jitters()) {
    if (j.dx == 0 && j.dy == 0 && j.scale == 1) continue;
    const PersonEstimate e = estimate_person(net, sample::photo_camera(), photo,
                                             jittered(sample::full_view_box(), j), o);
    sum += mpjpe(e.pose.joints, ref.pose.joints);
    ++n;
  }
  return sum / n;
}

/// The crops of the rolled experiment.
enum class RolledCrop { kBoxImageUp, kBoxWorldUp, kAligned };

inline const char* to_string(RolledCrop c) {
  switch (c) {
    case RolledCrop::kBoxImageUp:
      return "box, image up";
    case RolledCrop::kBoxWorldUp:
      return "box, world up";
    case RolledCrop::kAligned:
      return "aligned";
  }
  return "?";
}

struct RolledRow {
  double angle_deg = 0, roll_deg = 0;
  Projection projection = Projection::kPinhole;
  RolledCrop crop = RolledCrop::kBoxImageUp;
  double mpjpe = 0;    ///< mean over jitters() against the reference, mm
  double scatter = 0;  ///< mean MPJPE of the jittered runs against the unjittered one, mm
  bool cut = false;    ///< part of the person lies off the sensor
};

/// R_fish_photo of the rolled experiment: the photo's full-view person's box centre at
/// `angle_deg` off the axis towards the image's left side, rolled by `roll_deg` about that ray
/// (clockwise in the image).
inline Eigen::Matrix3d rolled_rotation(double angle_deg, double roll_deg) {
  const double r = roll_deg * double(EIGEN_PI) / 180;
  const Eigen::Matrix3d roll = level_rotation(Eigen::Vector3d(std::sin(r), -std::cos(r), 0));
  const Eigen::Vector3d dir = sample::towards_side(angle_deg);
  return (roll * look_at(dir)).transpose() *
         look_at(sample::photo_ray(sample::full_view_box().center()));
}

/// The rows of one angle and roll: every projection and crop of RolledCrop, each the mean over
/// jitters(); `keypoints`: the detector's hips and circle point in the photo.
template <class Network>
std::vector<RolledRow> run_rolled(Network& net, const ImageView<const std::uint8_t>& photo,
                                  const PersonEstimate& ref,
                                  const std::array<Eigen::Vector2d, 2>& keypoints, double angle_deg,
                                  double roll_deg, const PersonOptions& options = {}) {
  const sample::Lens lens = sample::ceiling_lens();
  const Eigen::Matrix3d R = rolled_rotation(angle_deg, roll_deg);
  const Image<std::uint8_t> fish = sample::render_into(photo, lens, R);
  const Eigen::Vector3d world_up = R * Eigen::Vector3d(0, -1, 0);
  std::vector<RolledRow> rows;
  for (const Projection p : kProjections) {
    for (const RolledCrop crop :
         {RolledCrop::kBoxImageUp, RolledCrop::kBoxWorldUp, RolledCrop::kAligned}) {
      RolledRow row;
      row.angle_deg = angle_deg;
      row.roll_deg = roll_deg;
      row.projection = p;
      row.crop = crop;
      std::vector<Eigen::Matrix3Xd> poses;
      for (const Jitter& j : jitters()) {
        const Box whole =
            sample::fisheye_box_in(lens, jittered(sample::full_view_box(), j), R, false);
        const double x0 = std::max(whole.x, -0.5), y0 = std::max(whole.y, -0.5);
        const double x1 = std::min(whole.x + whole.width, lens.size.x() - 0.5);
        const double y1 = std::min(whole.y + whole.height, lens.size.y() - 0.5);
        const Box box{x0, y0, x1 - x0, y1 - y0};
        row.cut = row.cut || box.width < whole.width || box.height < whole.height;
        PersonRegion region{box, std::nullopt};
        if (crop == RolledCrop::kAligned) {
          const auto k = jittered(keypoints, j);
          region.roi = roi_from_rays(R * sample::photo_ray(k[0]), R * sample::photo_ray(k[1]));
        }
        PersonOptions o = options;
        o.projection = p;
        // The network's crop options with the world's up for the box crop that knows it.
        struct WithUp {
          Network& net;
          std::optional<Eigen::Vector3d> up;
          CropOptions crop_options() const {
            CropOptions c = net.crop_options();
            if (up) c.up = *up;
            return c;
          }
          CropPrediction predict(const ImageView<const std::uint8_t>& c) { return net.predict(c); }
        } with_up{net, crop == RolledCrop::kBoxWorldUp ? std::optional<Eigen::Vector3d>(world_up)
                                                       : std::nullopt};
        const PersonEstimate e = estimate_person(with_up, lens.camera, fish.view(), region, o);
        poses.push_back(R.transpose() * e.pose.joints);
      }
      for (std::size_t i = 0; i < poses.size(); ++i) {
        row.mpjpe += mpjpe(poses[i], ref.pose.joints) / double(poses.size());
        if (i > 0) row.scatter += mpjpe(poses[i], poses[0]) / double(poses.size() - 1);
      }
      rows.push_back(row);
    }
  }
  return rows;
}

}  // namespace fishproj::examples::consistency
