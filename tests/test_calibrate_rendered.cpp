// Target calibration end to end: chessboard images rendered through a DS lens by the library
// itself, corners detected with OpenCV, the lens calibrated from them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fishproj/calib/calibrate.hpp>
#include <random>
#include <vector>

#include "lenses.hpp"
#include "render_board.hpp"

namespace {

using namespace fishproj;

const examples::Board kBoard{6, 9, 0.04};

/// Mean distance between detected and true corners, in whichever of the two orders the
/// detector chose (the board is symmetric under a 180 degree turn).
double mean_detection_error(const std::vector<Eigen::Vector2d>& found,
                            const std::vector<Eigen::Vector2d>& truth) {
  double forward = 0, backward = 0;
  for (std::size_t i = 0; i < found.size(); ++i) {
    forward += (found[i] - truth[i]).norm();
    backward += (found[i] - truth[truth.size() - 1 - i]).norm();
  }
  return std::min(forward, backward) / double(found.size());
}

TEST(RenderBoard, TextureAndImageCircle) {
  const auto& lens = examples::lens("tumvi_512_cam0");
  const auto camera = lens.camera();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();  // facing the camera, 0.4 m away
  T.translation() = Eigen::Vector3d(0, 0, 0.4) - kBoard.centre();
  examples::RenderOptions o;
  o.blur_sigma = 0;
  o.noise_sigma = 0;
  o.max_angle_deg = 97.5;
  const cv::Mat image = examples::render_board(camera, lens.width, lens.height, kBoard, T, o);
  ASSERT_EQ(image.rows, lens.height);
  ASSERT_EQ(image.cols, lens.width);
  auto level_at = [&](const Eigen::Vector3d& board_point) {
    Eigen::Vector2d uv;
    EXPECT_TRUE(camera.project(T * board_point, uv));
    return int(image.at<std::uint8_t>(int(std::lround(uv.y())), int(std::lround(uv.x()))));
  };
  const double sq = kBoard.square;
  EXPECT_EQ(level_at({-0.5 * sq, -0.5 * sq, 0}), 25);  // the corner square (-1, -1) is black
  EXPECT_EQ(level_at({0.5 * sq, -0.5 * sq, 0}), 225);  // its neighbour white
  EXPECT_EQ(level_at({2.5 * sq, 3.5 * sq, 0}), 225);   // (2, 3): odd
  EXPECT_EQ(level_at({3.5 * sq, 3.5 * sq, 0}), 25);    // (3, 3): even
  EXPECT_EQ(level_at({-1.5 * sq, 2.0 * sq, 0}), 225);  // the white margin
  EXPECT_EQ(level_at({-3.0 * sq, 2.0 * sq, 0}), 120);  // beyond the sheet: background
  EXPECT_EQ(image.at<std::uint8_t>(2, 2), 0);          // the image corner is outside 195 deg
}

TEST(CalibrateRendered, DoubleSphereFromDetectedCorners) {
  // Twelve 512x512 views through TUM-VI's 195 degree lens; boards large enough (70 to 110
  // degrees) for the detector, a third of them oblique near the edge.
  const auto& lens = examples::lens("tumvi_512_cam0");
  const auto camera = lens.camera();
  examples::PoseSampling sampling;
  sampling.num_views = 12;
  sampling.max_angle_deg = lens.approx_fov_deg / 2;
  sampling.oblique_share = 0.3;
  sampling.outline_squares = 2.2;  // the outer squares and the white margin in view
  sampling.margin_px = 3;
  sampling.min_size_deg = 70;
  sampling.max_size_deg = 110;
  sampling.seed = 11;
  const auto poses =
      examples::random_board_poses(camera, lens.width, lens.height, kBoard, sampling);

  std::vector<CalibrationView> views;
  std::mt19937 rng(0);
  double detection_error = 0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    examples::RenderOptions o;
    o.max_angle_deg = lens.approx_fov_deg / 2;
    o.seed = std::uint32_t(100 + i);
    const cv::Mat image =
        examples::render_board(camera, lens.width, lens.height, kBoard, poses[i], o);
    // SB refined by a 5x5 cornerSubPix, the option these bounds were measured with: on sharp
    // 512x512 images it is the most accurate (the README's corner table; fishproj_calibrate's
    // default, best over all sizes and blur levels, is tested in test_corners.cpp).
    const auto corners = examples::detect_corners(image, kBoard, {"sb", 2, false});
    if (corners.empty()) continue;  // the detector gives up on some edge views
    ASSERT_EQ(corners.size(), kBoard.points().size());
    detection_error += mean_detection_error(
        corners, examples::project_corners(camera, kBoard, poses[i], 0.0, rng));
    views.push_back({kBoard.points(), corners});
  }
  ASSERT_GE(views.size(), 9u);
  // The renderer and the detector agree to a tenth of a pixel (measured: 0.06).
  EXPECT_LT(detection_error / double(views.size()), 0.1);

  const CalibrationResult r = calibrate<DoubleSphere>(lens.width, lens.height, views);
  const double fx_rel = r.params[0] / lens.ds[0] - 1, fy_rel = r.params[1] / lens.ds[1] - 1;
  const double dcx = r.params[2] - lens.ds[2], dcy = r.params[3] - lens.ds[3];
  const double dxi = r.params[4] - lens.ds[4], dalpha = r.params[5] - lens.ds[5];
  std::printf(
      "rms %.4f px; fx %+.4f %%, fy %+.4f %%, cx %+.3f px, cy %+.3f px, xi %+.5f, "
      "alpha %+.5f\n",
      r.rms_px, 100 * fx_rel, 100 * fy_rel, dcx, dcy, dxi, dalpha);
  // Measured (g++ 12 and clang 14, OpenCV 4.6): rms 0.070 px; fx +0.0007 %, fy +0.0017 %,
  // cx +0.028 px, cy +0.014 px, xi +1.1e-4, alpha -0.6e-4. The data are the same every run (fixed
  // seeds), so the bounds are the measured errors with room for another compiler's or OpenCV's
  // rounding of the rendering and the detection: 0.1 px RMS (the detector's own corner error is
  // 0.06 px), fx and fy within 0.01 %, cx and cy within 0.1 px, xi and alpha within 1e-3. A
  // biased detector or a wrong model misses them by far: cornerSubPix with a fixed window, on a
  // strongly curved 1920x1200 board, moved fx by 0.7 %.
  EXPECT_LT(r.rms_px, 0.1);
  EXPECT_LT(std::abs(fx_rel), 1e-4);
  EXPECT_LT(std::abs(fy_rel), 1e-4);
  EXPECT_LT(std::abs(dcx), 0.1);
  EXPECT_LT(std::abs(dcy), 0.1);
  EXPECT_LT(std::abs(dxi), 1e-3);
  EXPECT_LT(std::abs(dalpha), 1e-3);
}

}  // namespace
