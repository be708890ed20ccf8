// Crop cameras: the zoom rule (side midpoints inside, one on the border), the box centre at the
// crop centre, point transfer both ways, options, and bad boxes; crop cameras aligned to a
// region of interest in ray space (fishproj/warp/roi.hpp): MediaPipe's rule for every
// projection, its crop on a pinhole image, and the region's dependence on rays alone.
#include <gtest/gtest.h>

#include <cmath>
#include <fishproj/fishproj.hpp>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include "lenses.hpp"

namespace {

using fishproj::Box;
using fishproj::CropOptions;
using fishproj::Projection;

const fishproj::examples::Lens& lens() { return fishproj::examples::lens("mv_2p4mp_195"); }
Eigen::Vector2i image_size() { return {lens().width, lens().height}; }

/// Boxes at the centre, in a corner, reaching past the image border, and beside the 195 deg
/// lens (its centre ray 92 deg off the optical axis, beyond the sensor's edge at 77 deg).
std::vector<Box> boxes() {
  return {Box{860, 500, 200, 300},  Box{10, 20, 300, 420},    Box{1700, 300, 400, 800},
          Box{1900, 550, 400, 100}, Box{-150, 900, 350, 500}, Box{900, 1150, 120, 200}};
}

double off_axis_deg(const Eigen::Vector2d& uv) {
  Eigen::Vector3d ray;
  EXPECT_TRUE(lens().camera().unproject(uv, ray));
  return std::acos(ray.z()) * 180 / M_PI;
}

/// Midpoints inside the crop, at least one on its outer edge (-0.5 or size - 0.5 in pixel
/// coordinates: the rule is tight), the box centre at the crop centre; tolerances are a few
/// 1e-9 px of double rounding through unproject / rotate / project.
TEST(CropCamera, ZoomRuleIsTightAndCentred) {
  const auto ds = lens().camera();
  EXPECT_GT(off_axis_deg(boxes()[3].center()), 90.0);
  for (const Box& box : boxes()) {
    for (Projection p : fishproj::kProjections) {
      for (int width : {256, 192}) {
        CropOptions options;
        options.width = width;
        SCOPED_TRACE(::testing::Message()
                     << short_name(p) << " box " << box.x << "," << box.y << " width " << width);
        const auto crop = fishproj::make_crop_camera(ds, image_size(), box, p, options);
        EXPECT_TRUE(fishproj::is_rotation(crop.R_crop_cam, 1e-12));
        Eigen::Vector2d c;
        ASSERT_TRUE(fishproj::input_to_crop(crop, ds, box.center(), c));
        EXPECT_NEAR(c.x(), (width - 1) / 2.0, 1e-9);
        EXPECT_NEAR(c.y(), 255 / 2.0, 1e-9);
        double slack = std::numeric_limits<double>::infinity();
        for (const Eigen::Vector2d& m : box.side_midpoints()) {
          Eigen::Vector2d q;
          ASSERT_TRUE(fishproj::input_to_crop(crop, ds, m, q));
          EXPECT_GE(q.x(), -0.5 - 1e-9);
          EXPECT_LE(q.x(), width - 0.5 + 1e-9);
          EXPECT_GE(q.y(), -0.5 - 1e-9);
          EXPECT_LE(q.y(), 256 - 0.5 + 1e-9);
          slack = std::min({slack, q.x() + 0.5, width - 0.5 - q.x(), q.y() + 0.5, 255.5 - q.y()});
        }
        EXPECT_NEAR(slack, 0.0, 1e-8);
      }
    }
  }
}

/// With a margin, the farthest midpoint sits at 1 / (1 + margin) of the half size.
TEST(CropCamera, MarginShrinksTheBox) {
  const auto ds = lens().camera();
  CropOptions options;
  options.margin = 0.25;
  const Box box{860, 500, 200, 300};
  for (Projection p : fishproj::kProjections) {
    const auto crop = fishproj::make_crop_camera(ds, image_size(), box, p, options);
    double reach = 0;
    for (const Eigen::Vector2d& m : box.side_midpoints()) {
      Eigen::Vector2d q;
      ASSERT_TRUE(fishproj::input_to_crop(crop, ds, m, q));
      reach = std::max({reach, std::abs(q.x() - 127.5), std::abs(q.y() - 127.5)});
    }
    EXPECT_NEAR(reach, 128 / 1.25, 1e-8) << short_name(p);
  }
}

/// input_to_crop and crop_to_input are inverse over the crop; the crop's up stays up.
TEST(CropCamera, PointTransferRoundTrip) {
  const auto ds = lens().camera();
  for (const Box& box : boxes()) {
    for (Projection p : fishproj::kProjections) {
      const auto crop = fishproj::make_crop_camera(ds, image_size(), box, p);
      for (double u : {0.0, 60.0, 128.0, 255.0}) {
        for (double v : {0.0, 100.0, 255.0}) {
          Eigen::Vector2d in, back;
          if (!fishproj::crop_to_input(crop, ds, Eigen::Vector2d(u, v), in)) continue;
          ASSERT_TRUE(fishproj::input_to_crop(crop, ds, in, back));
          EXPECT_NEAR((back - Eigen::Vector2d(u, v)).norm(), 0, 1e-7) << short_name(p);
        }
      }
      // The crop camera's x axis is horizontal: perpendicular to the image-up direction.
      EXPECT_NEAR(crop.R_crop_cam.row(0).dot(Eigen::Vector3d(0, -1, 0)), 0, 1e-12);
      EXPECT_LT(crop.R_crop_cam.row(1).dot(Eigen::Vector3d(0, -1, 0)), 0);
    }
  }
}

/// DS crops take the input lens's xi and alpha unless told otherwise; other outputs have the
/// unit-aspect intrinsics with the principal point at the crop centre.
TEST(CropCamera, OutputModelParameters) {
  const auto ds = lens().camera();
  const Box box{860, 500, 200, 300};
  const auto crop = fishproj::make_crop_camera(ds, image_size(), box, Projection::kDoubleSphere);
  const auto k = crop.camera.params();
  ASSERT_EQ(crop.camera.name(), "ds");
  EXPECT_EQ(k[4], ds.params()[4]);
  EXPECT_EQ(k[5], ds.params()[5]);
  EXPECT_EQ(k[0], k[1]);
  EXPECT_EQ(k[2], 127.5);
  EXPECT_EQ(k[3], 127.5);
  CropOptions options;
  options.ds_xi_alpha = Eigen::Vector2d(0.1, 0.4);
  const auto other =
      fishproj::make_crop_camera(ds, image_size(), box, Projection::kDoubleSphere, options);
  EXPECT_EQ(other.camera.params()[4], 0.1);
  EXPECT_EQ(other.camera.params()[5], 0.4);
  // Through AnyCamera the input's DS parameters are found too.
  const fishproj::AnyCamera<double> any = ds;
  const auto via_any =
      fishproj::make_crop_camera(any, image_size(), box, Projection::kDoubleSphere);
  EXPECT_EQ(via_any.camera.params()[4], ds.params()[4]);
  EXPECT_EQ(fishproj::parse_projection("EC"), Projection::kEquidistantCylindrical);
  EXPECT_THROW(fishproj::parse_projection("XX"), std::invalid_argument);
}

/// A world-up vector keeps the world vertical upright in the crop.
TEST(CropCamera, WorldUp) {
  const auto ds = lens().camera();
  const Eigen::Vector3d world_up_in_cam = Eigen::Vector3d(0.3, -1, 0.2).normalized();
  CropOptions options;
  options.up = world_up_in_cam;
  const auto crop = fishproj::make_crop_camera(ds, image_size(), Box{1700, 300, 200, 500},
                                               Projection::kPinhole, options);
  EXPECT_NEAR(crop.R_crop_cam.row(0).dot(world_up_in_cam), 0, 1e-12);
  EXPECT_LT(crop.R_crop_cam.row(1).dot(world_up_in_cam), 0);
}

/// Bad boxes and sizes throw std::invalid_argument.
TEST(CropCamera, BadInputThrows) {
  const auto ds = lens().camera();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // Options by reference: copying a CropOptions with an empty optional trips GCC 12's
  // -Wmaybe-uninitialized under ASan.
  const CropOptions defaults;
  const auto throws = [&](const Box& box, Projection p = Projection::kPinhole,
                          const CropOptions* given = nullptr) {
    const CropOptions& options = given != nullptr ? *given : defaults;
    EXPECT_THROW(fishproj::make_crop_camera(ds, image_size(), box, p, options),
                 std::invalid_argument)
        << box.x << " " << box.y << " " << box.width << " " << box.height;
  };
  throws(Box{100, 100, 0, 50});
  throws(Box{100, 100, 50, 0});
  throws(Box{100, 100, -5, 50});
  throws(Box{100, 100, 50, -5});
  throws(Box{nan, 100, 50, 50});
  throws(Box{100, 100, nan, 50});
  throws(Box{100, 100, std::numeric_limits<double>::infinity(), 50});
  throws(Box{-500, 100, 100, 50});  // left of the image
  throws(Box{2000, 100, 100, 50});  // right of it
  throws(Box{100, -400, 100, 50});  // above
  throws(Box{100, 1300, 100, 50});  // below
  CropOptions zero;
  zero.width = 0;
  throws(Box{100, 100, 50, 50}, Projection::kPinhole, &zero);
  CropOptions negative_margin;
  negative_margin.margin = -0.1;
  throws(Box{100, 100, 50, 50}, Projection::kPinhole, &negative_margin);
  CropOptions bad_ds;
  bad_ds.ds_xi_alpha = Eigen::Vector2d(0, 2);
  throws(Box{100, 100, 50, 50}, Projection::kDoubleSphere, &bad_ds);
  // A pinhole crop cannot hold a box spanning more than 180 deg (about 100 deg to each side).
  throws(Box{-300, 0, 2500, 1200}, Projection::kPinhole);
  EXPECT_NO_THROW(fishproj::make_crop_camera(ds, image_size(), Box{-300, 0, 2500, 1200},
                                             Projection::kEquidistantCylindrical));
  EXPECT_THROW(fishproj::make_crop_camera(ds, {0, 1200}, Box{1, 1, 5, 5}, Projection::kPinhole),
               std::invalid_argument);
}

// --- regions of interest --------------------------------------------------------------------

using fishproj::RayRoi;

/// Keypoints of a person in the fisheye: the hips at `at` and the body's circle point 150 px
/// away at `roll_deg` from the image's up (clockwise), so the body leans or lies that way.
std::pair<Eigen::Vector2d, Eigen::Vector2d> keypoints(const Eigen::Vector2d& at, double roll_deg) {
  const double a = roll_deg * M_PI / 180;
  return {at, at + 150 * Eigen::Vector2d(std::sin(a), -std::cos(a))};
}

/// For every projection, at the centre and near the rim of the 195 deg lens and at 8 rolls:
/// the hips land at the crop centre and the circle point straight above it at (H / 2) /
/// (1 + margin), MediaPipe's 1.25 for margin 0.25 (1e-8 px: double rounding through the
/// models); the crop's up is towards the circle point, whatever the roll.
TEST(CropRoi, HipsAtTheCentreCircleStraightAbove) {
  const auto ds = lens().camera();
  CropOptions options;
  options.margin = 0.25;
  for (const Eigen::Vector2d& at : {Eigen::Vector2d(959.5, 599.5), Eigen::Vector2d(300, 700),
                                    Eigen::Vector2d(1700, 250), Eigen::Vector2d(900, 1100)}) {
    for (int roll = 0; roll < 360; roll += 45) {
      const auto [hip, circle] = keypoints(at, roll);
      const auto roi = fishproj::roi_from_keypoints(ds, hip, circle);
      ASSERT_TRUE(roi.has_value());
      for (Projection p : fishproj::kProjections) {
        SCOPED_TRACE(::testing::Message()
                     << short_name(p) << " at " << at.transpose() << " roll " << roll);
        const auto crop = fishproj::make_crop_camera(ds, *roi, p, options);
        EXPECT_TRUE(fishproj::is_rotation(crop.R_crop_cam, 1e-12));
        Eigen::Vector2d h, c;
        ASSERT_TRUE(fishproj::input_to_crop(crop, ds, hip, h));
        ASSERT_TRUE(fishproj::input_to_crop(crop, ds, circle, c));
        EXPECT_NEAR((h - Eigen::Vector2d(127.5, 127.5)).norm(), 0, 1e-8);
        EXPECT_NEAR(c.x(), 127.5, 1e-8);
        EXPECT_NEAR(c.y(), 127.5 - 128 / 1.25, 1e-8);
      }
    }
  }
}

/// On a pinhole image with the hips at the principal point, a PH crop of the region is
/// MediaPipe's: a square of side 2 x 1.25 x |circle - hips| in image pixels, rolled to the body's
/// axis (the crop's border midpoints map to image points at 1.25 |d| from the hips along and
/// across the axis; 1e-9 px).
TEST(CropRoi, MediaPipesCropOnAPinholeImage) {
  const fishproj::Pinhole<double> photo(Eigen::Vector4d(554.3, 554.3, 319.5, 239.5));
  const Eigen::Vector2d hip(319.5, 239.5), d(60, -170);
  const auto roi = fishproj::roi_from_keypoints(photo, hip, Eigen::Vector2d(hip + d));
  ASSERT_TRUE(roi.has_value());
  CropOptions options;
  options.margin = 0.25;
  const auto crop = fishproj::make_crop_camera(photo, *roi, Projection::kPinhole, options);
  const Eigen::Vector2d along = d.normalized(), across(-along.y(), along.x());
  const double half = 1.25 * d.norm();
  // Crop top, bottom, right and left border midpoints (pixel edges at -0.5 and 255.5).
  const std::pair<Eigen::Vector2d, Eigen::Vector2d> borders[] = {
      {{127.5, -0.5}, hip + half * along},
      {{127.5, 255.5}, hip - half * along},
      {{255.5, 127.5}, hip + half * across},
      {{-0.5, 127.5}, hip - half * across}};
  for (const auto& [uv_crop, expected] : borders) {
    Eigen::Vector2d uv;
    ASSERT_TRUE(fishproj::crop_to_input(crop, photo, uv_crop, uv));
    EXPECT_NEAR((uv - expected).norm(), 0, 1e-9) << uv_crop.transpose();
  }
}

/// The region lives in ray space: rotating both rays by Q (a camera turned by Q^T) gives the
/// crop camera R Q^T with the same model, so every crop pixel sees Q times its former ray.
TEST(CropRoi, DependsOnRaysAlone) {
  const auto ds = lens().camera();
  const Eigen::Vector3d c = Eigen::Vector3d(0.5, 0.2, 0.8).normalized();
  const Eigen::Vector3d u = Eigen::Vector3d(0.4, -0.3, 0.9).normalized();
  const Eigen::Matrix3d Q =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, -0.5).normalized()).toRotationMatrix();
  for (Projection p : fishproj::kProjections) {
    const auto a = fishproj::make_crop_camera(ds, *fishproj::roi_from_rays(c, u), p);
    const auto b = fishproj::make_crop_camera(ds, *fishproj::roi_from_rays(Q * c, Q * u), p);
    EXPECT_LT((b.R_crop_cam * Q - a.R_crop_cam).cwiseAbs().maxCoeff(), 1e-12) << short_name(p);
    EXPECT_LT((b.camera.params() - a.camera.params()).cwiseAbs().maxCoeff(), 1e-9);
  }
}

/// Regions that are not ones give no region or an error: parallel or opposite rays, NaN, a
/// keypoint outside the lens's domain; a bad centre, up or radius, a bad size or margin, and a
/// PH crop of a radius of 95 deg (the circle's rays behind the crop camera) throw.
TEST(CropRoi, BadRegions) {
  const auto ds = lens().camera();
  const Eigen::Vector3d z(0, 0, 1);
  EXPECT_FALSE(fishproj::roi_from_rays(z, 2 * z));
  EXPECT_FALSE(fishproj::roi_from_rays(z, -z));
  EXPECT_FALSE(fishproj::roi_from_rays(z, Eigen::Vector3d(std::nan(""), 0, 1)));
  EXPECT_FALSE(fishproj::roi_from_rays(Eigen::Vector3d::Zero(), z));
  EXPECT_FALSE(
      fishproj::roi_from_keypoints(ds, Eigen::Vector2d(960, 600), Eigen::Vector2d(-5000, 600)));
  RayRoi roi = *fishproj::roi_from_rays(z, Eigen::Vector3d(0, -1, 2));
  EXPECT_NEAR(roi.radius, std::atan2(1, 2), 1e-15);
  EXPECT_NEAR((roi.up - Eigen::Vector3d(0, -1, 0)).norm(), 0, 1e-15);
  const auto throws = [&](const RayRoi& r, Projection p = Projection::kPinhole,
                          const CropOptions& o = CropOptions()) {
    EXPECT_THROW(fishproj::make_crop_camera(ds, r, p, o), std::invalid_argument);
  };
  RayRoi bad = roi;
  bad.up = z;  // along the centre
  throws(bad);
  bad = roi;
  bad.center *= 2;
  throws(bad);
  bad = roi;
  bad.radius = 0;
  throws(bad);
  bad.radius = M_PI;
  throws(bad);
  bad.radius = std::nan("");
  throws(bad);
  CropOptions o;
  o.height = 0;
  throws(roi, Projection::kPinhole, o);
  o = {};
  o.margin = -1;
  throws(roi, Projection::kPinhole, o);
  bad = roi;
  bad.radius = 95 * M_PI / 180;
  throws(bad);
  EXPECT_NO_THROW(fishproj::make_crop_camera(ds, bad, Projection::kEquidistant));
}

}  // namespace
