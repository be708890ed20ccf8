// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The sample fisheye images of fishproj_pose and its consistency experiment: real photographs
/// (opencv-doc's basketball1.png and basketball2.png, 640x480 grey) taken as pinhole cameras and
/// rotated about the camera centre into double-sphere lenses. A rotation about the centre needs
/// no depth, so a fisheye image is exactly what that lens would see of the photographed rays.
///  - The level sample: basketball1.png in the mv_2p4mp_195 lens, its axis 45 deg to the left
///    of the lens's.
///  - The ceiling sample: basketball2.png in the mv_5p1mp_185 lens looking straight down, the
///    photo's axis turned 45 deg below the horizon (50 deg off the lens's axis), its up kept
///    up: its people appear where a ceiling camera sees people standing 30-70 deg off its
///    axis, heads pointing away from the image centre, rolled by their direction around it (not
///    foreshortened as people seen from above would be: the photo was taken level).
///
/// The photo's field of view is not known; it is taken as 60 degrees horizontally (fx = fy =
/// 320 / tan 30 deg = 554.3 px, principal point at the centre), a standard lens: the full-view
/// person is then 40 degrees tall, about 2.4 m away for 1.75 m, which fits the room it stands in.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "fishproj/camera/double_sphere.hpp"
#include "fishproj/camera/pinhole.hpp"
#include "fishproj/geometry/look_at.hpp"
#include "fishproj/warp/crop_camera.hpp"
#include "fishproj/warp/fused_warp.hpp"
#include "lenses.hpp"

namespace fishproj::examples::sample {

/// Where Debian's opencv-doc installs the photos.
inline const char* kPhotoPath = "/usr/share/doc/opencv-doc/examples/data/basketball1.png";
inline const char* kCeilingPhotoPath = "/usr/share/doc/opencv-doc/examples/data/basketball2.png";
inline constexpr int kPhotoWidth = 640, kPhotoHeight = 480;
inline constexpr double kPhotoHfovDeg = 60.0;
inline constexpr const char* kLensName = "mv_2p4mp_195";
inline constexpr const char* kCeilingLensName = "mv_5p1mp_185";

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
/// without roll: the photo's image-up direction (0, -1, 0) becomes the fisheye frame's `up`
/// (by default its image up) along the ray.
inline Eigen::Matrix3d rotation_onto(const Eigen::Vector3d& photo_ray,
                                     const Eigen::Vector3d& fish_dir,
                                     const Eigen::Vector3d& up = Eigen::Vector3d(0, -1, 0)) {
  return look_at(fish_dir, up).transpose() * look_at(photo_ray);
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
                                          const Eigen::Matrix3d& R_fish_photo);

/// The box of a photo box in the fisheye image: the bounding rectangle of 64 points along each
/// side of the photo box, carried through the rotation. \throws std::invalid_argument when a
/// point leaves the lens's domain or the sensor (`require_on_sensor`).
inline Box fisheye_box(const Box& photo_box, const Eigen::Matrix3d& R_fish_photo,
                       bool require_on_sensor = true);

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

// --- scenes in any lens ----------------------------------------------------------------------

/// A fisheye lens of the embedded ones with its image size.
struct Lens {
  DoubleSphere<double> camera;
  Eigen::Vector2i size;
};
inline Lens lens_named(const char* name) {
  return {lens(name).camera(), Eigen::Vector2i(lens(name).width, lens(name).height)};
}

/// The lens on a sensor scaled by `s` (the focal lengths by s, the principal point with the
/// pixel centres: (c + 0.5) s - 0.5), e.g. for cheaper tests.
inline Lens scaled(const Lens& l, double s) {
  Eigen::Matrix<double, 6, 1> p = l.camera.params();
  p.head<2>() *= s;
  p.segment<2>(2) = ((p.segment<2>(2).array() + 0.5) * s - 0.5).matrix();
  return {DoubleSphere<double>(p),
          Eigen::Vector2i(int(std::lround(l.size.x() * s)), int(std::lround(l.size.y() * s)))};
}

/// The photo under R_fish_photo in `fisheye`: each fisheye pixel samples the photo at its ray
/// rotated back (supersampled; black outside the photo, and outside `only`, a photo box, where
/// given).
inline Image<std::uint8_t> render_into(const ImageView<const std::uint8_t>& photo,
                                       const Lens& fisheye, const Eigen::Matrix3d& R_fish_photo,
                                       const Box* only = nullptr) {
  Image<std::uint8_t> masked;
  ImageView<const std::uint8_t> source = photo;
  if (only != nullptr) {
    masked = Image<std::uint8_t>(photo.width, photo.height, photo.channels, 0);
    for (int y = 0; y < photo.height; ++y) {
      for (int x = 0; x < photo.width; ++x) {
        if (x < only->x || x > only->x + only->width || y < only->y || y > only->y + only->height) {
          continue;
        }
        for (int c = 0; c < photo.channels; ++c) {
          masked.at(x, y, c) = photo.row(y)[std::ptrdiff_t(x) * photo.channels + c];
        }
      }
    }
    source = std::as_const(masked).view();
  }
  CropCamera<double> fish;
  fish.camera = fisheye.camera;
  fish.R_crop_cam = R_fish_photo;
  fish.width = fisheye.size.x();
  fish.height = fisheye.size.y();
  fish.projection = Projection::kDoubleSphere;
  WarpOptions options;
  options.anti_alias = AntiAlias::kSupersample;
  return warp_crop(source, fish, photo_camera(), options);
}

/// The box of a photo box in `fisheye` under R_fish_photo: the bounding rectangle of 64 points
/// along each side of the photo box, carried through the rotation. \throws
/// std::invalid_argument when a point leaves the lens's domain or, with `require_on_sensor`,
/// the sensor.
inline Box fisheye_box_in(const Lens& fisheye, const Box& photo_box,
                          const Eigen::Matrix3d& R_fish_photo, bool require_on_sensor = true) {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
  const auto corners = photo_box.corners();
  for (std::size_t s = 0; s < 4; ++s) {
    for (int i = 0; i < 64; ++i) {
      const double t = i / 64.0;
      const Eigen::Vector2d p = (1 - t) * corners[s] + t * corners[(s + 1) % 4];
      Eigen::Vector2d q;
      if (!fisheye.camera.project(R_fish_photo * photo_ray(p), q)) {
        throw std::invalid_argument("the box leaves the lens's domain");
      }
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
  }
  if (require_on_sensor && (lo.x() < -0.5 || lo.y() < -0.5 || hi.x() > fisheye.size.x() - 0.5 ||
                            hi.y() > fisheye.size.y() - 0.5)) {
    throw std::invalid_argument("the box does not fit on the sensor");
  }
  return Box{lo.x(), lo.y(), hi.x() - lo.x(), hi.y() - lo.y()};
}

inline Image<std::uint8_t> render_fisheye(const ImageView<const std::uint8_t>& photo,
                                          const Eigen::Matrix3d& R_fish_photo) {
  return render_into(photo, lens_named(kLensName), R_fish_photo);
}

inline Box fisheye_box(const Box& photo_box, const Eigen::Matrix3d& R_fish_photo,
                       bool require_on_sensor) {
  return fisheye_box_in(lens_named(kLensName), photo_box, R_fish_photo, require_on_sensor);
}

/// The world's up in the frame of a camera looking straight down (its optical axis the world's
/// down).
inline Eigen::Vector3d ceiling_up() { return {0, 0, -1}; }

/// The direction `off_axis_deg` off the optical axis towards `around_deg` around it, clockwise
/// in the image from its up (0: towards the image's top, 90: its right).
inline Eigen::Vector3d around_axis(double off_axis_deg, double around_deg) {
  const double a = off_axis_deg * double(EIGEN_PI) / 180, b = around_deg * double(EIGEN_PI) / 180;
  return {std::sin(a) * std::sin(b), -std::sin(a) * std::cos(b), std::cos(a)};
}

/// The ceiling sample's lens and rotation: basketball2.png's axis 50 deg off the axis of the
/// mv_5p1mp_185 lens, towards the image's lower left (225 deg around), its up the world's up of
/// a camera looking straight down.
inline Lens ceiling_lens() { return lens_named(kCeilingLensName); }
inline Eigen::Matrix3d ceiling_rotation() {
  return rotation_onto(Eigen::Vector3d::UnitZ(), around_axis(50, 225), ceiling_up());
}

/// The people's boxes in basketball2.png, read off the photo by eye: the man on the left (head
/// to shoes, elbows to the ball) and the one on the right, cut by the photo's right and bottom
/// borders.
inline Box ceiling_left_box() { return Box{33, 78, 135, 400}; }
inline Box ceiling_right_box() { return Box{428, 20, 211.5, 459.5}; }

/// A ring of `count` copies of the level photo's full-view person around the axis of a camera
/// looking straight down, `off_axis_deg` off it, at 0, 360 / count, ... deg around it (clockwise
/// from the image's top), each upright in the world (its head away from the image centre): the
/// rotation of each, in order.
inline std::vector<Eigen::Matrix3d> ceiling_ring(int count, double off_axis_deg) {
  std::vector<Eigen::Matrix3d> out;
  const Eigen::Vector3d ray = photo_ray(full_view_box().center());
  for (int k = 0; k < count; ++k) {
    out.push_back(rotation_onto(ray, around_axis(off_axis_deg, 360.0 * k / count), ceiling_up()));
  }
  return out;
}

/// The full-view person (the photo's pixels in full_view_box() grown by 8 px) under each
/// rotation, in one image of `fisheye` (the copies must not overlap; each pixel is the
/// brightest copy's).
inline Image<std::uint8_t> render_people(const ImageView<const std::uint8_t>& photo,
                                         const Lens& fisheye,
                                         const std::vector<Eigen::Matrix3d>& rotations) {
  const Box b = full_view_box();
  const Box grown{b.x - 8, b.y - 8, b.width + 16, b.height + 16};
  Image<std::uint8_t> out(fisheye.size.x(), fisheye.size.y(), photo.channels, 0);
  for (const Eigen::Matrix3d& R : rotations) {
    const Image<std::uint8_t> one = render_into(photo, fisheye, R, &grown);
    for (int y = 0; y < out.height(); ++y) {
      for (int x = 0; x < out.width(); ++x) {
        for (int c = 0; c < photo.channels; ++c) {
          out.at(x, y, c) = std::max(out.at(x, y, c), one.at(x, y, c));
        }
      }
    }
  }
  return out;
}

}  // namespace fishproj::examples::sample
