// The network person detectors of examples/common: BlazePose's person detector
// (models/blazepose_detector.onnx, scripts/setup_models.sh) on the photo and on the fisheye
// scene of test_detect.cpp through the raw image, the panorama and the pinhole views; the
// user-given ONNX detector on tiny models with known output in YOLOv5's and YOLOv8's layouts
// (tests/python/make_tiny_detector.py).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "blazepose_detector.hpp"
#include "detect_scene.hpp"
#include "detector.hpp"
#include "lenses.hpp"
#include "onnx_detector.hpp"
#include "sample.hpp"

namespace {

using fishproj::Box;
using fishproj::examples::BlazePoseCandidate;
using fishproj::examples::BlazePoseDetector;
using fishproj::examples::Detection;
using fishproj::examples::DetectOptions;
using fishproj::examples::DetectViews;
using fishproj::examples::Objectness;
using fishproj::examples::OnnxDetector;
using fishproj::examples::OnnxDetectorOptions;

const std::string kModel = std::string(FISHPROJ_MODEL_DIR) + "/blazepose_detector.onnx";

#define REQUIRE_MODEL()                                                                 \
  if (!std::filesystem::is_regular_file(kModel)) {                                      \
    GTEST_SKIP() << kModel << " is missing: make it with bash scripts/setup_models.sh"; \
  }

const BlazePoseDetector& blazepose() {
  static const BlazePoseDetector d(kModel);
  return d;
}

using fishproj::test_detect::image_size;
using fishproj::test_detect::kCloseUp;
using fishproj::test_detect::kFullView;
using fishproj::test_detect::lens;
using fishproj::test_detect::photo_rgb;
using fishproj::test_detect::scene;

/// The best IoU of any detection with each true box.
std::vector<double> best_iou(const std::vector<Detection>& detections,
                             const std::vector<Box>& truth) {
  std::vector<double> best(truth.size(), 0.0);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    for (const Detection& d : detections) {
      best[i] = std::max(best[i], fishproj::box_iou(d.box, truth[i]));
    }
  }
  return best;
}

/// The message of the std::runtime_error that `f` throws ("" and a test failure where none).
template <class F>
std::string runtime_error_of(F f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no std::runtime_error";
  return {};
}

DetectOptions detect_options(DetectViews views) {
  DetectOptions o;
  o.views = views;
  o.view.pixels_per_radian = 300;  // as test_detect.cpp: the full-view person 210 px tall
  return o;
}

// --- BlazePose ------------------------------------------------------------------------------

/// The anchors: 2254, the model's row count, 28 x 28 x 2 at stride 8 first, the cell centres.
TEST(BlazePoseDetector, AnchorsMatchTheModel) {
  const auto& a = BlazePoseDetector::anchors();
  ASSERT_EQ(a.size(), std::size_t(BlazePoseDetector::kAnchors));
  EXPECT_EQ(a[0], Eigen::Vector2d(4, 4));
  EXPECT_EQ(a[1], Eigen::Vector2d(4, 4));
  EXPECT_EQ(a[2], Eigen::Vector2d(12, 4));
  EXPECT_EQ(a[1568], Eigen::Vector2d(8, 8));          // first of 14 x 14 x 2
  EXPECT_EQ(a[1568 + 392], Eigen::Vector2d(16, 16));  // first of 7 x 7 x 6
  EXPECT_EQ(a.back(), Eigen::Vector2d(208, 208));
}

/// Weighted suppression: two overlapping candidates become their score-weighted mean with the
/// better score; a distant one stays.
TEST(BlazePoseDetector, WeightedSuppression) {
  BlazePoseCandidate a, b, c;
  a.face = Box{0, 0, 10, 10};
  a.score = 0.9;
  a.keypoints.fill(Eigen::Vector2d(0, 0));
  b.face = Box{1, 0, 10, 10};
  b.score = 0.6;
  b.keypoints.fill(Eigen::Vector2d(10, 5));
  c.face = Box{50, 50, 10, 10};
  c.score = 0.7;
  c.keypoints.fill(Eigen::Vector2d(1, 1));
  const auto m = BlazePoseDetector::weighted_nms({b, c, a}, 0.3);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].score, 0.9);
  EXPECT_NEAR(m[0].face.x, 0.6 / 1.5, 1e-12);
  EXPECT_NEAR(m[0].keypoints[2].x(), 6.0 / 1.5, 1e-12);
  EXPECT_NEAR(m[0].keypoints[2].y(), 3.0 / 1.5, 1e-12);
  EXPECT_EQ(m[1].score, 0.7);
  EXPECT_EQ(m[1].face.x, 50);
}

/// The person box: 2 r along the body's axis (hip -> circle point), 2 r box_aspect across,
/// axis-aligned hull; a person lying on the side gets the box turned.
TEST(BlazePoseDetector, PersonBoxFromHipAndCircle) {
  BlazePoseCandidate c;
  c.keypoints = {Eigen::Vector2d(100, 200), Eigen::Vector2d(100, 100), Eigen::Vector2d(0, 0),
                 Eigen::Vector2d(0, 0)};
  const Box up = BlazePoseDetector::person_box(c, 0.4);
  EXPECT_NEAR(up.x, 60, 1e-12);
  EXPECT_NEAR(up.y, 100, 1e-12);
  EXPECT_NEAR(up.width, 80, 1e-12);
  EXPECT_NEAR(up.height, 200, 1e-12);
  c.keypoints[1] = Eigen::Vector2d(200, 200);
  const Box side = BlazePoseDetector::person_box(c, 0.4);
  EXPECT_NEAR(side.width, 200, 1e-12);
  EXPECT_NEAR(side.height, 80, 1e-12);
}

/// On the photo itself (640 x 480, no fisheye): the full-view person is found with IoU > 0.5,
/// the hips' midpoint inside his box and the circle point above it. The close-up (no hips in
/// the photo) is printed, not asserted.
TEST(BlazePoseDetector, FindsThePersonInThePhoto) {
  REQUIRE_MODEL();
  const auto d = blazepose().detect(photo_rgb());
  ASSERT_FALSE(d.empty());
  const auto iou = best_iou(d, {kFullView, kCloseUp});
  for (const Detection& x : d) {
    std::printf("photo: box %.1f %.1f %.1f %.1f score %.3f hip %.1f %.1f circle %.1f %.1f\n",
                x.box.x, x.box.y, x.box.width, x.box.height, x.score, x.keypoints[0].x(),
                x.keypoints[0].y(), x.keypoints[1].x(), x.keypoints[1].y());
  }
  std::printf("photo: IoU full view %.2f, close-up %.2f\n", iou[0], iou[1]);
  EXPECT_GT(iou[0], 0.5);
  const Detection& best = d.front();
  EXPECT_GT(best.score, 0.8);
  ASSERT_EQ(best.keypoints.size(), 4u);
  EXPECT_GT(best.keypoints[0].x(), kFullView.x);
  EXPECT_LT(best.keypoints[0].x(), kFullView.x + kFullView.width);
  EXPECT_LT(best.keypoints[1].y(), best.keypoints[0].y() - 100);
}

/// The recall on the fisheye scene per view set (IoU > 0.5 with the true boxes after mapping
/// back), printed for every set (README, "Person detection through views") with the time of
/// detect_fisheye() (views, detector, mapping back). Asserted where it holds: the pinhole views
/// find both people, the person near the rim and the close-up cut at the chest; the panorama
/// finds the person near the rim (measured IoU 0.61; the close-up is missed); wherever he is
/// found, the hips' midpoint the detector gives lies in his box. The raw image is a
/// measurement, not asserted (measured: the person near the rim found, IoU 0.66).
TEST(BlazePoseDetector, RecallThroughViewsOnTheFisheyeScene) {
  REQUIRE_MODEL();
  for (const DetectViews v : {DetectViews::kRaw, DetectViews::kPanorama, DetectViews::kPinhole}) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto d = fishproj::examples::detect_fisheye(blazepose(), scene().fisheye, lens().camera(),
                                                      detect_options(v));
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const auto iou = best_iou(d, scene().truth);
    const std::string name(fishproj::examples::to_string(v));
    std::printf(
        "blazepose/%s: %zu detections in %.0f ms; full view (rim) %s (IoU %.2f), "
        "close-up %s (IoU %.2f), recall %d/2\n",
        name.c_str(), d.size(), ms, iou[0] > 0.5 ? "found" : "missed", iou[0],
        iou[1] > 0.5 ? "found" : "missed", iou[1], int(iou[0] > 0.5) + int(iou[1] > 0.5));
    for (const Detection& x : d) {
      std::printf("  box %.1f %.1f %.1f %.1f score %.3f hip %.1f %.1f circle %.1f %.1f\n", x.box.x,
                  x.box.y, x.box.width, x.box.height, x.score, x.keypoints.at(0).x(),
                  x.keypoints.at(0).y(), x.keypoints.at(1).x(), x.keypoints.at(1).y());
      EXPECT_EQ(x.keypoints.size(), 4u);
      // A detection of the full-view person has its hips' midpoint (keypoint 0, mapped back
      // through the view unclipped) inside his true box.
      const Box& t = scene().truth[0];
      if (fishproj::box_iou(x.box, t) > 0.5) {
        const Eigen::Vector2d hip = x.keypoints.at(0);
        EXPECT_TRUE(hip.x() > t.x && hip.x() < t.x + t.width && hip.y() > t.y &&
                    hip.y() < t.y + t.height)
            << name << ": hip " << hip.transpose();
      }
    }
    if (v == DetectViews::kPinhole) {
      EXPECT_GT(iou[0], 0.5) << name;
      EXPECT_GT(iou[1], 0.5) << name;
    }
    if (v == DetectViews::kPanorama) {
      EXPECT_GT(iou[0], 0.5) << name;
    }
  }
}

/// The letterbox bands are BlazePoseDetectorOptions::pad_value: on the photo as one tile
/// (640 x 480 into 224 x 224, bands of 28 rows above and below) the best candidate's score
/// differs between mid grey (0) and black (-1), and the person is found with both (measured
/// 0.910 and 0.891; README, "Person detection through views"). A value outside the input's
/// range [-1, 1] is refused.
TEST(BlazePoseDetector, LetterboxBandsAreThePadValue) {
  REQUIRE_MODEL();
  fishproj::examples::BlazePoseDetectorOptions o;
  o.tile_scales = {1.0};
  std::vector<double> best;
  for (const double pad : {0.0, -1.0}) {
    o.pad_value = pad;
    const auto c = BlazePoseDetector(kModel, o).candidates(photo_rgb());
    ASSERT_FALSE(c.empty()) << pad;
    best.push_back(c.front().score);
  }
  std::printf("best score with grey bands %.4f, black %.4f\n", best[0], best[1]);
  EXPECT_GT(std::min(best[0], best[1]), 0.8);
  EXPECT_GT(std::abs(best[0] - best[1]), 1e-3);
  o.pad_value = 1.5;
  EXPECT_THROW(BlazePoseDetector(kModel, o), std::invalid_argument);
}

/// A missing model names the set-up script; a file that is not ONNX fails with OpenCV's
/// reason; images that are empty or not 8-bit RGB are rejected.
TEST(BlazePoseDetector, BadModelAndBadImages) {
  try {
    BlazePoseDetector d("/nonexistent/blazepose_detector.onnx");
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("scripts/setup_models.sh"), std::string::npos) << e.what();
  }
  const std::string junk = std::string(FISHPROJ_TEST_OUTPUT_DIR) + "/not_a_model.onnx";
  std::ofstream(junk) << "this is not an ONNX model";
  EXPECT_THROW(BlazePoseDetector{junk}, std::runtime_error);
  EXPECT_THROW(OnnxDetector{junk}, std::runtime_error);
  EXPECT_THROW(OnnxDetector{"/nonexistent/model.onnx"}, std::runtime_error);
  // The tiny ONNX detector loads as BlazePose but its outputs are not BlazePose's.
  const BlazePoseDetector wrong(FISHPROJ_TINY_DETECTOR);
  EXPECT_THROW(wrong.detect(cv::Mat(64, 64, CV_8UC3, cv::Scalar(9, 9, 9))), std::runtime_error);
  REQUIRE_MODEL();
  EXPECT_THROW(blazepose().detect(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(blazepose().detect(cv::Mat(100, 100, CV_8UC1)), std::invalid_argument);
  EXPECT_THROW(blazepose().detect(cv::Mat(100, 100, CV_32FC3)), std::invalid_argument);
  // Nobody in a black image (every tile skipped) or a grey one.
  EXPECT_TRUE(blazepose().detect(cv::Mat(300, 700, CV_8UC3, cv::Scalar(0, 0, 0))).empty());
  EXPECT_TRUE(blazepose().detect(cv::Mat(300, 200, CV_8UC3, cv::Scalar(128, 128, 128))).empty());
}

// --- the user-given ONNX detector -----------------------------------------------------------

/// The tiny model (make_tiny_detector.py): rows (cx, cy, w, h, objectness, class 0, class 1) in
/// its 64 x 64 input; the objectness of rows 0 and 1 adds 0.9 and 0.8 times the input's mean
/// red. A 128 x 64 red image is letterboxed at scale 0.5 into rows 16 .. 47, the bands grey
/// (114), so the mean red is (255 + 114) / 2 / 255.
TEST(OnnxDetector, DecodesTheDocumentedLayout) {
  OnnxDetectorOptions o;
  o.input_width = o.input_height = 64;
  o.class_index = 1;
  const OnnxDetector det(FISHPROJ_TINY_DETECTOR, o);
  const cv::Mat red(64, 128, CV_8UC3, cv::Scalar(255, 0, 0));
  const double mean_red = (255.0 + 114.0) / 2 / 255.0;
  const auto d = det.detect(red);
  // Rows 0 and 1 (IoU 0.79) pass 0.25 and merge into row 0; row 2 scores 0.6 x 0.1.
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NEAR(d[0].score, 0.9 * mean_red * 0.95, 1e-4);
  // Row 0: centre (32, 32), size 16 x 24 input pixels (edge at 0) -> image centre (64, 32),
  // 32 x 48 -> edges 48 .. 80, 8 .. 56 -> pixel-centre box (47.5, 7.5, 32, 48).
  EXPECT_NEAR(d[0].box.x, 47.5, 1e-4);
  EXPECT_NEAR(d[0].box.y, 7.5, 1e-4);
  EXPECT_NEAR(d[0].box.width, 32, 1e-4);
  EXPECT_NEAR(d[0].box.height, 48, 1e-4);
  // A black image: row 0 scores 0.9 x 114 / 2 / 255 x 0.95 = 0.19 < 0.25: nobody.
  EXPECT_TRUE(det.detect(cv::Mat(64, 128, CV_8UC3, cv::Scalar(0, 0, 0))).empty());
  // Class 0: row 2 alone (0.6 x 0.9), centre (10, 40) size 8 x 12 -> image edges
  // 12 .. 28, 36 .. 60.
  o.class_index = 0;
  const auto d0 = OnnxDetector(FISHPROJ_TINY_DETECTOR, o).detect(red);
  ASSERT_EQ(d0.size(), 1u);
  EXPECT_NEAR(d0[0].score, 0.54, 1e-6);
  EXPECT_NEAR(d0[0].box.x, 11.5, 1e-4);
  EXPECT_NEAR(d0[0].box.y, 35.5, 1e-4);
  EXPECT_NEAR(d0[0].box.width, 16, 1e-4);
  EXPECT_NEAR(d0[0].box.height, 24, 1e-4);
  // The objectness alone (class -1) and a lower threshold: rows 0 and 2 after suppression.
  o.class_index = -1;
  o.min_score = 0.5;
  const auto d1 = OnnxDetector(FISHPROJ_TINY_DETECTOR, o).detect(red);
  ASSERT_EQ(d1.size(), 2u);
  EXPECT_NEAR(d1[0].score, 0.9 * mean_red, 1e-4);
  EXPECT_NEAR(d1[1].score, 0.6, 1e-6);
  // The default input size (640) does not fit the model: a clear error, not OpenCV's alone.
  EXPECT_THROW(OnnxDetector(FISHPROJ_TINY_DETECTOR).detect(red), std::runtime_error);
  // A class the rows do not have, and bad images.
  o.class_index = 5;
  EXPECT_THROW(OnnxDetector(FISHPROJ_TINY_DETECTOR, o).detect(red), std::runtime_error);
  EXPECT_THROW(det.detect(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(det.detect(cv::Mat(10, 10, CV_8UC4)), std::invalid_argument);
  o.class_index = -1;
  o.objectness = Objectness::kNo;
  EXPECT_THROW(OnnxDetector(FISHPROJ_TINY_DETECTOR, o), std::invalid_argument);
}

/// YOLOv8's layout (make_tiny_detector.py --layout v8): output [1, 6, 8], rows (cx, cy, w, h,
/// class 0, class 1) stored as columns, no objectness. With the default options (objectness
/// from the layout) row 0 is the person, scored by its class alone; read as YOLOv5's rows
/// (objectness, then the classes) nobody would be found.
TEST(OnnxDetector, DecodesYolov8RowsWithoutObjectness) {
  OnnxDetectorOptions o;
  o.input_width = o.input_height = 64;
  const cv::Mat red(64, 128, CV_8UC3, cv::Scalar(255, 0, 0));
  const auto d = OnnxDetector(FISHPROJ_TINY_DETECTOR_V8, o).detect(red);
  // Row 0 (class 0: 0.9) and row 2 (0.6, IoU 0.79 with it) merge into row 0; row 1 has 0.2.
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NEAR(d[0].score, 0.9, 1e-6);
  EXPECT_NEAR(d[0].box.x, 47.5, 1e-4);  // as the YOLOv5 model's row 0 above
  EXPECT_NEAR(d[0].box.y, 7.5, 1e-4);
  EXPECT_NEAR(d[0].box.width, 32, 1e-4);
  EXPECT_NEAR(d[0].box.height, 48, 1e-4);
  o.class_index = 1;  // row 1 alone (0.7): centre (10, 40), 8 x 12 -> edges 12 .. 28, 36 .. 60
  const auto d1 = OnnxDetector(FISHPROJ_TINY_DETECTOR_V8, o).detect(red);
  ASSERT_EQ(d1.size(), 1u);
  EXPECT_NEAR(d1[0].score, 0.7, 1e-6);
  EXPECT_NEAR(d1[0].box.x, 11.5, 1e-4);
  EXPECT_NEAR(d1[0].box.height, 24, 1e-4);
  // Forced objectness reads class 0 as the objectness and class 1 as class 0: row 0 scores
  // 0.9 x 0.1, row 1 0.2 x 0.7, nobody passes 0.25.
  o.class_index = 0;
  o.objectness = Objectness::kYes;
  EXPECT_TRUE(OnnxDetector(FISHPROJ_TINY_DETECTOR_V8, o).detect(red).empty());
  // The objectness alone where the layout has none, and a class the rows do not have.
  o.objectness = Objectness::kAuto;
  o.class_index = -1;
  EXPECT_THROW(OnnxDetector(FISHPROJ_TINY_DETECTOR_V8, o).detect(red), std::runtime_error);
  o.class_index = 2;
  EXPECT_THROW(OnnxDetector(FISHPROJ_TINY_DETECTOR_V8, o).detect(red), std::runtime_error);
}

/// The layout of real exports' shapes: YOLOv5s at 640 ([1, 25200, 85]: objectness), YOLOv8n at
/// 640 ([1, 84, 8400]: none), a YOLOv8 output transposed to rows last (objectness must then be
/// given as no); a square output is refused, naming both layouts.
TEST(OnnxDetector, LayoutFromTheOutputShape) {
  const OnnxDetectorOptions o;
  const auto v5 = OnnxDetector::layout(25200, 85, o);
  EXPECT_TRUE(v5.rows_last);
  EXPECT_TRUE(v5.objectness);
  EXPECT_EQ(v5.n, 25200);
  EXPECT_EQ(v5.k, 85);
  const auto v8 = OnnxDetector::layout(84, 8400, o);
  EXPECT_FALSE(v8.rows_last);
  EXPECT_FALSE(v8.objectness);
  EXPECT_EQ(v8.n, 8400);
  EXPECT_EQ(v8.k, 84);
  OnnxDetectorOptions no = o;
  no.objectness = Objectness::kNo;
  const auto transposed = OnnxDetector::layout(8400, 84, no);
  EXPECT_TRUE(transposed.rows_last);
  EXPECT_FALSE(transposed.objectness);
  EXPECT_NE(runtime_error_of([&] { OnnxDetector::layout(85, 85, o); }).find("is square"),
            std::string::npos);
  // The square model itself fails with that message.
  OnnxDetectorOptions tiny;
  tiny.input_width = tiny.input_height = 64;
  const OnnxDetector square(FISHPROJ_TINY_DETECTOR_SQUARE, tiny);
  const std::string e =
      runtime_error_of([&] { square.detect(cv::Mat(64, 64, CV_8UC3, cv::Scalar(9, 9, 9))); });
  EXPECT_NE(e.find("[1, 7, 7] is square"), std::string::npos) << e;
}

/// The letterbox maps pixel centres both ways: the image's corner pixels land where
/// cv::resize puts them, and to_image() inverts it.
TEST(OnnxDetector, LetterboxMapsPixelCentres) {
  const cv::Mat img(480, 640, CV_8UC3, cv::Scalar(1, 2, 3));
  const auto lb = fishproj::examples::letterbox(img, 224, 224, cv::Scalar(0, 0, 0));
  EXPECT_EQ(lb.input.cols, 224);
  EXPECT_EQ(lb.input.rows, 224);
  EXPECT_NEAR(lb.scale_x, 0.35, 1e-12);
  EXPECT_NEAR(lb.scale_y, 168.0 / 480, 1e-12);
  // The image's edges (-0.5 and 639.5) -> the input's -0.5 and 223.5; rows 27.5 .. 195.5.
  EXPECT_NEAR(lb.scale_x * -0.5 + lb.offset_x, -0.5, 1e-12);
  EXPECT_NEAR(lb.scale_x * 639.5 + lb.offset_x, 223.5, 1e-12);
  EXPECT_NEAR(lb.scale_y * -0.5 + lb.offset_y, 27.5, 1e-12);
  EXPECT_NEAR(lb.scale_y * 479.5 + lb.offset_y, 195.5, 1e-12);
  const Eigen::Vector2d p(123.25, 321.5);
  EXPECT_NEAR((lb.to_image(Eigen::Vector2d(lb.scale_x * p.x() + lb.offset_x,
                                           lb.scale_y * p.y() + lb.offset_y)) -
               p)
                  .norm(),
              0, 1e-12);
  EXPECT_EQ(lb.input.at<cv::Vec3b>(100, 100), cv::Vec3b(1, 2, 3));
  EXPECT_EQ(lb.input.at<cv::Vec3b>(10, 100), cv::Vec3b(0, 0, 0));
}

// --- any orientation, one detection per person ------------------------------------------------

namespace sample = fishproj::examples::sample;

/// A ceiling camera (the mv_5p1mp_185 lens on a sensor of half the size, looking straight
/// down) sees the photo's full-view person at 8 rolls in one image: 45 deg off the axis at 0,
/// 45, ..., 315 deg around it, heads away from the centre. Through the panorama with the
/// world's up known (--up 0,0,-1), at 150 px per radian, BlazePose's detector finds each of
/// them exactly once (a detection whose box centre lies within 12 deg of the person's; measured:
/// 8 of 8 and one more box), each with the keypoints of an aligned crop.
TEST(BlazePoseDetector, CeilingCameraAtEightRolls) {
  REQUIRE_MODEL();
  const sample::Lens ceiling = sample::scaled(sample::ceiling_lens(), 0.5);
  const auto rotations = sample::ceiling_ring(8, 45);
  const cv::Mat photo = photo_rgb();
  const auto image =
      sample::render_people(fishproj::interop::view<const std::uint8_t>(photo), ceiling, rotations);
  DetectOptions o;
  o.views = DetectViews::kPanorama;
  o.view.up = sample::ceiling_up();
  o.view.pixels_per_radian = 150;
  const auto t0 = std::chrono::steady_clock::now();
  const auto found = fishproj::examples::detect_fisheye(
      blazepose(), fishproj::interop::to_mat(image.view()), ceiling.camera, o);
  std::printf(
      "ceiling, 8 rolls: %zu detections in %.0f ms\n", found.size(),
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  std::vector<int> count(rotations.size(), 0);
  for (const Detection& d : found) {
    EXPECT_TRUE(d.roi.has_value());
    Eigen::Vector3d c;
    ASSERT_TRUE(ceiling.camera.unproject(d.box.center(), c));
    for (std::size_t k = 0; k < rotations.size(); ++k) {
      const Box truth = sample::fisheye_box_in(ceiling, sample::full_view_box(), rotations[k]);
      Eigen::Vector3d t;
      ASSERT_TRUE(ceiling.camera.unproject(truth.center(), t));
      if (fishproj::angle_between(c, t) < 12 * M_PI / 180) ++count[k];
    }
  }
  for (std::size_t k = 0; k < count.size(); ++k) {
    EXPECT_EQ(count[k], 1) << "the person at " << 45 * k << " deg around the axis";
  }
}

/// The overlap scene: the full-view person of the fisheye scene (66 deg off the axis) lies
/// whole in two or more pinhole views (90 deg, at 300 px per radian); BlazePose's detector
/// finds him in each of them, and merging (fishproj/warp/merge.hpp, the boxes at 0.5) leaves
/// one detection of him. The close-up, whole in no view, is not counted.
TEST(BlazePoseDetector, OnePersonInTheOverlapOfViews) {
  REQUIRE_MODEL();
  DetectOptions o = detect_options(DetectViews::kPinhole);
  o.view.up = Eigen::Vector3d(0, -1, 0);
  const auto views = fishproj::examples::detection_views(lens().camera(), image_size(), o);
  const Box truth = scene().truth[0];
  std::vector<fishproj::CropCamera<double>> holding;
  for (const auto& v : views) {
    bool whole = true;
    for (const Eigen::Vector2d& p : truth.corners()) {
      Eigen::Vector2d q;
      whole = whole && fishproj::input_to_crop(v, lens().camera(), p, q) && q.x() >= -0.5 &&
              q.y() >= -0.5 && q.x() <= v.width - 0.5 && q.y() <= v.height - 0.5;
    }
    if (whole) holding.push_back(v);
  }
  ASSERT_GE(holding.size(), 2u);
  const auto merged =
      fishproj::examples::detect_fisheye(blazepose(), scene().fisheye, lens().camera(), holding, o);
  // The same views one at a time: each finds him (IoU > 0.5 with his box).
  int raw = 0;
  for (const auto& v : holding) {
    const auto one =
        fishproj::examples::detect_fisheye(blazepose(), scene().fisheye, lens().camera(), {v}, o);
    raw += int(std::count_if(one.begin(), one.end(), [&](const Detection& d) {
      return fishproj::box_iou(d.box, truth) > 0.5;
    }));
  }
  const auto him = std::count_if(merged.begin(), merged.end(), [&](const Detection& d) {
    return fishproj::box_iou(d.box, truth) > 0.5 || fishproj::box_ios(d.box, truth) > 0.8;
  });
  std::printf("overlap: %zu views hold him whole, %d detections of him in them, %ld merged\n",
              holding.size(), raw, long(him));
  EXPECT_GE(raw, 2);
  EXPECT_EQ(him, 1);
}

}  // namespace
