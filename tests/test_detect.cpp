// Person detection on a fisheye image through views: opencv-doc's basketball1.png (a pinhole
// photo) rotated into the mv_2p4mp_195 lens so that the full-view person stands 66 deg off
// the axis, near the rim; OpenCV's HOG people detector on the raw image, the panorama and the
// pinhole views; boxes carried back and merged.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "detect_scene.hpp"
#include "detector.hpp"
#include "lenses.hpp"

namespace {

using fishproj::Box;
using fishproj::examples::Detection;
using fishproj::examples::DetectOptions;
using fishproj::examples::DetectViews;

using fishproj::test_detect::image_size;
using fishproj::test_detect::lens;
using fishproj::test_detect::scene;

/// Which true boxes a detection matches with IoU > 0.5.
std::vector<bool> found(const std::vector<Detection>& detections) {
  std::vector<bool> hit(scene().truth.size(), false);
  for (std::size_t i = 0; i < hit.size(); ++i) {
    for (const Detection& d : detections) {
      if (fishproj::box_iou(d.box, scene().truth[i]) > 0.5) hit[i] = true;
    }
  }
  return hit;
}

std::vector<Detection> detect(DetectViews views) {
  const fishproj::examples::HogDetector hog;
  DetectOptions o;
  o.views = views;
  // 300 px per radian (0.42 of the lens's 717 on its axis): the full-view person, 40 deg tall,
  // is 210 px tall in every view, well above HOG's 128 px window, at a fifth of the pixels.
  o.view.pixels_per_radian = 300;
  return fishproj::examples::detect_fisheye(hog, scene().fisheye, lens().camera(), o);
}

double off_axis_deg(const Eigen::Vector2d& uv) {
  Eigen::Vector3d ray;
  EXPECT_TRUE(lens().camera().unproject(uv, ray));
  return std::acos(ray.z()) * 180 / M_PI;
}

/// The scene: the full-view person's box centre is near the rim (more than 60 deg off the
/// axis, where it leans and bends in the fisheye), the close-up's nearer the centre.
TEST(Detect, SceneHasAPersonNearTheRim) {
  ASSERT_EQ(scene().truth.size(), 2u);
  EXPECT_GT(off_axis_deg(scene().truth[0].center()), 60.0);
  EXPECT_LT(off_axis_deg(scene().truth[1].center()), 40.0);
}

/// HOG through the panorama and through the pinhole views finds the person near the rim (IoU
/// > 0.5 with the true box after mapping back). The raw fisheye image is run beside them and
/// its result printed, not asserted: it is a measurement (README, "Person detection"). The
/// close-up is cut off at the chest by the photo's border, which HOG's whole-body pedestrian
/// model does not fire on in any view, so it is printed too.
TEST(Detect, HogFindsThePersonNearTheRimThroughViews) {
  for (const DetectViews v : {DetectViews::kRaw, DetectViews::kPanorama, DetectViews::kPinhole}) {
    const auto d = detect(v);
    const auto hit = found(d);
    std::printf("hog/%s: %zu detections; full view (rim) %s, close-up %s\n",
                std::string(fishproj::examples::to_string(v)).c_str(), d.size(),
                hit[0] ? "found" : "missed", hit[1] ? "found" : "missed");
    for (const Detection& x : d) {
      std::printf("  box %.1f %.1f %.1f %.1f score %.2f, IoU %.2f / %.2f\n", x.box.x, x.box.y,
                  x.box.width, x.box.height, x.score, fishproj::box_iou(x.box, scene().truth[0]),
                  fishproj::box_iou(x.box, scene().truth[1]));
      EXPECT_GE(x.box.x, -0.5);
      EXPECT_GE(x.box.y, -0.5);
      EXPECT_LE(x.box.x + x.box.width, 1919.5 + 1e-9);
      EXPECT_LE(x.box.y + x.box.height, 1199.5 + 1e-9);
    }
    if (v != DetectViews::kRaw) {
      EXPECT_TRUE(hit[0]) << fishproj::examples::to_string(v);
    }
  }
}

/// A detector that reports one box at fixed view pixels with keypoints at its corners.
class FixedDetector : public fishproj::examples::Detector {
 public:
  explicit FixedDetector(Box b) : box_(b) {}
  std::vector<Detection> detect(const cv::Mat&) const override {
    const auto c = box_.corners();
    return {Detection{box_, 1.0, {c[0], c[2]}}};
  }
  std::string name() const override { return "fixed"; }

 private:
  Box box_;
};

/// detect_in_views() (what detect_fisheye() merges) carries a view box and its keypoints back
/// exactly as view_box_to_input() and view_point_to_input() do, per view; on the raw image,
/// resized to the views' resolution, the box of the whole resized image comes back as the whole
/// image (1e-9 px: the scale factors' double rounding).
TEST(Detect, BoxesAndKeypointsComeBackThroughTheModels) {
  const Box b{200, 150, 60, 140};
  DetectOptions o;
  o.view.pixels_per_radian = 300;
  o.views = DetectViews::kPinhole;
  fishproj::ViewOptions vo = o.view;
  vo.set = fishproj::ViewSet::kPinhole;
  const auto views = fishproj::make_views(lens().camera(), image_size(), vo);
  const auto d = fishproj::examples::detect_in_views(FixedDetector(b), scene().fisheye,
                                                     lens().camera(), views, o);
  // The same view box in each view, but for views where it lies off the sensor.
  std::size_t on_sensor = 0;
  for (const auto& v : views) {
    const auto mapped = fishproj::view_box_to_input(v, lens().camera(), image_size(), b);
    if (!mapped) continue;
    ++on_sensor;
    const Box e = *mapped;
    const auto k = *fishproj::view_point_to_input(v, lens().camera(), b.corners()[2]);
    int matches = 0;
    for (const Detection& x : d) {
      if (std::abs(x.box.x - e.x) < 1e-9 && std::abs(x.box.width - e.width) < 1e-9 &&
          (x.keypoints.at(1) - k).norm() < 1e-9) {
        ++matches;
      }
    }
    EXPECT_EQ(matches, 1);
  }
  EXPECT_EQ(d.size(), on_sensor);
  EXPECT_GE(on_sensor, views.size() / 2);
  o.views = DetectViews::kRaw;
  const double s = 300 / fishproj::lens_pixels_per_radian(lens().camera());
  const Box whole{-0.5, -0.5, std::round(1920 * s), std::round(1200 * s)};
  const auto raw =
      fishproj::examples::detect_fisheye(FixedDetector(whole), scene().fisheye, lens().camera(), o);
  ASSERT_EQ(raw.size(), 1u);
  EXPECT_NEAR(raw[0].box.x, -0.5, 1e-9);
  EXPECT_NEAR(raw[0].box.width, 1920, 1e-9);
  EXPECT_NEAR(raw[0].box.height, 1200, 1e-9);
  EXPECT_NEAR(raw[0].keypoints[1].x(), 1919.5, 1e-9);
}

/// Merging keeps the higher-scored of two boxes overlapping by more than the IoU limit and
/// both of two that overlap less.
TEST(Detect, MergeKeepsTheBestOfDuplicates) {
  const std::vector<Detection> d{{Box{0, 0, 100, 200}, 0.5, {}},
                                 {Box{5, 5, 100, 200}, 0.9, {}},
                                 {Box{80, 0, 100, 200}, 0.7, {}}};
  const auto m = fishproj::examples::merge_detections(d, 0.5);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].score, 0.9);
  EXPECT_EQ(m[1].score, 0.7);  // IoU with the first: 20 x 195 / (2 x 20000 - 3900) = 0.11
}

TEST(Detect, BadInput) {
  const fishproj::examples::HogDetector hog;
  EXPECT_THROW(fishproj::examples::detect_fisheye(hog, cv::Mat(), lens().camera()),
               std::invalid_argument);
  EXPECT_THROW(fishproj::examples::detect_fisheye(hog, cv::Mat(100, 100, CV_8UC1), lens().camera()),
               std::invalid_argument);
  EXPECT_THROW(fishproj::examples::parse_detect_views("cubemap"), std::invalid_argument);
  // An image smaller than HOG's window has nobody in it.
  EXPECT_TRUE(hog.detect(cv::Mat(64, 32, CV_8UC3, cv::Scalar(0, 0, 0))).empty());
}

}  // namespace
