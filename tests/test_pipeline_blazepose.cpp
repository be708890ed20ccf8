// The pipeline with the real network: BlazePose (models/blazepose_full.onnx from
// scripts/setup_models.sh) through OpenCV DNN on opencv-doc's basketball1.png and on the sample
// fisheye image made from it. These tests establish BlazePose's conventions (the 2D output's
// pixel scale, the world landmarks' axes and unit) from the network's own outputs, run the
// pipeline end to end on the sample, and run the consistency experiment's assertions.
//
// Where the models have not been made, the tests fail with the command that makes them (they do
// not skip: the test suite runs set-up first).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fishproj/interop/opencv.hpp>
#include <fishproj/io/formats.hpp>
#include <memory>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "blazepose_detector.hpp"
#include "consistency.hpp"
#include "crop_network.hpp"
#include "pose_output.hpp"
#include "sample.hpp"

namespace fishproj {
namespace {

namespace sample = examples::sample;
using examples::BlazePoseNetwork;

cv::Mat read_rgb(const std::string& path) {
  const cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
  if (bgr.empty()) return {};
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

class BlazePoseTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cv::setNumThreads(1);
    const std::string path = std::string(FISHPROJ_MODEL_DIR) + "/blazepose_full.onnx";
    ASSERT_TRUE(std::filesystem::exists(path))
        << path << " is missing: make it with bash scripts/setup_models.sh";
    net_ = std::make_unique<BlazePoseNetwork>(FISHPROJ_MODEL_DIR, "full");
    photo_ = read_rgb(sample::kPhotoPath);
    ASSERT_FALSE(photo_.empty()) << sample::kPhotoPath << " (Debian's opencv-doc) is missing";
  }
  static void TearDownTestSuite() { net_.reset(); }
  void SetUp() override {
    if (!net_ || photo_.empty()) GTEST_FAIL() << "set-up failed (see above)";
  }
  static ImageView<const std::uint8_t> photo() { return interop::view<const std::uint8_t>(photo_); }

  static std::unique_ptr<BlazePoseNetwork> net_;
  static cv::Mat photo_;
};
std::unique_ptr<BlazePoseNetwork> BlazePoseTest::net_;
cv::Mat BlazePoseTest::photo_;

// Mean distance (crop pixels) between the crop-camera projection of the solved, unfused joints
// P_j + t and the network's own 2D joints, for the offsets `offsets` (crop axes, mm).
double reprojection_error(const PersonEstimate& e, const Eigen::Matrix3Xd& offsets) {
  PoseOptions o;
  o.fusion_3d_weight = 1;  // P_j + t itself, not pulled onto the rays
  const auto pose = solve_absolute_pose(e.crop, e.prediction.uv_crop, offsets, o);
  if (!pose.ok()) return 1e9;
  const Eigen::Matrix3Xd in_crop = e.crop.R_crop_cam * pose.joints;
  double sum = 0;
  for (Eigen::Index j = 0; j < in_crop.cols(); ++j) {
    Eigen::Vector2d q;
    if (!e.crop.camera.project(Eigen::Vector3d(in_crop.col(j)), q)) return 1e9;
    sum += (q - e.prediction.uv_crop.col(j)).norm();
  }
  return sum / double(in_crop.cols());
}

TEST_F(BlazePoseTest, ConventionsFromTheNetworksOwnOutputs) {
  const PersonEstimate e = examples::consistency::reference(*net_, photo());
  // A person in full view: the presence score is high (on a chessboard it is low, below). That
  // it is a probability, not a logit, is the graph's own: it ends in a sigmoid
  // (tests/python/test_converter.py reads that off the TFLite graph).
  EXPECT_GT(e.prediction.presence, 0.9);
  // The 2D joints, read as crop pixels (edge at 0 in the model, minus half a pixel), carried
  // into the photo, lie in the person's box (grown by 3 % of its height: the shoes' landmarks
  // sit on its lower edge, which the photo's border cuts).
  Box grown = sample::full_view_box();
  const double g = 0.03 * grown.height;
  grown = Box{grown.x - g, grown.y - g, grown.width + 2 * g, grown.height + 2 * g};
  EXPECT_TRUE(examples::consistency::inside(e.uv_input, grown)) << e.uv_input;

  // The world landmarks are metric (metres, read here as mm after * 1000) in the crop camera's
  // axes: the solved absolute pose projected back through the crop camera lands on the network's
  // own 2D joints. The bound, 4 crop pixels (1.6 % of the crop), is the disagreement of two
  // separately trained heads on a real photo; every other reading of the axes is far worse.
  const Eigen::Matrix3Xd& P = e.prediction.offsets_mm;
  const double err = reprojection_error(e, P);
  EXPECT_LT(err, 4.0);
  for (int axis = 0; axis < 2; ++axis) {
    Eigen::Matrix3Xd flipped = P;
    flipped.row(axis) *= -1;
    // A flipped x or y mirrors the skeleton in 2D: it at least doubles the error.
    EXPECT_GT(reprojection_error(e, flipped), 2 * err) << "axis " << axis;
  }
  // z points away from the camera: the person faces it, so the nose is nearer than the ears
  // (by about half a head's depth; measured: 95 mm). Flipping z changes only
  // the perspective of near and far joints, too little to read the sign off the reprojection.
  const double ears_z = 0.5 * (P(2, 7) + P(2, 8));
  std::printf("nose %.0f mm nearer than the ears\n", ears_z - P(2, 0));
  EXPECT_GT(ears_z - P(2, 0), 50.0);
  // The unit: the person is 1.55-1.95 m tall, so nose to heels spans 1.3-1.8 m.
  const double height = 0.5 * ((P.col(29) + P.col(30)) - 2 * P.col(0)).norm();
  EXPECT_GT(height, 1300);
  EXPECT_LT(height, 1800);
  // The root (the hips' midpoint in BlazePose's world landmarks) is where the solve put the
  // reference point: the hips' offsets average to about 0 (within 2 cm).
  EXPECT_LT((0.5 * (P.col(23) + P.col(24))).norm(), 20.0);
  // The distance: the person is 40 degrees tall in a 60-degree photo of a room: 1.5-5 m.
  EXPECT_GT(e.root_mm().z(), 1500);
  EXPECT_LT(e.root_mm().z(), 5000);
}

TEST_F(BlazePoseTest, NoPersonOnAChessboard) {
  const cv::Mat board = read_rgb("/usr/share/doc/opencv-doc/examples/data/chessboard.png");
  ASSERT_FALSE(board.empty());
  cv::Mat crop;
  cv::resize(board, crop, cv::Size(256, 256), 0, 0, cv::INTER_AREA);
  const CropPrediction p = net_->predict(interop::view<const std::uint8_t>(crop));
  EXPECT_LT(p.presence, 0.5);
}

TEST_F(BlazePoseTest, EndToEndOnTheSample) {
  const Image<std::uint8_t> fish = sample::render_fisheye(photo(), sample::sample_rotation());
  const auto boxes = examples::read_boxes(FISHPROJ_SOURCE_DIR "/examples/data/sample/boxes.json");
  ASSERT_EQ(boxes.size(), 2u);
  const auto calib =
      io::read_calibration(FISHPROJ_SOURCE_DIR "/examples/data/sample/camera.json").front();
  std::vector<PersonEstimate> people;
  // The committed camera file is the sample's lens.
  EXPECT_EQ(calib.camera.params(), sample::fisheye_camera().params());
  const DoubleSphere<double> lens = sample::fisheye_camera();
  for (const Box& b : boxes) people.push_back(estimate_person(*net_, lens, fish.view(), b));
  // The committed boxes follow from the photo's through the sample's rotation (to the 0.1 px
  // they are rounded to).
  const Box full = sample::fisheye_box(sample::full_view_box(), sample::sample_rotation());
  EXPECT_NEAR(boxes[0].x, full.x, 0.051);
  EXPECT_NEAR(boxes[0].height, full.height, 0.051);
  for (const auto& p : people) {
    EXPECT_GT(p.prediction.presence, 0.5);
    EXPECT_TRUE(p.pose.ok());
  }
  // The full-view person: the same person as in the photo, so 1.5-5 m away.
  EXPECT_GT(people[0].root_mm().norm(), 1500);
  EXPECT_LT(people[0].root_mm().norm(), 5000);

  const nlohmann::json doc =
      examples::poses_json("sample.png", calib, net_->name(), net_->joint_names(), people);
  EXPECT_EQ(doc["network"], "blazepose_full");
  EXPECT_EQ(doc["camera"]["model"], "ds");
  EXPECT_EQ(doc["camera"]["width"], 1920);
  EXPECT_EQ(doc["camera"]["params"].size(), 6u);
  ASSERT_EQ(doc["people"].size(), 2u);
  for (const auto& person : doc["people"]) {
    for (const char* key : {"box", "projection", "mbba_deg", "presence", "root_mm", "joints"}) {
      EXPECT_TRUE(person.contains(key)) << key;
    }
    ASSERT_EQ(person["joints"].size(), 33u);
    EXPECT_EQ(person["joints"][0]["name"], "nose");
    EXPECT_EQ(person["joints"][32]["name"], "right_foot_index");
    for (const auto& joint : person["joints"]) {
      EXPECT_EQ(joint["uv"].size(), 2u);
      EXPECT_EQ(joint["xyz_mm"].size(), 3u);
      EXPECT_TRUE(joint["confidence"].is_number());
    }
  }
}

TEST_F(BlazePoseTest, ConsistencyWithThePhoto) {
  namespace consistency = examples::consistency;
  const PersonEstimate ref = consistency::reference(*net_, photo());
  for (const double angle : {0.0, 30.0, 60.0, 75.0, sample::widest_angle_deg()}) {
    const auto rows = consistency::run_angle(*net_, photo(), ref, angle);
    for (const auto& row : rows) {
      SCOPED_TRACE(row.method + " at " + std::to_string(angle) + " deg");
      // At every angle the result, rotated back into the photo, reprojects into the person's
      // box: the geometry carries the person to where the photo shows it, whatever the crop.
      // The reference's own 2D joints lie inside the box; a result's differ from them by the
      // network's answer to another resampling of the person (3.6-4.4 photo px on average, the
      // farthest joint 12 px outside the box, 3 % of its height, measured): the box grown by 5 %
      // of its height on every side.
      EXPECT_LT(row.outside_px, 0.05 * sample::full_view_box().height);
      if (angle <= 30.0) {
        // Near the axis every crop shows the person almost as the photo's PH crop does (the
        // lens squeezes the edges of a 40-degree person by a few percent at most), so the
        // network's answer changes only by its sensitivity to the resampling: bounds of 40 mm
        // (relative), 150 mm (absolute: depth is the least certain) and 6 photo pixels.
        EXPECT_LT(row.mpjpe, 40.0);
        EXPECT_LT(row.a_mpjpe, 150.0);
        EXPECT_LT(row.error_2d, 6.0);
      }
    }
  }
}

/// The ceiling sample: its committed camera is the mv_5p1mp_185 lens, its committed boxes follow
/// from the photo's through the sample's rotation (to the 0.1 px they are rounded to), and the
/// pipeline on them with the world's up of a camera looking straight down sees a person in each
/// (presence > 0.5) 1.5-5 m away (the photo's people, 40 deg tall at 60 deg of field of view).
TEST_F(BlazePoseTest, CeilingSample) {
  const auto calib =
      io::read_calibration(FISHPROJ_SOURCE_DIR "/examples/data/sample/ceiling_camera.json").front();
  const sample::Lens lens = sample::ceiling_lens();
  EXPECT_EQ(calib.camera.params(), lens.camera.params());
  EXPECT_EQ(calib.width, lens.size.x());
  const auto boxes =
      examples::read_boxes(FISHPROJ_SOURCE_DIR "/examples/data/sample/ceiling_boxes.json");
  ASSERT_EQ(boxes.size(), 2u);
  const Box photo_boxes[] = {sample::ceiling_left_box(), sample::ceiling_right_box()};
  for (std::size_t i = 0; i < 2; ++i) {
    const Box b = sample::fisheye_box_in(lens, photo_boxes[i], sample::ceiling_rotation());
    EXPECT_NEAR(boxes[i].x, b.x, 0.051);
    EXPECT_NEAR(boxes[i].y, b.y, 0.051);
    EXPECT_NEAR(boxes[i].width, b.width, 0.051);
    EXPECT_NEAR(boxes[i].height, b.height, 0.051);
  }
  const cv::Mat photo2 = read_rgb(sample::kCeilingPhotoPath);
  ASSERT_FALSE(photo2.empty());
  const auto fish = sample::render_into(interop::view<const std::uint8_t>(photo2), lens,
                                        sample::ceiling_rotation());
  struct Upright {
    BlazePoseNetwork& net;
    CropOptions crop_options() const {
      CropOptions o = net.crop_options();
      o.up = sample::ceiling_up();
      return o;
    }
    CropPrediction predict(const ImageView<const std::uint8_t>& c) { return net.predict(c); }
  } upright{*net_};
  for (const Box& b : boxes) {
    const PersonEstimate e = estimate_person(upright, lens.camera, fish.view(), b);
    EXPECT_GT(e.prediction.presence, 0.5);
    EXPECT_GT(e.root_mm().norm(), 1500);
    EXPECT_LT(e.root_mm().norm(), 5000);
  }
}

/// The rolled experiment at one of its configurations (60 deg off the axis, rolled 90 deg, DS
/// crops, no jitter; the whole table is fishproj_make_sample --rolled): the box crop with the
/// image's up shows the person lying and the network fails (measured: 381 mm MPJPE); the box
/// crop with the world's up and the crop aligned to the detector's keypoints stand him up (19
/// and 31 mm): below 60 mm, and the image-up crop above 150 mm.
TEST_F(BlazePoseTest, RolledPersonNeedsAnUprightCrop) {
  namespace consistency = examples::consistency;
  const PersonEstimate ref = consistency::reference(*net_, photo());
  const std::string model = std::string(FISHPROJ_MODEL_DIR) + "/blazepose_detector.onnx";
  const examples::BlazePoseDetector detector(model);
  const auto found = detector.detect(photo_);
  ASSERT_FALSE(found.empty());
  const sample::Lens lens = sample::ceiling_lens();
  const Eigen::Matrix3d R = consistency::rolled_rotation(60, 90);
  const auto fish = sample::render_into(photo(), lens, R);
  const Box box = sample::fisheye_box_in(lens, sample::full_view_box(), R);
  PersonOptions o;
  o.projection = Projection::kDoubleSphere;
  const auto error = [&](const PersonEstimate& e) {
    return consistency::mpjpe(R.transpose() * e.pose.joints, ref.pose.joints);
  };
  const double image_up = error(estimate_person(*net_, lens.camera, fish.view(), box, o));
  struct WorldUp {
    BlazePoseNetwork& net;
    Eigen::Vector3d up;
    CropOptions crop_options() const {
      CropOptions c = net.crop_options();
      c.up = up;
      return c;
    }
    CropPrediction predict(const ImageView<const std::uint8_t>& c) { return net.predict(c); }
  } world_up{*net_, R * Eigen::Vector3d(0, -1, 0)};
  const double upright = error(estimate_person(world_up, lens.camera, fish.view(), box, o));
  const auto roi = roi_from_rays(R * sample::photo_ray(found.front().keypoints[0]),
                                 R * sample::photo_ray(found.front().keypoints[1]));
  ASSERT_TRUE(roi.has_value());
  const double aligned =
      error(estimate_person(*net_, lens.camera, fish.view(), PersonRegion{box, roi}, o));
  std::printf("rolled 90 deg at 60 deg: image up %.1f, world up %.1f, aligned %.1f mm MPJPE\n",
              image_up, upright, aligned);
  EXPECT_GT(image_up, 150.0);
  EXPECT_LT(upright, 60.0);
  EXPECT_LT(aligned, 60.0);
}

}  // namespace
}  // namespace fishproj
