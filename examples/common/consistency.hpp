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
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <fishproj/pose/metrics.hpp>
#include <fishproj/pose/pipeline.hpp>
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

}  // namespace fishproj::examples::consistency
