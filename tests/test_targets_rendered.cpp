// Calibration from rendered AprilGrid and ChArUco sequences: targets rendered through 195 degree
// DS and KB4 lenses whose image circle lies inside the image, half of the views partial (cut
// by the image border or the rim at 97.5 degrees), corners found by fishproj_calibrate's default
// detection, the lens calibrated from every identified corner.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fishproj/calib/calibrate.hpp>
#include <vector>

#include "lenses.hpp"
#include "targets.hpp"

namespace {

using namespace fishproj;
namespace fe = fishproj::examples;

struct Sequence {
  std::vector<TargetObservation> observations;
  int partial = 0;          // views with part of the target identified
  int corners = 0;          // identified corners in all views
  int beyond_80 = 0;        // of those, truly more than 80 degrees off the axis
  double widest_deg = 0;    // the widest angle off the axis of an identified corner
  double max_error_px = 0;  // the largest distance of an identified corner to its truth
};

/// The observations of the images against the truth of their poses.
template <class Camera, class Detect>
Sequence detect_all(const Camera& camera, const CalibrationTarget& target,
                    const std::vector<cv::Mat>& images, const std::vector<Eigen::Isometry3d>& poses,
                    const Detect& detect) {
  Sequence s;
  for (std::size_t v = 0; v < images.size(); ++v) {
    const fe::TargetDetection found = detect(images[v]);
    if (found.observation.ids.empty()) continue;
    s.partial += int(found.observation.ids.size()) < target.num_points();
    for (std::size_t i = 0; i < found.observation.ids.size(); ++i) {
      const Eigen::Vector3d p = poses[v] * target.point(found.observation.ids[i]);
      Eigen::Vector2d truth;
      EXPECT_TRUE(camera.project(p, truth));
      s.max_error_px = std::max(s.max_error_px, (found.observation.corners[i] - truth).norm());
      const double angle = std::acos(p.normalized().z()) * 180 / M_PI;
      s.widest_deg = std::max(s.widest_deg, angle);
      s.beyond_80 += angle > 80;
      ++s.corners;
    }
    s.observations.push_back(found.observation);
  }
  return s;
}

/// Renders `views` images of the target (half of them partial, drawn as fishproj_calibrate's
/// demo draws them) and calibrates ModelT as fishproj_calibrate does: from the corners of the
/// default detection, then again with those found through perspective views of that first fit
/// towards the rim. Prints both fits and returns the second, checking that it used corners
/// beyond 80 degrees off the axis, no fewer than the first.
struct Fit {
  CalibrationResult result;
  Sequence first, second;  // the corners of the two passes
};
template <template <class> class ModelT, class Camera>
Fit calibrate_rendered(const Camera& camera, int width, int height, const CalibrationTarget& target,
                       int views, std::uint32_t seed, const char* what) {
  fe::PoseSampling sampling;
  sampling.num_views = views;
  sampling.max_angle_deg = 97.5;
  sampling.oblique_share = 0.3;
  sampling.margin_px = 3;
  sampling.min_size_deg = 50;
  sampling.max_size_deg = 90;
  sampling.partial_share = 0.5;
  sampling.seed = seed;
  const auto poses = fe::random_target_poses(camera, width, height, target, sampling);
  std::vector<cv::Mat> images;
  for (std::size_t v = 0; v < poses.size(); ++v) {
    fe::RenderOptions o;
    o.max_angle_deg = 97.5;
    o.seed = std::uint32_t(100 + v);
    images.push_back(fe::render_target(camera, width, height, target, poses[v], o));
  }
  const Eigen::VectorXd truth = camera.params();
  auto print = [&](const char* pass, const Sequence& s, const CalibrationResult& r) {
    std::printf(
        "%s, %s: %zu views (%d partial), %d corners (%d beyond 80 deg, widest %.1f deg, "
        "detection error up to %.3f px): RMS %.4f px; fx %+.4f %%, fy %+.4f %%, cx %+.3f px, "
        "cy %+.3f px\n",
        what, pass, s.observations.size(), s.partial, s.corners, s.beyond_80, s.widest_deg,
        s.max_error_px, r.rms_px, 100 * (r.params[0] / truth[0] - 1),
        100 * (r.params[1] / truth[1] - 1), r.params[2] - truth[2], r.params[3] - truth[3]);
  };
  const Sequence first = detect_all(camera, target, images, poses, [&](const cv::Mat& image) {
    return fe::detect_target(image, target);
  });
  const CalibrationResult r1 = calibrate<ModelT>(width, height, target, first.observations);
  print("first pass", first, r1);
  const Sequence second = detect_all(camera, target, images, poses, [&](const cv::Mat& image) {
    return fe::detect_target_with_views(image, target, r1.camera, 97.5);
  });
  const CalibrationResult r = calibrate<ModelT>(width, height, target, second.observations);
  print("with the rim views", second, r);
  EXPECT_GE(second.partial, 3);
  EXPECT_GT(second.beyond_80, 0);
  EXPECT_GE(second.beyond_80, first.beyond_80);
  if (r.std_devs)
    std::printf("  standard deviation of fx: %.4f %%\n", 100 * (*r.std_devs)[0] / r.params[0]);
  return {r, first, second};
}

/// The bounds: fx and fy within 0.05 % of the truth, cx and cy within 0.2 px.
void expect_within_bounds(const CalibrationResult& r, const Eigen::VectorXd& truth) {
  EXPECT_NEAR(r.params[0], truth[0], 5e-4 * truth[0]);
  EXPECT_NEAR(r.params[1], truth[1], 5e-4 * truth[1]);
  EXPECT_NEAR(r.params[2], truth[2], 0.2);
  EXPECT_NEAR(r.params[3], truth[3], 0.2);
}

TEST(TargetsRendered, AprilGridThroughDoubleSphere) {
  const auto& lens = fe::lens("tumvi_1024_cam0");
  const Fit fit = calibrate_rendered<DoubleSphere>(lens.camera(), lens.width, lens.height,
                                                   CalibrationTarget::aprilgrid(6, 6, 0.04, 0.3),
                                                   12, 11, "aprilgrid, DS");
  expect_within_bounds(fit.result, lens.params());
  // The views towards the rim find the tags the lens bends too much for the detector: measured
  // 27 corners beyond 80 degrees in the first pass, 76 with the views.
  EXPECT_GT(fit.second.beyond_80, 2 * fit.first.beyond_80);
}

TEST(TargetsRendered, AprilGridThroughKannalaBrandt) {
  const auto& lens = fe::kb4_lens("tumvi_1024_kb4");
  const Fit fit = calibrate_rendered<KannalaBrandt4>(lens.camera(), lens.width, lens.height,
                                                     CalibrationTarget::aprilgrid(6, 6, 0.04, 0.3),
                                                     12, 11, "aprilgrid, KB4");
  expect_within_bounds(fit.result, lens.params());
  EXPECT_GT(fit.second.beyond_80, 2 * fit.first.beyond_80);  // measured: 23, then 80
}

TEST(TargetsRendered, CharucoThroughKannalaBrandt) {
  const auto& lens = fe::kb4_lens("tumvi_1024_kb4");
  expect_within_bounds(
      calibrate_rendered<KannalaBrandt4>(
          lens.camera(), lens.width, lens.height,
          CalibrationTarget::charuco(6, 8, 0.04, 0.03, "DICT_5X5_100"), 12, 12, "charuco, KB4")
          .result,
      lens.params());
}

TEST(TargetsRendered, CharucoCornersOfOpenCVAreInFishprojsPixelConvention) {
  // interpolateCornersCharuco's own corners, without cornerSubPix afterwards (which would move
  // them back onto the corner): on average at the true corner, not half a pixel right and
  // down of it (charuco_pixel_shift).
  const auto& lens = fe::kb4_lens("tumvi_1024_kb4");
  const auto camera = lens.camera();
  const CalibrationTarget target = CalibrationTarget::charuco(6, 8, 0.04, 0.03, "DICT_5X5_100");
  fe::PoseSampling sampling;
  sampling.num_views = 2;
  sampling.max_angle_deg = 60;
  sampling.oblique_share = 0;
  sampling.margin_px = 3;
  sampling.min_size_deg = 50;
  sampling.max_size_deg = 70;
  sampling.seed = 5;
  const auto poses = fe::random_target_poses(camera, lens.width, lens.height, target, sampling);
  fe::TargetDetectionOptions options;
  options.detector = "charuco";
  options.subpix_half_window = 0;
  options.fallback = false;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int n = 0;
  for (std::size_t v = 0; v < poses.size(); ++v) {
    fe::RenderOptions o;
    o.seed = std::uint32_t(200 + v);
    const cv::Mat image = fe::render_target(camera, lens.width, lens.height, target, poses[v], o);
    const fe::TargetDetection found = fe::detect_target(image, target, options);
    for (std::size_t i = 0; i < found.observation.ids.size(); ++i) {
      Eigen::Vector2d truth;
      ASSERT_TRUE(camera.project(poses[v] * target.point(found.observation.ids[i]), truth));
      sum += found.observation.corners[i] - truth;
      ++n;
    }
  }
  ASSERT_GE(n, 40);
  const Eigen::Vector2d mean = sum / n;
  std::printf("charuco without cornerSubPix: %d corners, mean offset (%+.3f, %+.3f) px\n", n,
              mean.x(), mean.y());
  EXPECT_LT(std::abs(mean.x()), 0.15);
  EXPECT_LT(std::abs(mean.y()), 0.15);
}

TEST(TargetsRendered, CharucoThroughDoubleSphereWithinItsUncertainty) {
  // The 35 corners of this ChArUco board leave DS's focal length uncertain by 0.25 % (its
  // trade-off with xi and alpha; the AprilGrid's 144 corners give 0.034 %): the fit cannot be
  // held to 0.05 %, but it must be within three of its standard deviations of the truth, and
  // the principal point within 0.2 px.
  const auto& lens = fe::lens("tumvi_1024_cam0");
  const CalibrationResult r =
      calibrate_rendered<DoubleSphere>(lens.camera(), lens.width, lens.height,
                                       CalibrationTarget::charuco(6, 8, 0.04, 0.03, "DICT_5X5_100"),
                                       12, 12, "charuco, DS")
          .result;
  ASSERT_TRUE(r.std_devs);
  EXPECT_NEAR(r.params[0], lens.ds[0], 3 * (*r.std_devs)[0]);
  EXPECT_NEAR(r.params[2], lens.ds[2], 0.2);
  EXPECT_NEAR(r.params[3], lens.ds[3], 0.2);
}

}  // namespace
