// Chessboard corner detection as fishproj_calibrate runs it by default (find_corners with its
// default options), end to end: on boards rendered through a known DS lens at 1920x1200 (with
// a strongly curved board whose SB corners are misplaced: caught, found by another detector),
// and on the 13 chessboard photos of a real camera that Debian's opencv-doc installs, against
// cv::fisheye::calibrate on the same corners.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fishproj/calib/calibrate.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <regex>
#include <string>
#include <vector>

#include "lenses.hpp"
#include "render_board.hpp"

namespace {

using namespace fishproj;
namespace fs = std::filesystem;

TEST(FindCorners, RejectsBadInput) {
  const examples::Board board{6, 9, 0.04};
  EXPECT_THROW(examples::find_corners(cv::Mat(), board), std::invalid_argument);
  EXPECT_THROW(examples::find_corners(cv::Mat(40, 40, CV_8UC3, cv::Scalar(0)), board),
               std::invalid_argument);
  examples::CornerOptions o;
  o.detector = "nonsense";
  EXPECT_THROW(examples::find_corners(cv::Mat(40, 40, CV_8U, cv::Scalar(0)), board, o),
               std::invalid_argument);
  // A flat image: no board, and the reason names the contrast.
  const auto none = examples::find_corners(cv::Mat(60, 80, CV_8U, cv::Scalar(128)), board);
  EXPECT_TRUE(none.corners.empty());
  EXPECT_NE(none.failure.find("contrast"), std::string::npos) << none.failure;
}

TEST(FindCorners, DefaultRecoversDoubleSphereAt1920x1200) {
  // Ten views through the 195 degree lens on a 1920x1200 sensor, drawn as the calibration
  // demo draws them (boards of 70 to 110 degrees, a third oblique near the edge).
  const auto& lens = examples::lens("mv_2p4mp_195");
  const auto camera = lens.camera();
  const examples::Board board{6, 9, 0.04};
  examples::PoseSampling sampling;
  sampling.num_views = 10;
  sampling.max_angle_deg = lens.approx_fov_deg / 2;
  sampling.oblique_share = 0.3;
  sampling.outline_squares = 2.2;
  sampling.margin_px = 3;
  sampling.min_size_deg = 70;
  sampling.max_size_deg = 110;
  sampling.seed = 11;
  const auto poses = examples::random_board_poses(camera, lens.width, lens.height, board, sampling);
  std::vector<CalibrationView> views;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    examples::RenderOptions o;
    o.max_angle_deg = lens.approx_fov_deg / 2;
    o.seed = std::uint32_t(100 + i);
    const auto found = examples::find_corners(
        examples::render_board(camera, lens.width, lens.height, board, poses[i], o), board);
    if (found.corners.empty()) continue;
    ASSERT_EQ(found.corners.size(), board.points().size());
    views.push_back({board.points(), found.corners});
  }
  ASSERT_GE(views.size(), 8u);

  // A strongly curved board at the right edge of the image (x up to 1836 px), on which SB with
  // CALIB_CB_ACCURACY misplaces corners: view 17 of another draw (seed 113, half the boards
  // oblique near the edge, as fishproj_corners draws them), found by searching such draws.
  sampling.num_views = 20;
  sampling.oblique_share = 0.5;
  sampling.seed = 113;
  const Eigen::Isometry3d curved =
      examples::random_board_poses(camera, lens.width, lens.height, board, sampling)[17];
  examples::RenderOptions o;
  o.max_angle_deg = lens.approx_fov_deg / 2;
  o.seed = 2170;
  const cv::Mat image = examples::render_board(camera, lens.width, lens.height, board, curved, o);
  std::mt19937 rng(0);
  const auto truth = examples::project_corners(camera, board, curved, 0.0, rng);
  auto errors = [&](const std::vector<Eigen::Vector2d>& found) {
    // Mean and largest distance to the truth in the detector's order or its 180 degree turn.
    double forward = 0, backward = 0;
    for (std::size_t i = 0; i < found.size(); ++i) {
      forward += (found[i] - truth[i]).norm();
      backward += (found[i] - truth[truth.size() - 1 - i]).norm();
    }
    const bool turned = backward < forward;
    double largest = 0;
    for (std::size_t i = 0; i < found.size(); ++i)
      largest = std::max(largest, (found[i] - truth[turned ? truth.size() - 1 - i : i]).norm());
    return std::make_pair(std::min(forward, backward) / double(found.size()), largest);
  };
  // SB with CALIB_CB_ACCURACY alone, refined as the default refines: corners far off.
  examples::CornerOptions unchecked;
  unchecked.fallback = false;
  unchecked.check = false;
  const auto sb = examples::find_corners(image, board, unchecked);
  ASSERT_EQ(sb.corners.size(), truth.size());
  const auto [sb_mean, sb_max] = errors(sb.corners);
  EXPECT_GT(sb_max, 5.0);
  // The default: SB's corners fail the checks, another detector finds the board.
  const auto found = examples::find_corners(image, board);
  ASSERT_EQ(found.corners.size(), truth.size()) << found.failure;
  ASSERT_FALSE(found.rejected.empty());
  EXPECT_EQ(found.rejected[0].rfind("sb-accuracy: ", 0), 0u) << found.rejected[0];
  EXPECT_NE(found.detector, "sb-accuracy");
  const auto [mean, largest] = errors(found.corners);
  EXPECT_LT(largest, 0.3);
  std::printf(
      "curved board: SB with CALIB_CB_ACCURACY %.3f px on average, up to %.2f px; "
      "rejected (%s); found by %s: %.3f px, up to %.3f px\n",
      sb_mean, sb_max, found.rejected[0].c_str(), found.detector.c_str(), mean, largest);

  std::vector<CalibrationView> with_bad = views;
  with_bad.push_back({board.points(), sb.corners});
  views.push_back({board.points(), found.corners});
  const CalibrationResult r = calibrate<DoubleSphere>(lens.width, lens.height, views);
  const CalibrationResult bad = calibrate<DoubleSphere>(lens.width, lens.height, with_bad);
  std::printf(
      "rendered 1920x1200, %zu views: RMS %.4f px, fx %.3f (truth %.3f), cx %.3f (%.3f),"
      " cy %.3f (%.3f); with SB's corners of the curved board: RMS %.4f px, fx %.3f, outlier "
      "views %zu\n",
      views.size(), r.rms_px, r.params[0], lens.ds[0], r.params[2], lens.ds[2], r.params[3],
      lens.ds[3], bad.rms_px, bad.params[0], bad.outlier_views.size());
  // The bounds: fx (and fy) within 0.1 % of the truth, the principal point within
  // 0.3 px; the former default (SB + a 5x5 cornerSubPix) missed fx by 0.7 %.
  EXPECT_NEAR(r.params[0], lens.ds[0], 0.001 * lens.ds[0]);
  EXPECT_NEAR(r.params[1], lens.ds[1], 0.001 * lens.ds[1]);
  EXPECT_NEAR(r.params[2], lens.ds[2], 0.3);
  EXPECT_NEAR(r.params[3], lens.ds[3], 0.3);
  EXPECT_TRUE(r.outlier_views.empty());
  // Kept, SB's corners of that view make it an outlier view of the fit.
  ASSERT_FALSE(bad.outlier_views.empty());
  EXPECT_EQ(bad.outlier_views[0], int(with_bad.size()) - 1);
}

/// left01.jpg ... left14.jpg (there is no left10) of opencv-doc's sample data.
std::vector<fs::path> opencv_doc_photos() {
  const fs::path dir = FISHPROJ_OPENCV_SAMPLES_DIR;
  std::vector<fs::path> files;
  if (fs::is_directory(dir))
    for (const auto& entry : fs::directory_iterator(dir))
      if (std::regex_match(entry.path().filename().string(), std::regex("left[0-9][0-9]\\.jpg")))
        files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(FindCorners, OpencvDocPhotosAllFoundAndKb4FitsAsWellAsOpenCV) {
  const auto files = opencv_doc_photos();
  ASSERT_EQ(files.size(), 13u) << "expected left01.jpg ... left14.jpg in "
                               << FISHPROJ_OPENCV_SAMPLES_DIR
                               << ": install Debian's opencv-doc (scripts/setup.sh does)";
  const examples::Board board{6, 9, 0.025};  // the photos' board: 9x6 inner corners
  std::vector<CalibrationView> views;
  std::vector<std::vector<cv::Point3f>> object;
  std::vector<std::vector<cv::Point2f>> image;
  cv::Size size;
  for (const auto& file : files) {
    const cv::Mat gray = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(gray.empty()) << file;
    size = gray.size();
    const auto found = examples::find_corners(gray, board);
    ASSERT_EQ(found.corners.size(), board.points().size())
        << file.filename() << ": " << found.failure;
    views.push_back({board.points(), found.corners});
    object.emplace_back();
    image.emplace_back();
    for (std::size_t i = 0; i < found.corners.size(); ++i) {
      const auto& b = views.back().board_points[i];
      object.back().emplace_back(float(b.x()), float(b.y()), 0.0f);
      image.back().emplace_back(float(found.corners[i].x()), float(found.corners[i].y()));
    }
  }
  const CalibrationResult r = calibrate("kb4", size.width, size.height, views);

  cv::Matx33d K;
  cv::Vec4d D;
  std::vector<cv::Mat> rvecs, tvecs;
  cv::fisheye::calibrate(
      object, image, size, K, D, rvecs, tvecs,
      cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_FIX_SKEW,
      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-10));
  // OpenCV's RMS recomputed the way fishproj computes its own: sqrt(mean |r|^2) per corner.
  double sum = 0;
  int n = 0;
  for (std::size_t v = 0; v < object.size(); ++v) {
    std::vector<cv::Point2f> projected;
    cv::fisheye::projectPoints(object[v], projected, rvecs[v], tvecs[v], K, D);
    for (std::size_t i = 0; i < projected.size(); ++i, ++n) {
      const cv::Point2f d = projected[i] - image[v][i];
      sum += double(d.dot(d));
    }
  }
  const double opencv_rms = std::sqrt(sum / n);
  std::printf("opencv-doc photos: fishproj KB4 RMS %.4f px, cv::fisheye::calibrate %.4f px\n",
              r.rms_px, opencv_rms);
  // No worse than OpenCV: both minimise the same model's squared reprojection error over the
  // same corners, so only the solvers' stopping points differ (0.1 % of the RMS; fishproj's
  // Huber loss only reweights residuals above 1 px, of which these views have none or few).
  EXPECT_LE(r.rms_px, 1.001 * opencv_rms);
  // The photos' own quality: OpenCV reaches about 0.24 px on them.
  EXPECT_LT(r.rms_px, 0.3);
}

}  // namespace
