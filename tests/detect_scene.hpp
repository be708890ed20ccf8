// fishproj — wide-angle camera geometry. BSD-3-Clause.
// The fisheye scene of the detection tests (test_detect.cpp, test_detect_blazepose.cpp):
// opencv-doc's basketball1.png (a pinhole photo) rotated into the mv_2p4mp_195 lens so that the
// full-view person stands 66 deg off the axis, near the rim, and the people's boxes carried
// into the fisheye.
#pragma once

#include <cmath>
#include <fishproj/fishproj.hpp>
#include <fishproj/interop/opencv.hpp>
#include <fishproj/warp/views.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "lenses.hpp"

namespace fishproj::test_detect {

inline const char* kPhoto = "/usr/share/doc/opencv-doc/examples/data/basketball1.png";

/// The people's boxes in the photo, read off it by eye: the full view on the left, head to
/// shoes; the close-up on the right, cut at the chest by the photo's border.
inline const Box kFullView{28, 74, 144, 405.5};
inline const Box kCloseUp{430, 18, 209.5, 461.5};

inline const examples::Lens& lens() { return examples::lens("mv_2p4mp_195"); }
inline Eigen::Vector2i image_size() { return {lens().width, lens().height}; }

/// The photo (640 x 480) as a pinhole camera of 60 deg horizontal field of view (its true one
/// is not known; 60 deg makes the full-view person 40 deg tall, 2.4 m away for 1.75 m).
inline Pinhole<double> photo_camera() {
  const double f = 320 / std::tan(30 * M_PI / 180);
  return Pinhole<double>(Eigen::Vector4d(f, f, 319.5, 239.5));
}

/// The photo's axis turned 45 deg to the left of the fisheye's, without roll.
inline Eigen::Matrix3d R_fish_photo() {
  const double a = -45 * M_PI / 180;
  return look_at(Eigen::Vector3d(std::sin(a), 0, std::cos(a))).transpose();
}

/// The photo, 8-bit RGB. \throws std::runtime_error where opencv-doc is missing.
inline cv::Mat photo_rgb() {
  const cv::Mat bgr = cv::imread(kPhoto, cv::IMREAD_COLOR);
  if (bgr.empty()) {
    throw std::runtime_error(std::string("missing ") + kPhoto +
                             " (opencv-doc; bash scripts/setup.sh)");
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

struct Scene {
  cv::Mat fisheye;         // RGB, 1920 x 1200
  std::vector<Box> truth;  // fisheye pixels: full view (near the rim), close-up
};

/// The fisheye image: every fisheye pixel samples the photo along its ray (the library's warp,
/// the whole lens as the "crop" of the photo); the people's boxes carried into the fisheye as
/// the photo were a view of it (the bounding rectangle of 64 points per side).
inline const Scene& scene() {
  static const Scene s = [] {
    Scene out;
    const cv::Mat rgb = photo_rgb();
    CropCamera<double> fish;
    fish.camera = lens().camera();
    fish.R_crop_cam = R_fish_photo();
    fish.width = lens().width;
    fish.height = lens().height;
    WarpOptions warp;
    warp.anti_alias = AntiAlias::kSupersample;
    const auto img = warp_crop(interop::view<const std::uint8_t>(rgb), fish, photo_camera(), warp);
    out.fisheye = interop::to_mat(img.view()).clone();
    CropCamera<double> photo;
    photo.camera = photo_camera();
    photo.R_crop_cam = R_fish_photo().transpose();
    photo.width = 640;
    photo.height = 480;
    for (const Box& b : {kFullView, kCloseUp}) {
      out.truth.push_back(*view_box_to_input(photo, lens().camera(), image_size(), b, 64));
    }
    return out;
  }();
  return s;
}

}  // namespace fishproj::test_detect
