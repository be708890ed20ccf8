// OpenCV interop: cv::remap with the exported maps agrees with the fused warp, the fixed-point
// export equals cv::convertMaps, and cv::Mat <-> ImageView conversions.
#include <gtest/gtest.h>

#include <cstdint>
#include <fishproj/fishproj.hpp>
#include <fishproj/interop/opencv.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "lenses.hpp"
#include "scene.hpp"

namespace {

using fishproj::Image;
using fishproj::Projection;

struct Fixture {
  fishproj::DoubleSphere<double> lens;
  Image<std::uint8_t> rgb, grey, rgba;
  fishproj::Box box;
  Fixture() {
    Eigen::Matrix<double, 6, 1> k = fishproj::examples::lens("mv_2p4mp_195").params();
    k.head<4>() /= 4.0;
    k[2] = 239.5;
    k[3] = 149.5;
    lens = fishproj::DoubleSphere<double>(k);
    const fishproj::examples::Room room;
    rgb = fishproj::examples::render<std::uint8_t>(room, lens, Eigen::Matrix3d::Identity(), 480,
                                                   300, 3);
    grey = fishproj::examples::render<std::uint8_t>(room, lens, Eigen::Matrix3d::Identity(), 480,
                                                    300, 1);
    rgba = fishproj::examples::render<std::uint8_t>(room, lens, Eigen::Matrix3d::Identity(), 480,
                                                    300, 4);
    box = room.person_box(lens);
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

/// Largest per-element difference of two Mats of one type.
double max_difference(const cv::Mat& a, const cv::Mat& b) { return cv::norm(a, b, cv::NORM_INF); }

/// cv::remap (INTER_LINEAR, BORDER_CONSTANT) with the CV_32FC2 map and with the CV_16SC2 +
/// CV_16UC1 pair gives exactly the fused warp's pixels: the samplers follow cv::remap's
/// arithmetic (1/32-pixel weights, the same rounding), so no grey level may differ (measured:
/// none does, for every model and channel count).
TEST(OpenCvInterop, RemapWithExportedMapsMatchesFusedWarp) {
  const Fixture& f = fixture();
  for (Projection p : fishproj::kProjections) {
    const auto crop = fishproj::make_crop_camera(f.lens, {480, 300}, f.box, p);
    const auto map = fishproj::make_warp_map(crop, f.lens, {480, 300});
    const cv::Mat map32 = fishproj::interop::to_cv_map_32fc2(map);
    const auto map16 = fishproj::interop::to_cv_map_16sc2(map);
    ASSERT_EQ(map32.type(), CV_32FC2);
    ASSERT_EQ(map16.first.type(), CV_16SC2);
    ASSERT_EQ(map16.second.type(), CV_16UC1);
    for (const Image<std::uint8_t>* src : {&f.grey, &f.rgb, &f.rgba}) {
      fishproj::WarpOptions options;
      options.sample.border = {{5, 60, 120, 255}};
      const Image<std::uint8_t> ours = fishproj::warp_crop(src->view(), crop, f.lens, options);
      const cv::Mat in = fishproj::interop::to_mat(src->view());
      const cv::Scalar border(5, 60, 120, 255);
      cv::Mat a, b;
      cv::remap(in, a, map32, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, border);
      cv::remap(in, b, map16.first, map16.second, cv::INTER_LINEAR, cv::BORDER_CONSTANT, border);
      const cv::Mat mine = fishproj::interop::to_mat(ours.view());
      EXPECT_EQ(max_difference(a, mine), 0) << short_name(p) << " channels " << src->channels();
      EXPECT_EQ(max_difference(b, mine), 0) << short_name(p) << " channels " << src->channels();
    }
  }
}

/// The fixed-point export is what cv::convertMaps makes of the float map.
TEST(OpenCvInterop, FixedPointExportEqualsConvertMaps) {
  const Fixture& f = fixture();
  const auto crop = fishproj::make_crop_camera(f.lens, {480, 300}, f.box, Projection::kPinhole);
  fishproj::WarpMap map = fishproj::make_warp_map(crop, f.lens, {480, 300});
  // Add ties of the 1/32 rounding, negative coordinates and far-away points.
  map.x[0] = 10.5f / 32;
  map.x[1] = -3.25f;
  map.y[2] = 1e6f;
  map.x[3] = -1e6f;
  cv::Mat first, second;
  cv::convertMaps(fishproj::interop::to_cv_map_32fc2(map), cv::noArray(), first, second, CV_16SC2);
  const auto ours = fishproj::interop::to_cv_map_16sc2(map);
  EXPECT_EQ(max_difference(first, ours.first), 0);
  EXPECT_EQ(max_difference(second, ours.second), 0);
  const cv::Mat mask = fishproj::interop::to_cv_mask(map);
  EXPECT_EQ(mask.type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(mask), std::count(map.valid.begin(), map.valid.end(), 255));
}

/// Views of Mats, ROIs with their stride included, and back.
TEST(OpenCvInterop, MatViews) {
  const Fixture& f = fixture();
  cv::Mat whole = fishproj::interop::to_mat(f.rgb.view()).clone();
  const cv::Mat roi = whole(cv::Rect(40, 30, 300, 200));  // not continuous
  const auto v = fishproj::interop::view<const std::uint8_t>(roi);
  EXPECT_EQ(v.width, 300);
  EXPECT_EQ(v.height, 200);
  EXPECT_EQ(v.channels, 3);
  EXPECT_EQ(v.stride, 480 * 3);
  EXPECT_EQ(v.row(5)[3 * 7 + 2], roi.at<cv::Vec3b>(5, 7)[2]);
  // Warping an ROI equals warping its copy.
  const auto crop = fishproj::make_crop_camera(f.lens, {300, 200}, fishproj::Box{100, 50, 80, 90},
                                               Projection::kDoubleSphere);
  const Image<std::uint8_t> a = fishproj::warp_crop(v, crop, f.lens);
  const cv::Mat copy = roi.clone();
  const Image<std::uint8_t> b =
      fishproj::warp_crop(fishproj::interop::view<const std::uint8_t>(copy), crop, f.lens);
  EXPECT_TRUE(std::equal(a.data(), a.data() + 256 * 256 * 3, b.data()));
  // Float Mats, and mutable views write through.
  cv::Mat fm(10, 12, CV_32FC1, cv::Scalar(0));
  auto fv = fishproj::interop::view<float>(fm);
  fv.row(3)[4] = 2.5f;
  EXPECT_EQ(fm.at<float>(3, 4), 2.5f);
  // Wrong depth, channel count or an empty Mat.
  EXPECT_THROW(fishproj::interop::view<float>(whole), std::invalid_argument);
  EXPECT_THROW(fishproj::interop::view<std::uint8_t>(cv::Mat(4, 4, CV_8UC2)),
               std::invalid_argument);
  EXPECT_THROW(fishproj::interop::view<std::uint8_t>(cv::Mat()), std::invalid_argument);
  fishproj::WarpMap empty;
  EXPECT_THROW(fishproj::interop::to_cv_map_32fc2(empty), std::invalid_argument);
  EXPECT_THROW(fishproj::interop::to_cv_map_16sc2(empty), std::invalid_argument);
}

}  // namespace
