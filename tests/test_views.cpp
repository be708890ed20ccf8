// Detection views: the panorama and pinhole view sets of a fisheye lens, and points and boxes
// carried from a view back into the fisheye image, checked against the camera models directly.
#include <gtest/gtest.h>

#include <cmath>
#include <fishproj/warp/views.hpp>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "lenses.hpp"

namespace {

using fishproj::Box;
using fishproj::CropCamera;
using fishproj::ViewOptions;
using fishproj::ViewSet;

const fishproj::examples::Lens& lens() { return fishproj::examples::lens("mv_2p4mp_195"); }
Eigen::Vector2i image_size() { return {lens().width, lens().height}; }

ViewOptions options(ViewSet set) {
  ViewOptions o;
  o.set = set;
  return o;
}

/// Random rays the fisheye sees on its sensor: unprojected random pixels (fixed seed).
std::vector<Eigen::Vector3d> sensor_rays(int count) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, lens().width - 1), v(0, lens().height - 1);
  std::vector<Eigen::Vector3d> rays;
  while (int(rays.size()) < count) {
    Eigen::Vector3d ray;
    if (lens().camera().unproject(Eigen::Vector2d(u(rng), v(rng)), ray)) rays.push_back(ray);
  }
  return rays;
}

/// Near the axis DS is a pinhole of focal length fx / (1 + xi) (d1 -> z, k -> (1 + xi) z,
/// n -> (1 + xi) z); the finite difference over 1e-4 rad is exact to O(1e-8) relative.
TEST(Views, PixelsPerRadianOnTheAxis) {
  const auto ds = lens().camera();
  EXPECT_NEAR(fishproj::lens_pixels_per_radian(ds), lens().ds[0] / (1 + lens().ds[4]), 1e-4);
}

/// The extent of the lens: symmetric about the axis (the principal point is the image centre),
/// beyond +-90 deg in azimuth at the corners (a 195 deg lens), and equal to the extremes of
/// the rays of the sensor's border (the valid region is the whole sensor, so the extremes lie
/// on its border; the grid and a dense border scan differ by the grid's spacing, 1/255 of the
/// image, which is below 0.5 deg at 0.8 deg per 7.5 px).
TEST(Views, LensExtentMatchesTheSensorBorder) {
  const auto ds = lens().camera();
  const fishproj::LensExtent e = fishproj::lens_extent(ds, image_size());
  double az_min = 1e9, az_max = -1e9, el_min = 1e9, el_max = -1e9;
  for (int i = 0; i <= 4000; ++i) {
    const double t = i / 4000.0;
    for (const Eigen::Vector2d& uv :
         {Eigen::Vector2d(t * 1919, 0), Eigen::Vector2d(t * 1919, 1199),
          Eigen::Vector2d(0, t * 1199), Eigen::Vector2d(1919, t * 1199)}) {
      Eigen::Vector3d r;
      ASSERT_TRUE(ds.unproject(uv, r));
      az_min = std::min(az_min, std::atan2(r.x(), r.z()));
      az_max = std::max(az_max, std::atan2(r.x(), r.z()));
      el_min = std::min(el_min, std::atan2(r.y(), std::hypot(r.x(), r.z())));
      el_max = std::max(el_max, std::atan2(r.y(), std::hypot(r.x(), r.z())));
    }
  }
  const double tol = 0.5 * M_PI / 180;
  EXPECT_NEAR(e.azimuth_min, az_min, tol);
  EXPECT_NEAR(e.azimuth_max, az_max, tol);
  EXPECT_NEAR(e.elevation_min, el_min, tol);
  EXPECT_NEAR(e.elevation_max, el_max, tol);
  EXPECT_GT(e.azimuth_max, M_PI / 2);
  // Symmetric to double rounding of the grid's pixel positions (1e-9 rad).
  EXPECT_NEAR(e.azimuth_min, -e.azimuth_max, 1e-9);
  EXPECT_NEAR(e.elevation_min, -e.elevation_max, 1e-9);
}

/// The panorama's columns are azimuth and its rows elevation, both at the lens's axial
/// resolution, starting at the lens's extremes: each ray of the sensor lands where the
/// closed form of the equidistant-cylindrical layout puts it, and that view pixel maps back to
/// the ray's fisheye pixel. Tolerances: 1e-6 px, double rounding through atan2 / sin / cos and
/// the DS unprojection at 700 px per radian.
TEST(Views, PanoramaPixelsAgreeWithTheModels) {
  const auto ds = lens().camera();
  const auto views = fishproj::make_views(ds, image_size(), options(ViewSet::kPanorama));
  ASSERT_EQ(views.size(), 1u);
  const CropCamera<double>& pano = views[0];
  const fishproj::LensExtent e = fishproj::lens_extent(ds, image_size());
  const double ppr = fishproj::lens_pixels_per_radian(ds);
  EXPECT_EQ(pano.width, int(std::ceil((e.azimuth_max - e.azimuth_min) * ppr - 1e-9)));
  EXPECT_EQ(pano.height, int(std::ceil((e.elevation_max - e.elevation_min) * ppr - 1e-9)));
  for (const Eigen::Vector3d& ray : sensor_rays(2000)) {
    Eigen::Vector2d uv_fish, uv_pano;
    ASSERT_TRUE(ds.project(ray, uv_fish));
    const double az = std::atan2(ray.x(), ray.z());
    const double el = std::atan2(ray.y(), std::hypot(ray.x(), ray.z()));
    const Eigen::Vector2d expected(ppr * (az - e.azimuth_min) - 0.5,
                                   ppr * (el - e.elevation_min) - 0.5);
    ASSERT_TRUE(pano.camera.project(pano.R_crop_cam * ray, uv_pano));
    EXPECT_NEAR((uv_pano - expected).norm(), 0, 1e-6);
    EXPECT_GE(uv_pano.x(), -0.5 - 1e-6);
    EXPECT_LE(uv_pano.x(), pano.width - 0.5 + 1e-6);
    const auto back = fishproj::view_point_to_input(pano, ds, uv_pano);
    ASSERT_TRUE(back.has_value());
    EXPECT_NEAR((*back - uv_fish).norm(), 0, 1e-6);
  }
}

/// Pinhole views: three for this lens at 90 deg and 25 % overlap (an azimuth span of about
/// 200 deg needs (200 - 90) / 67.5 -> 2 steps), level (the optical axes have no elevation),
/// the first and last touching the lens's azimuth extremes with their outer borders, and every
/// sensor ray seen by at least one of them; a view pixel maps back to the fisheye pixel of its
/// ray (1e-6 px as above).
TEST(Views, PinholeViewsCoverTheLens) {
  const auto ds = lens().camera();
  const auto views = fishproj::make_views(ds, image_size(), options(ViewSet::kPinhole));
  ASSERT_EQ(views.size(), 3u);
  const fishproj::LensExtent e = fishproj::lens_extent(ds, image_size());
  for (const auto& v : views) {
    EXPECT_EQ(v.projection, fishproj::Projection::kPinhole);
    EXPECT_NEAR(v.R_crop_cam.row(2).y(), 0, 1e-12);  // level: the axis has no y component
    EXPECT_NEAR(v.R_crop_cam.row(0).y(), 0, 1e-12);  // no roll: x' is horizontal
  }
  const auto border_azimuth = [&](const CropCamera<double>& v, double u) {
    Eigen::Vector3d r;
    EXPECT_TRUE(v.camera.unproject(Eigen::Vector2d(u, (v.height - 1) / 2.0), r));
    const Eigen::Vector3d c = v.R_crop_cam.transpose() * r;
    return std::atan2(c.x(), c.z());
  };
  // The outer border lies within one pixel (1 / 700 rad) beyond the extreme (size rounded up).
  EXPECT_NEAR(border_azimuth(views.front(), -0.5), e.azimuth_min, 2e-3);
  EXPECT_NEAR(border_azimuth(views.back(), views.back().width - 0.5), e.azimuth_max, 2e-3);
  for (const Eigen::Vector3d& ray : sensor_rays(2000)) {
    Eigen::Vector2d uv_fish;
    ASSERT_TRUE(ds.project(ray, uv_fish));
    int seen = 0;
    for (const auto& v : views) {
      Eigen::Vector2d uv;
      if (!v.camera.project(v.R_crop_cam * ray, uv)) continue;
      if (uv.x() < -0.5 || uv.y() < -0.5 || uv.x() > v.width - 0.5 || uv.y() > v.height - 0.5) {
        continue;
      }
      const auto back = fishproj::view_point_to_input(v, ds, uv);
      ASSERT_TRUE(back.has_value());
      EXPECT_NEAR((*back - uv_fish).norm(), 0, 1e-6);
      ++seen;
    }
    // Rays far above or below the horizon (beyond the 45 deg half-height) are not in a view.
    const double el = std::atan2(ray.y(), std::hypot(ray.x(), ray.z()));
    if (std::abs(el) < 40 * M_PI / 180) {
      EXPECT_GE(seen, 1) << ray.transpose();
    }
  }
}

/// The exact fisheye box of a view box: the bounding rectangle of 4096 points per side carried
/// through the models one by one (unproject in the view, rotate, project in the fisheye).
Box dense_box(const CropCamera<double>& v, const Box& b) {
  const auto ds = lens().camera();
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
  const auto corners = b.corners();
  for (std::size_t s = 0; s < 4; ++s) {
    for (int i = 0; i < 4096; ++i) {
      const double t = i / 4096.0;
      Eigen::Vector3d r;
      Eigen::Vector2d q;
      if (!v.camera.unproject((1 - t) * corners[s] + t * corners[(s + 1) % 4], r)) continue;
      if (!ds.project(v.R_crop_cam.transpose() * r, q)) continue;
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
  }
  return Box{lo.x(), lo.y(), hi.x() - lo.x(), hi.y() - lo.y()};
}

/// Person-sized boxes in every view, from the centre to the rim, mapped back with 16 points
/// per side: within 0.01 px of the exact box of their outline on every side (the image of a
/// side curves between sample points; the largest gap measured over these boxes is 2.1e-4 px)
/// and never outside it.
TEST(Views, BoxesMapBackLikeTheirOutlines) {
  const auto ds = lens().camera();
  for (const ViewSet set : {ViewSet::kPanorama, ViewSet::kPinhole}) {
    const auto views = fishproj::make_views(ds, image_size(), options(set));
    for (const auto& v : views) {
      for (const double fx : {0.1, 0.3, 0.5, 0.7, 0.85}) {
        for (const double fy : {0.35, 0.5}) {
          const Box b{fx * v.width - 60, fy * v.height - 170, 120, 340};
          const Box exact = dense_box(v, b);
          const auto mapped = fishproj::view_box_to_input(v, ds, image_size(), b);
          // Off the sensor: the exact box clipped is empty, and so is the mapping.
          if (exact.x > 1919.5 || exact.x + exact.width < -0.5) {
            EXPECT_FALSE(mapped.has_value());
            continue;
          }
          ASSERT_TRUE(mapped.has_value()) << fx << " " << fy;
          const double x0 = std::max(exact.x, -0.5), y0 = std::max(exact.y, -0.5);
          const double x1 = std::min(exact.x + exact.width, 1919.5);
          const double y1 = std::min(exact.y + exact.height, 1199.5);
          EXPECT_GE(mapped->x, x0 - 1e-9);
          EXPECT_GE(mapped->y, y0 - 1e-9);
          EXPECT_LE(mapped->x + mapped->width, x1 + 1e-9);
          EXPECT_LE(mapped->y + mapped->height, y1 + 1e-9);
          EXPECT_LT(mapped->x - x0, 0.01);
          EXPECT_LT(mapped->y - y0, 0.01);
          EXPECT_LT(x1 - mapped->x - mapped->width, 0.01);
          EXPECT_LT(y1 - mapped->y - mapped->height, 0.01);
        }
      }
    }
  }
}

/// A box in the black corner of the panorama (directions the lens does not see on its
/// sensor), a NaN box and an empty box give no box; bad options are errors.
TEST(Views, BadBoxesAndOptions) {
  const auto ds = lens().camera();
  const auto pano = fishproj::make_views(ds, image_size(), options(ViewSet::kPanorama))[0];
  EXPECT_FALSE(fishproj::view_box_to_input(pano, ds, image_size(), Box{0, 0, 40, 40}));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(fishproj::view_box_to_input(pano, ds, image_size(), Box{nan, 10, 40, 40}));
  EXPECT_FALSE(fishproj::view_box_to_input(pano, ds, image_size(), Box{100, 100, 0, 40}));
  EXPECT_FALSE(fishproj::view_point_to_input(pano, ds, Eigen::Vector2d(nan, 1)));
  EXPECT_THROW(fishproj::view_box_to_input(pano, ds, image_size(), Box{1, 1, 4, 4}, 0),
               std::invalid_argument);
  ViewOptions o;
  o.pinhole_fov_deg = 180;
  EXPECT_THROW(fishproj::make_views(ds, image_size(), o), std::invalid_argument);
  o = {};
  o.pinhole_overlap = -0.1;
  EXPECT_THROW(fishproj::make_views(ds, image_size(), o), std::invalid_argument);
  o = {};
  o.pixels_per_radian = nan;
  EXPECT_THROW(fishproj::make_views(ds, image_size(), o), std::invalid_argument);
  o = {};
  o.R_level_cam = 2 * Eigen::Matrix3d::Identity();
  EXPECT_THROW(fishproj::make_views(ds, image_size(), o), std::invalid_argument);
  EXPECT_THROW(fishproj::make_views(ds, Eigen::Vector2i(0, 10)), std::invalid_argument);
  EXPECT_THROW(fishproj::parse_view_set("cube"), std::invalid_argument);
  EXPECT_EQ(fishproj::parse_view_set("pinhole"), ViewSet::kPinhole);
}

/// A camera tilted 30 deg down: with its rotation into the level frame the panorama's rows
/// are level again — the ray of the level horizon ahead lands on the row of elevation 0.
TEST(Views, TiltedCameraWithItsLevelRotation) {
  const auto ds = lens().camera();
  const double a = 30 * M_PI / 180;
  ViewOptions o;
  // The camera looks 30 deg down: p_level = R_level_cam * p_cam rotates about x by -a.
  o.R_level_cam = Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const auto pano = fishproj::make_views(ds, image_size(), o)[0];
  const fishproj::LensExtent e = fishproj::lens_extent(ds, image_size(), o.R_level_cam);
  const Eigen::Vector3d ahead_level(0, 0, 1);
  Eigen::Vector2d uv;
  ASSERT_TRUE(pano.camera.project(pano.R_crop_cam * (o.R_level_cam.transpose() * ahead_level), uv));
  const double ppr = fishproj::lens_pixels_per_radian(ds);
  EXPECT_NEAR(uv.y(), -e.elevation_min * ppr - 0.5, 1e-6);  // 1e-6 px: double rounding
}

/// Float views compile and agree with double ones to float precision (1e-2 px: float rounds
/// 2000 px coordinates to 1e-4 px, and the rim of the lens, 90 deg off axis, amplifies it).
TEST(Views, FloatInstantiation) {
  const auto ds = lens().camera<float>();
  const auto views = fishproj::make_views(ds, image_size(), options(ViewSet::kPinhole));
  const auto views_d =
      fishproj::make_views(lens().camera(), image_size(), options(ViewSet::kPinhole));
  ASSERT_EQ(views.size(), views_d.size());
  const auto b = fishproj::view_box_to_input(views[0], ds, image_size(), Box{300, 300, 100, 200});
  const auto bd = fishproj::view_box_to_input(views_d[0], lens().camera(), image_size(),
                                              Box{300, 300, 100, 200});
  ASSERT_TRUE(b && bd);
  EXPECT_NEAR(b->x, bd->x, 1e-2);
  EXPECT_NEAR(b->width, bd->width, 1e-2);
}

}  // namespace
