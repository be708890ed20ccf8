// Person detection on a fisheye image through views: opencv-doc's basketball1.png (a pinhole
// photo) rotated into the mv_2p4mp_195 lens so that the full-view person stands 66 deg off
// the axis, near the rim; OpenCV's HOG people detector on the raw image, the panorama and the
// pinhole views; boxes carried back and merged.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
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

/// A detector of bright blobs: each 8-connected region of pixels whose red is above 127 is a
/// detection, its box the region's bounding rectangle (pixel-centre convention), its keypoint
/// the region's centroid, its score the higher the nearer the centroid lies to the middle of
/// the image it is given (as a real detector does better away from its input's borders), so
/// that of one disc seen in several overlapping views the merge keeps the view that looks at
/// it most directly. (An area score kept the view that stretches it most, near a pinhole
/// view's border, where the bounding rectangle of the view box's outline, carried back, is
/// 6-8 px larger than the disc's own.)
class BlobDetector : public fishproj::examples::Detector {
 public:
  std::vector<Detection> detect(const cv::Mat& rgb) const override {
    cv::Mat red, mask, labels, stats, centroids;
    cv::extractChannel(rgb, red, 0);
    cv::threshold(red, mask, 127, 255, cv::THRESH_BINARY);
    const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8);
    std::vector<Detection> out;
    for (int i = 1; i < n; ++i) {
      const Box b{stats.at<int>(i, cv::CC_STAT_LEFT) - 0.5, stats.at<int>(i, cv::CC_STAT_TOP) - 0.5,
                  double(stats.at<int>(i, cv::CC_STAT_WIDTH)),
                  double(stats.at<int>(i, cv::CC_STAT_HEIGHT))};
      const Eigen::Vector2d c(centroids.at<double>(i, 0), centroids.at<double>(i, 1));
      const Eigen::Vector2d middle((rgb.cols - 1) / 2.0, (rgb.rows - 1) / 2.0);
      const double diagonal = std::hypot(double(rgb.cols), double(rgb.rows));
      out.push_back(Detection{b, 1 / (1 + (c - middle).norm() / diagonal), {c}});
    }
    return out;
  }
  std::string name() const override { return "blob"; }
};

/// detect_fisheye() against where the things it finds are: white discs (radius 20 px) painted
/// into a black fisheye image on the horizon row (the level views' horizon, so that no view
/// turns them), from the lens's centre to 68 deg off its axis. Through the raw image, the
/// panorama and the pinhole views, each disc comes back as the detection that overlaps it most,
/// its box the painted disc's bounding rectangle, its keypoint the disc's centre; every
/// detection lies on a disc. The tolerances are those of a blob found on a view's pixel grid:
/// at 300 px per radian one view pixel is 2.4 fisheye pixels near the axis (the raw image is
/// resized by the same 0.42), so a box edge is within 1.5 view pixels (3.6 fisheye pixels) and
/// a centroid, the mean of some 300 pixels, within 0.5 (1.2 fisheye pixels).
TEST(Detect, BoxesAndKeypointsComeBackWhereTheObjectsAre) {
  const auto& cam = lens().camera();
  Eigen::Vector2d centre;
  ASSERT_TRUE(cam.project(Eigen::Vector3d(0, 0, 1), centre));
  const int row = int(std::lround(centre.y()));
  cv::Mat img(image_size().y(), image_size().x(), CV_8UC3, cv::Scalar(0, 0, 0));
  std::vector<Box> discs;
  std::vector<Eigen::Vector2d> centres;
  for (const int du : {-820, -400, 0, 480}) {
    const cv::Point c(int(std::lround(centre.x())) + du, row);
    cv::Mat one = cv::Mat::zeros(img.size(), CV_8UC1);
    cv::circle(one, c, 20, cv::Scalar(255), cv::FILLED, cv::LINE_8);
    const cv::Rect r = cv::boundingRect(one);
    discs.push_back(Box{r.x - 0.5, r.y - 0.5, double(r.width), double(r.height)});
    centres.emplace_back(c.x, c.y);
    img.setTo(cv::Scalar(255, 255, 255), one);
  }
  ASSERT_GT(off_axis_deg(centres.front()), 60.0);
  for (const DetectViews v : {DetectViews::kRaw, DetectViews::kPanorama, DetectViews::kPinhole}) {
    DetectOptions o;
    o.views = v;
    o.view.pixels_per_radian = 300;
    o.view.up = Eigen::Vector3d(0, -1, 0);  // the level frame: no view turns the discs
    const auto d = fishproj::examples::detect_fisheye(BlobDetector(), img, cam, o);
    const std::string name(fishproj::examples::to_string(v));
    for (const Detection& x : d) {
      double best = 0;
      for (const Box& disc : discs) best = std::max(best, fishproj::box_iou(x.box, disc));
      EXPECT_GT(best, 0.0) << name << ": a detection on no disc";
    }
    for (std::size_t i = 0; i < discs.size(); ++i) {
      const Detection* match = nullptr;
      double best = 0;
      for (const Detection& x : d) {
        const double iou = fishproj::box_iou(x.box, discs[i]);
        if (iou > best) {
          best = iou;
          match = &x;
        }
      }
      ASSERT_NE(match, nullptr) << name << ": disc " << i << " not found";
      const Box& b = match->box;
      const Box& e = discs[i];
      const double edge = std::max({std::abs(b.x - e.x), std::abs(b.y - e.y),
                                    std::abs(b.x + b.width - e.x - e.width),
                                    std::abs(b.y + b.height - e.y - e.height)});
      ASSERT_EQ(match->keypoints.size(), 1u);
      const double kp = (match->keypoints[0] - centres[i]).norm();
      std::printf("%s: disc %zu (%.0f deg): IoU %.3f, box edges within %.2f px, centre %.2f px\n",
                  name.c_str(), i, off_axis_deg(centres[i]), best, edge, kp);
      EXPECT_LT(edge, 3.6) << name << " disc " << i;
      EXPECT_LT(kp, 1.2) << name << " disc " << i;
    }
  }
}

/// On the raw image, resized to the views' resolution, the box of the whole resized image
/// comes back as the whole image and its far corner as the last pixel's centre (1e-9 px: the
/// scale factors' double rounding).
TEST(Detect, RawImageBoxesScaleBackToTheImage) {
  DetectOptions o;
  o.view.pixels_per_radian = 300;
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
