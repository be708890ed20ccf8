// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The sample fisheye image of fishproj_pose and its consistency experiment: a real photograph
/// (opencv-doc's basketball1.png, 640x480 grey) taken as a pinhole camera and rotated about the
/// camera centre into the mv_2p4mp_195 double-sphere lens. A rotation about the centre needs no
/// depth, so the fisheye image is exactly what that lens would see of the photographed rays.
///
/// The photo's field of view is not known; it is taken as 60 degrees horizontally (fx = fy =
/// 320 / tan 30 deg = 554.3 px, principal point at the centre), a standard lens: the full-view
/// person is then 40 degrees tall, about 2.4 m away for 1.75 m, which fits the room it stands in.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "fishproj/camera/double_sphere.hpp"
#include "fishproj/camera/pinhole.hpp"
#include "fishproj/geometry/look_at.hpp"
#include "fishproj/warp/crop_camera.hpp"
#include "fishproj/warp/fused_warp.hpp"
#include "lenses.hpp"

namespace fishproj::examples::sample {

/// Where Debian's opencv-doc installs the photo.
inline const char* kPhotoPath = "/usr/share/doc/opencv-doc/examples/data/basketball1.png";
inline constexpr int kPhotoWidth = 640, kPhotoHeight = 480;
inline constexpr double kPhotoHfovDeg = 60.0;
inline constexpr const char* kLensName = "mv_2p4mp_195";

/// The photo as a pinhole camera (pixel centres at integers).
inline Pinhole<double> photo_camera() {
  const double f = (kPhotoWidth / 2.0) / std::tan(kPhotoHfovDeg / 2.0 * double(EIGEN_PI) / 180.0);
  return Pinhole<double>(Eigen::Vector4d(f, f, (kPhotoWidth - 1) / 2.0, (kPhotoHeight - 1) / 2.0));
}

/// The people's boxes in the photo, read off the photo by eye: the full-view person on the left
/// (head to shoes, elbow to the ball) and the close-up on the right (cut by the image border).
inline Box full_view_box() { return Box{28, 74, 144, 405.5}; }
inline Box close_up_box() { return Box{430, 18, 209.5, 461.5}; }

/// The fisheye lens of the sample.
inline DoubleSphere<double> fisheye_camera() { return lens(kLensName).camera(); }
inline Eigen::Vector2i fisheye_size() { return {lens(kLensName).width, lens(kLensName).height}; }

/// R_fish_photo that turns the ray `photo_ray` (photo frame) onto `fish_dir` (fisheye frame)
/// without roll: both frames keep the image-up direction (0, -1, 0) upright along the ray.
inline Eigen::Matrix3d rotation_onto(const Eigen::Vector3d& photo_ray,
                                     const Eigen::Vector3d& fish_dir) {
  return look_at(fish_dir).transpose() * look_at(photo_ray);
}

/// The direction `off_axis_deg` off the fisheye's axis towards the left image border. (Towards
/// the image corner the upright full-view person, 40 degrees tall, fits on the sensor only up to
/// 48.5 degrees off the axis, as the corner leaves little room above and below it; towards the
/// side up to 70, widest_angle_deg().)
inline Eigen::Vector3d towards_side(double off_axis_deg) {
  const double a = off_axis_deg * double(EIGEN_PI) / 180.0;
  return {-std::sin(a), 0.0, std::cos(a)};
}

/// The ray of a photo pixel.
inline Eigen::Vector3d photo_ray(const Eigen::Vector2d& uv) {
  Eigen::Vector3d ray;
  photo_camera().unproject(uv, ray);
  return ray;
}

/// The sample's rotation: the photo's axis turned 45 degrees to the left of the fisheye's, so
/// that the full-view person sits about 66 degrees off the axis and the close-up about 28.
inline Eigen::Matrix3d sample_rotation() {
  const double a = -45.0 * double(EIGEN_PI) / 180.0;
  return rotation_onto(Eigen::Vector3d::UnitZ(), Eigen::Vector3d(std::sin(a), 0.0, std::cos(a)));
}

/// The fisheye image of the photo under R_fish_photo: each fisheye pixel samples the photo at
/// its ray rotated back (bilinear; black outside the photo), by the library's warp with the
/// whole lens as the "crop" camera.
inline Image<std::uint8_t> render_fisheye(const ImageView<const std::uint8_t>& photo,
                                          const Eigen::Matrix3d& R_fish_photo) {
  CropCamera<double> fish;
  fish.camera = fisheye_camera();
  fish.R_crop_cam = R_fish_photo;
  fish.width = fisheye_size().x();
  fish.height = fisheye_size().y();
  fish.projection = Projection::kDoubleSphere;
  WarpOptions options;
  options.anti_alias = AntiAlias::kSupersample;
  return warp_crop(photo, fish, photo_camera(), options);
}

/// The box of a photo box in the fisheye image: the bounding rectangle of 64 points along each
/// side of the photo box, carried through the rotation. \throws std::invalid_argument when a
/// point leaves the lens's domain or the sensor (`require_on_sensor`).
inline Box fisheye_box(const Box& photo_box, const Eigen::Matrix3d& R_fish_photo,
                       bool require_on_sensor = true) {
  const DoubleSphere<double> fish = fisheye_camera();
  const Eigen::Vector2i size = fisheye_size();
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
  const auto corners = photo_box.corners();
  for (int s = 0; s < 4; ++s) {
    for (int i = 0; i < 64; ++i) {
      const double t = i / 64.0;
      const Eigen::Vector2d p = (1 - t) * corners[s] + t * corners[(s + 1) % 4];
      Eigen::Vector2d q;
      if (!fish.project(R_fish_photo * photo_ray(p), q)) {
        throw std::invalid_argument("the box leaves the lens's domain");
      }
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
  }
  if (require_on_sensor &&
      (lo.x() < -0.5 || lo.y() < -0.5 || hi.x() > size.x() - 0.5 || hi.y() > size.y() - 0.5)) {
    throw std::invalid_argument("the box does not fit on the sensor");
  }
  return Box{lo.x(), lo.y(), hi.x() - lo.x(), hi.y() - lo.y()};
}

/// The box clipped to the sensor ([-0.5, size - 0.5], pixel centres at integers).
inline Box clip_to_sensor(const Box& b) {
  const Eigen::Vector2i size = fisheye_size();
  const double x0 = std::max(b.x, -0.5), y0 = std::max(b.y, -0.5);
  const double x1 = std::min(b.x + b.width, size.x() - 0.5);
  const double y1 = std::min(b.y + b.height, size.y() - 0.5);
  return Box{x0, y0, x1 - x0, y1 - y0};
}

/// The largest angle (0.5-degree steps) off the fisheye's axis towards the side at which the
/// whole full-view person's box still fits on the sensor, with its centre ray there.
inline double widest_angle_deg() {
  const Eigen::Vector3d ray = photo_ray(full_view_box().center());
  double best = 0;
  for (double a = 0; a < 100; a += 0.5) {
    try {
      fisheye_box(full_view_box(), rotation_onto(ray, towards_side(a)));
      best = a;
    } catch (const std::invalid_argument&) {
      if (a > 10) break;
    }
  }
  return best;
}

}  // namespace fishproj::examples::sample
