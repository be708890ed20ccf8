// Detection views: the panorama and pinhole view sets of a fisheye lens for any orientation of
// the camera (every ray of the lens in a view, every person of a quarter of the field whole in
// one, counted), and points and boxes carried from a view back into the fisheye image, checked
// against the camera models directly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fishproj/warp/merge.hpp>
#include <fishproj/warp/views.hpp>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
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

/// The lens's field: twice the widest angle off the axis, at the sensor's corners for the 195 deg
/// lens on its 1920 x 1200 sensor (a dense scan of the corner pixels' rays, within the grid's
/// spacing of 0.5 deg); beyond 180 deg for TUM-VI's, whose whole image circle is on its sensor.
TEST(Views, LensFieldAngle) {
  const auto ds = lens().camera();
  Eigen::Vector3d corner;
  ASSERT_TRUE(ds.unproject(Eigen::Vector2d(0, 0), corner));
  EXPECT_NEAR(fishproj::lens_field_angle(ds, image_size()), 2 * std::acos(corner.normalized().z()),
              0.5 * M_PI / 180);
  const auto& tumvi = fishproj::examples::lens("tumvi_512_cam0");
  EXPECT_GT(fishproj::lens_field_angle(tumvi.camera(), Eigen::Vector2i(tumvi.width, tumvi.height)),
            M_PI);
}

/// Whether `view` sees `ray` (input camera frame) inside its image.
bool sees(const CropCamera<double>& view, const Eigen::Vector3d& ray) {
  Eigen::Vector2d uv;
  return view.camera.project(view.R_crop_cam * ray, uv) && uv.x() >= -0.5 && uv.y() >= -0.5 &&
         uv.x() <= view.width - 0.5 && uv.y() <= view.height - 0.5;
}

/// A ray `radius` from the unit ray c, at `theta` around it.
Eigen::Vector3d around(const Eigen::Vector3d& c, double radius, double theta) {
  const Eigen::Vector3d u = c.unitOrthogonal(), v = c.cross(u);
  return std::cos(radius) * c + std::sin(radius) * (std::cos(theta) * u + std::sin(theta) * v);
}

/// The orientations of the coverage tests: up along +-x, +-y, +-z, tilts of 0, 45 and 90 deg
/// (0 and 90 are -y and -z), and none.
std::vector<std::pair<std::string, std::optional<Eigen::Vector3d>>> orientations() {
  std::vector<std::pair<std::string, std::optional<Eigen::Vector3d>>> out;
  const char* names[] = {"+x", "-x", "+y", "-y (tilt 0)", "+z", "-z (tilt 90)"};
  for (int i = 0; i < 6; ++i) {
    Eigen::Vector3d up = Eigen::Vector3d::Zero();
    up[i / 2] = i % 2 ? -1 : 1;
    out.emplace_back(names[i], up);
  }
  out.emplace_back("tilt 45", fishproj::up_for_tilt(45 * M_PI / 180));
  out.emplace_back("none", std::nullopt);
  return out;
}

/// Rays of the lens's field, drawn independently of the layout's grid: every pixel of the
/// sensor's border and 20000 random pixels (fixed seed), where they unproject.
std::vector<Eigen::Vector3d> field_rays(const fishproj::examples::Lens& l) {
  const auto cam = l.camera();
  std::vector<Eigen::Vector3d> rays;
  const auto add = [&](double u, double v) {
    Eigen::Vector3d r;
    if (cam.unproject(Eigen::Vector2d(u, v), r)) rays.push_back(r.normalized());
  };
  for (int u = 0; u < l.width; ++u) {
    add(u, 0);
    add(u, l.height - 1);
  }
  for (int v = 0; v < l.height; ++v) {
    add(0, v);
    add(l.width - 1, v);
  }
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.5, l.width - 0.5), v(-0.5, l.height - 0.5);
  for (int i = 0; i < 20000; ++i) add(u(rng), v(rng));
  return rays;
}

/// Every ray of the lens's field lies in at least one view: the count of rays outside every
/// view is 0, for both view sets, every orientation of orientations(), on the 195 deg lens and
/// on TUM-VI's lens, which sees 237 deg (its whole model domain is on its 512 x 512 sensor).
TEST(Views, CoverageCountedForEveryOrientation) {
  for (const char* name : {"mv_2p4mp_195", "tumvi_512_cam0"}) {
    const auto& l = fishproj::examples::lens(name);
    const auto rays = field_rays(l);
    for (const ViewSet set : {ViewSet::kPanorama, ViewSet::kPinhole}) {
      for (const auto& [label, up] : orientations()) {
        ViewOptions o = options(set);
        o.up = up;
        o.pixels_per_radian = 100;  // the layout does not depend on it; smaller views
        const auto views = fishproj::make_views(l.camera(), Eigen::Vector2i(l.width, l.height), o);
        int outside = 0;
        for (const Eigen::Vector3d& ray : rays) {
          if (std::none_of(views.begin(), views.end(),
                           [&](const CropCamera<double>& v) { return sees(v, ray); })) {
            ++outside;
          }
        }
        std::printf("%s, %s, up %s: %zu views, %d of %zu rays outside every view\n", name,
                    set == ViewSet::kPanorama ? "panorama" : "pinhole", label.c_str(), views.size(),
                    outside, rays.size());
        EXPECT_EQ(outside, 0) << name << " " << label;
      }
    }
  }
}

/// Every person of a quarter of the field (a disc of rays of 45.7 deg on the 195 deg lens,
/// 59.3 deg on TUM-VI's) that lies whole on the sensor lies whole in at least one view: its
/// centre and 64 rays of its rim all in that view. 400 centres drawn at random among the rays
/// whose disc is on the sensor (the rim's 64 rays project into the image); the count of people
/// whole in no view is 0, for both sets and every orientation.
TEST(Views, WholePeopleCountedForEveryOrientation) {
  for (const char* name : {"mv_2p4mp_195", "tumvi_512_cam0"}) {
    const auto& l = fishproj::examples::lens(name);
    const auto cam = l.camera();
    const Eigen::Vector2i size(l.width, l.height);
    const double radius = fishproj::lens_field_angle(cam, size) / 8;
    std::vector<std::vector<Eigen::Vector3d>> people;
    for (const Eigen::Vector3d& c : field_rays(l)) {
      if (people.size() == 400) break;
      std::vector<Eigen::Vector3d> disc{c};
      bool on_sensor = true;
      for (int k = 0; k < 64 && on_sensor; ++k) {
        const Eigen::Vector3d p = around(c, radius, 2 * M_PI * k / 64);
        Eigen::Vector2d uv;
        on_sensor = cam.project(p, uv) && uv.x() >= -0.5 && uv.y() >= -0.5 &&
                    uv.x() <= l.width - 0.5 && uv.y() <= l.height - 0.5;
        disc.push_back(p);
      }
      if (on_sensor) people.push_back(disc);
    }
    ASSERT_EQ(people.size(), 400u) << name;
    for (const ViewSet set : {ViewSet::kPanorama, ViewSet::kPinhole}) {
      for (const auto& [label, up] : orientations()) {
        ViewOptions o = options(set);
        o.up = up;
        o.pixels_per_radian = 100;
        const auto views = fishproj::make_views(cam, size, o);
        int cut = 0;
        for (const auto& disc : people) {
          const bool whole =
              std::any_of(views.begin(), views.end(), [&](const CropCamera<double>& v) {
                return std::all_of(disc.begin(), disc.end(),
                                   [&](const Eigen::Vector3d& p) { return sees(v, p); });
              });
          cut += whole ? 0 : 1;
        }
        EXPECT_EQ(cut, 0) << name << (set == ViewSet::kPanorama ? " panorama " : " pinhole ")
                          << label;
      }
    }
  }
}

/// Where up is known, every view but a pole view is upright: its x axis is horizontal and the
/// world's up points up in it (the view's -y half); a panorama's rows are elevations, so the
/// rays of one elevation at any azimuth land on one row. Pole views come at each roll of
/// rolls_deg; with up unknown, the whole set comes at each roll, its views upright for the
/// image's up rolled by that angle.
TEST(Views, ViewsAreUprightWhereUpIsKnown) {
  const auto ds = lens().camera();
  for (const ViewSet set : {ViewSet::kPanorama, ViewSet::kPinhole}) {
    ViewOptions o = options(set);
    const Eigen::Vector3d up = fishproj::up_for_tilt(60 * M_PI / 180);
    o.up = up;
    o.pixels_per_radian = 100;
    const auto views = fishproj::make_views(ds, image_size(), o);
    int poles = 0;
    for (const auto& v : views) {
      const Eigen::Vector3d axis = v.R_crop_cam.row(2).transpose();
      if (std::abs(axis.dot(up)) > 1 - 1e-12) {
        ++poles;
        continue;
      }
      EXPECT_NEAR(v.R_crop_cam.row(0).dot(up), 0, 1e-12);
      EXPECT_LT(v.R_crop_cam.row(1).dot(up), 0);
    }
    if (set == ViewSet::kPanorama) {
      // Looking 60 deg down, the 183 deg field passes 80 deg below the horizon: one nadir view.
      EXPECT_EQ(poles, 1);
      const auto& pano = views.front();
      ASSERT_EQ(pano.projection, fishproj::Projection::kEquidistantCylindrical);
      const Eigen::Matrix3d R_cam_level = fishproj::level_rotation(up).transpose();
      double row = std::nan("");
      for (const double azimuth : {-0.6, -0.2, 0.0, 0.3, 0.7}) {
        const Eigen::Vector3d level(std::sin(azimuth) * std::cos(-0.4), std::sin(-0.4),
                                    std::cos(azimuth) * std::cos(-0.4));
        Eigen::Vector2d uv;
        ASSERT_TRUE(pano.camera.project(pano.R_crop_cam * (R_cam_level * level), uv));
        if (std::isnan(row)) row = uv.y();
        EXPECT_NEAR(uv.y(), row, 1e-9);  // double rounding through the rotations
      }
    }
    o.rolls_deg = {0, 90, 180, 270};
    const auto rolled = fishproj::make_views(ds, image_size(), o);
    EXPECT_EQ(rolled.size(), views.size() + 3 * std::size_t(poles));
    o.up.reset();
    const auto none = fishproj::make_views(ds, image_size(), o);
    std::size_t sum = 0;
    std::vector<CropCamera<double>> ninety;
    for (const double roll : {0.0, 90.0, 180.0, 270.0}) {
      o.rolls_deg = {roll};
      const auto one = fishproj::make_views(ds, image_size(), o);
      sum += one.size();
      if (roll == 90) ninety = one;
    }
    EXPECT_EQ(none.size(), sum);
    // At roll 90 the image's right (+x) is up: every non-pole view has its x axis
    // perpendicular to +x and +x in its upper half.
    for (const auto& v : ninety) {
      const Eigen::Vector3d axis = v.R_crop_cam.row(2).transpose();
      if (std::abs(axis.x()) > 1 - 1e-12) continue;
      EXPECT_NEAR(v.R_crop_cam.row(0).x(), 0, 1e-12);
      EXPECT_LT(v.R_crop_cam.row(1).x(), 0);
    }
  }
}

/// The panorama's columns are azimuth and its rows elevation, both linear at the views'
/// resolution (1e-6 px: double rounding through atan2 and the rotations); a level camera's
/// field leaves a gap behind it, so one view holds it, every sensor ray inside it, and each
/// view pixel maps back to its ray's fisheye pixel.
TEST(Views, PanoramaPixelsAgreeWithTheModels) {
  const auto ds = lens().camera();
  const auto views = fishproj::make_views(ds, image_size(), options(ViewSet::kPanorama));
  ASSERT_EQ(views.size(), 1u);
  const CropCamera<double>& pano = views[0];
  const double ppr = fishproj::lens_pixels_per_radian(ds);
  const auto rays = sensor_rays(2000);
  Eigen::Vector2d uv0;
  ASSERT_TRUE(pano.camera.project(pano.R_crop_cam * rays[0], uv0));
  const Eigen::Vector3d r0 = rays[0];
  for (const Eigen::Vector3d& ray : rays) {
    Eigen::Vector2d uv_fish, uv_pano;
    ASSERT_TRUE(ds.project(ray, uv_fish));
    ASSERT_TRUE(pano.camera.project(pano.R_crop_cam * ray, uv_pano));
    const double daz = std::atan2(ray.x(), ray.z()) - std::atan2(r0.x(), r0.z());
    const double del = std::atan2(ray.y(), std::hypot(ray.x(), ray.z())) -
                       std::atan2(r0.y(), std::hypot(r0.x(), r0.z()));
    EXPECT_NEAR(uv_pano.x() - uv0.x(), ppr * daz, 1e-6);
    EXPECT_NEAR(uv_pano.y() - uv0.y(), ppr * del, 1e-6);
    EXPECT_TRUE(sees(pano, ray));
    const auto back = fishproj::view_point_to_input(pano, ds, uv_pano);
    ASSERT_TRUE(back.has_value());
    EXPECT_NEAR((*back - uv_fish).norm(), 0, 1e-6);
  }
}

/// Pinhole views map their pixels back to the fisheye pixel of their ray (1e-6 px as above).
TEST(Views, PinholePixelsAgreeWithTheModels) {
  const auto ds = lens().camera();
  const auto views = fishproj::make_views(ds, image_size(), options(ViewSet::kPinhole));
  for (const Eigen::Vector3d& ray : sensor_rays(500)) {
    Eigen::Vector2d uv_fish;
    ASSERT_TRUE(ds.project(ray, uv_fish));
    for (const auto& v : views) {
      Eigen::Vector2d uv;
      if (!sees(v, ray)) continue;
      ASSERT_TRUE(v.camera.project(v.R_crop_cam * ray, uv));
      const auto back = fishproj::view_point_to_input(v, ds, uv);
      ASSERT_TRUE(back.has_value());
      EXPECT_NEAR((*back - uv_fish).norm(), 0, 1e-6);
    }
  }
}

/// The exact fisheye box of a view box: the bounding rectangle of 4096 points per side carried
/// through the models one by one (unproject in the view, rotate, project in the fisheye);
/// `whole` tells whether every point could be carried.
Box dense_box(const CropCamera<double>& v, const Box& b, bool* whole = nullptr) {
  const auto ds = lens().camera();
  if (whole) *whole = true;
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e300), hi = -lo;
  const auto corners = b.corners();
  for (std::size_t s = 0; s < 4; ++s) {
    for (int i = 0; i < 4096; ++i) {
      const double t = i / 4096.0;
      Eigen::Vector3d r;
      Eigen::Vector2d q;
      if (!v.camera.unproject((1 - t) * corners[s] + t * corners[(s + 1) % 4], r) ||
          !ds.project(v.R_crop_cam.transpose() * r, q)) {
        if (whole) *whole = false;
        continue;
      }
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
  }
  return Box{lo.x(), lo.y(), hi.x() - lo.x(), hi.y() - lo.y()};
}

/// Person-sized boxes in every view, from the centre to the rim, mapped back with 16 points
/// per side: within 0.1 px of the exact box of their outline on every side and never outside
/// it. The image of a side curves between sample points: the widest gap, printed, is 0.04 px,
/// in views looking 40-60 deg above or below the horizon, where the lens bends sides most. Boxes
/// whose outline leaves the lens's domain in part (views that look past the rim of the field) are
/// left out: their box is the bounding rectangle of the points that map, which the dense outline
/// finds more of.
TEST(Views, BoxesMapBackLikeTheirOutlines) {
  const auto ds = lens().camera();
  int checked = 0;
  double widest_gap = 0;
  for (const ViewSet set : {ViewSet::kPanorama, ViewSet::kPinhole}) {
    const auto views = fishproj::make_views(ds, image_size(), options(set));
    for (const auto& v : views) {
      for (const double fx : {0.1, 0.3, 0.5, 0.7, 0.85}) {
        for (const double fy : {0.35, 0.5}) {
          const Box b{fx * v.width - 60, fy * v.height - 170, 120, 340};
          bool whole = true;
          const Box exact = dense_box(v, b, &whole);
          const auto mapped = fishproj::view_box_to_input(v, ds, image_size(), b);
          if (!whole) continue;
          // Off the sensor: the exact box clipped is empty, and so is the mapping.
          if (exact.x > 1919.5 || exact.x + exact.width < -0.5 || exact.y > 1199.5 ||
              exact.y + exact.height < -0.5) {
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
          EXPECT_LT(mapped->x - x0, 0.1);
          EXPECT_LT(mapped->y - y0, 0.1);
          EXPECT_LT(x1 - mapped->x - mapped->width, 0.1);
          EXPECT_LT(y1 - mapped->y - mapped->height, 0.1);
          widest_gap = std::max({widest_gap, mapped->x - x0, mapped->y - y0,
                                 x1 - mapped->x - mapped->width, y1 - mapped->y - mapped->height});
          ++checked;
        }
      }
    }
  }
  std::printf("%d boxes, widest gap to the dense outline %.2g px\n", checked, widest_gap);
  EXPECT_GT(checked, 100);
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
  o.pixels_per_radian = nan;
  EXPECT_THROW(fishproj::make_views(ds, image_size(), o), std::invalid_argument);
  for (const Eigen::Vector3d& up : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(nan, 1, 0)}) {
    o = {};
    o.up = up;
    EXPECT_THROW(fishproj::make_views(ds, image_size(), o), std::invalid_argument);
  }
  o = {};
  o.rolls_deg = {};
  EXPECT_THROW(fishproj::make_views(ds, image_size(), o), std::invalid_argument);
  o.rolls_deg = {0, nan};
  EXPECT_THROW(fishproj::make_views(ds, image_size(), o), std::invalid_argument);
  // A person of 95 deg fits no 90 deg pinhole view, and needs a pole view wider than 170 deg
  // below an 80 deg panorama.
  o = options(ViewSet::kPinhole);
  o.whole_deg = 95;
  EXPECT_THROW(fishproj::make_views(ds, image_size(), o), std::invalid_argument);
  o.set = ViewSet::kPanorama;
  EXPECT_THROW(fishproj::make_views(ds, image_size(), o), std::invalid_argument);
  EXPECT_THROW(fishproj::make_views(ds, Eigen::Vector2i(0, 10)), std::invalid_argument);
  EXPECT_THROW(fishproj::parse_view_set("cube"), std::invalid_argument);
  EXPECT_EQ(fishproj::parse_view_set("pinhole"), ViewSet::kPinhole);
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

// --- merging one person's detections (fishproj/warp/merge.hpp) ------------------------------

using fishproj::MergeCandidate;
using fishproj::MergeOptions;
using fishproj::MergeRule;

/// The intersection over the smaller box: 1 for a box nested in another (whose intersection
/// over the union is only their area ratio), the share of the smaller one otherwise, 0 apart.
TEST(Merge, IntersectionOverTheSmallerBox) {
  const Box big{0, 0, 100, 200}, nested{20, 30, 40, 80}, half{50, 0, 100, 200};
  EXPECT_DOUBLE_EQ(fishproj::box_ios(big, nested), 1.0);
  EXPECT_DOUBLE_EQ(fishproj::box_iou(big, nested), 40.0 * 80 / (100 * 200));
  EXPECT_DOUBLE_EQ(fishproj::box_ios(big, half), 0.5);
  EXPECT_DOUBLE_EQ(fishproj::box_ios(big, Box{200, 0, 10, 10}), 0.0);
  EXPECT_DOUBLE_EQ(fishproj::box_ios(big, Box{std::nan(""), 0, 10, 10}), 0.0);
  EXPECT_DOUBLE_EQ(fishproj::box_ios(big, Box{10, 10, 0, 10}), 0.0);
}

/// A region of radius `radius_deg` whose centre lies `offset_deg` to the right of the axis.
fishproj::RayRoi region(double offset_deg, double radius_deg) {
  const double a = offset_deg * M_PI / 180;
  fishproj::RayRoi r;
  r.center = Eigen::Vector3d(std::sin(a), 0, std::cos(a));
  r.up = Eigen::Vector3d(0, -1, 0);
  r.radius = radius_deg * M_PI / 180;
  return r;
}

/// The keypoint rule: one person where the hips' rays lie within max_center_share of the
/// smaller radius and the radii within max_radius_ratio, whatever the boxes; two people
/// otherwise, even with nested boxes. Without keypoints on either side, the boxes decide.
TEST(Merge, KeypointRaysOrBoxes) {
  const Box big{0, 0, 100, 200}, nested{20, 30, 40, 80}, apart{300, 0, 100, 200};
  MergeOptions o;
  o.rule = MergeRule::kKeypointRays;  // share 0.5, ratio 1.5
  EXPECT_TRUE(fishproj::same_person({apart, 1, region(0, 20)}, {big, 1, region(9, 21)}, o));
  EXPECT_FALSE(fishproj::same_person({big, 1, region(0, 20)}, {nested, 1, region(11, 20)}, o));
  EXPECT_FALSE(fishproj::same_person({big, 1, region(0, 20)}, {big, 1, region(1, 31)}, o));
  EXPECT_TRUE(fishproj::same_person({big, 1, region(0, 20)}, {nested, 1, std::nullopt}, o));
  EXPECT_FALSE(fishproj::same_person({big, 1, std::nullopt}, {apart, 1, std::nullopt}, o));
  MergeOptions boxes;
  boxes.rule = MergeRule::kSmallerBoxOverlap;
  EXPECT_TRUE(fishproj::same_person({big, 1, region(0, 20)}, {nested, 1, region(11, 20)}, boxes));
  EXPECT_FALSE(fishproj::same_person({apart, 1, region(0, 20)}, {big, 1, region(0, 20)}, boxes));
}

/// Greedy by falling score: the best of each person is kept, in falling score, equals in their
/// order; bad options are errors.
TEST(Merge, KeepsTheBestOfEachPerson) {
  const std::vector<MergeCandidate> c{{Box{0, 0, 100, 200}, 0.5, region(0, 20)},
                                      {Box{5, 5, 100, 200}, 0.9, region(2, 20)},
                                      {Box{80, 0, 100, 200}, 0.7, region(30, 20)},
                                      {Box{500, 0, 100, 200}, 0.7, region(-40, 20)}};
  // The default: the boxes. Box 2 overlaps box 1 by 25 of 100 columns: a second person.
  EXPECT_EQ(fishproj::merge_people(c), (std::vector<std::size_t>{1, 2, 3}));
  MergeOptions o;
  o.rule = MergeRule::kKeypointRays;
  EXPECT_EQ(fishproj::merge_people(c, o), (std::vector<std::size_t>{1, 2, 3}));
  o.rule = MergeRule::kSmallerBoxOverlap;
  o.min_overlap = 0.2;
  EXPECT_EQ(fishproj::merge_people(c, o), (std::vector<std::size_t>{1, 3}));
  for (const double bad : {-0.1, 1.0, std::nan("")}) {
    o.min_overlap = bad;
    EXPECT_THROW(fishproj::merge_people(c, o), std::invalid_argument);
  }
  o = {};
  o.max_center_share = 0;
  EXPECT_THROW(fishproj::merge_people(c, o), std::invalid_argument);
  o = {};
  o.max_radius_ratio = 0.9;
  EXPECT_THROW(fishproj::merge_people(c, o), std::invalid_argument);
}

}  // namespace
