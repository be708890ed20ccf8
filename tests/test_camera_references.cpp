// fishproj — wide-angle camera geometry. BSD-3-Clause.
// The DS, CC and EC models against references that share no code and no formula with them:
// values worked out by hand, DS rebuilt from its two-sphere construction step by step (and, with
// alpha = 0, OpenCV's Mei model where OpenCV has it), CC and EC from azimuth and elevation.
// Round trips and Jacobian checks elsewhere pass for a model that is consistently wrong; these
// do not.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <fishproj/fishproj.hpp>
#include <iostream>
#include <random>
#include <vector>

#ifdef FISHPROJ_HAVE_CV_OMNIDIR
#include <opencv2/ccalib/omnidir.hpp>
#include <opencv2/core.hpp>
#endif

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using Vector6d = Eigen::Matrix<double, 6, 1>;
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;

Vector6d ds_params(double xi, double alpha) {
  Vector6d k;
  k << 400, 380, 640.5, 480.25, xi, alpha;
  return k;
}

// ---------------------------------------------------------------------------------------------
// Double sphere from its construction (Usenko, Demmel, Cremers, "The Double Sphere Camera
// Model", 3DV 2018, Fig. 2): the point goes onto a first unit sphere; the centre of a second
// unit sphere lies xi behind the first one's, on the axis, and the point on the first sphere
// goes onto the second as seen from there; a pinhole whose centre lies c = alpha / (1 - alpha)
// behind the second sphere's centre, with focal lengths f / (1 - alpha), images that point.

struct TwoSpheres {
  double fx, fy, cx, cy, xi, alpha;
  explicit TwoSpheres(const Vector6d& k)
      : fx(k[0]), fy(k[1]), cx(k[2]), cy(k[3]), xi(k[4]), alpha(k[5]) {}
  double c() const { return alpha / (1 - alpha); }
  /// How far down the second sphere the pinhole sees: to s2z = -c from inside the sphere
  /// (c <= 1; below that the points lie behind the pinhole), to the tangent circle s2z = -1 / c
  /// from outside (beyond it the rays leave the sphere: the image folds back).
  double rim_s2z() const { return -std::min(c(), 1 / c()); }

  bool project(const Vector3d& p, Vector2d& uv) const {
    const Vector3d s1 = p.normalized();
    const Vector3d s2 = (s1 + Vector3d(0, 0, xi)).normalized();  // seen from the second centre
    if (!(s2.z() > rim_s2z())) return false;
    const double depth = s2.z() + c();  // along the axis from the pinhole centre
    uv = Vector2d(fx / (1 - alpha) * s2.x() / depth + cx, fy / (1 - alpha) * s2.y() / depth + cy);
    return true;
  }

  /// The pixel's ray from the pinhole centre C = (0, 0, -c) meets the second sphere at
  /// C + t d, |C + t d| = 1; of the two roots, the far one is the point that project() images
  /// (the near one is the back of the sphere, hidden from the pinhole when c > 1 and behind it
  /// when c < 1). Back onto the first sphere: s1 = lambda s2 - (0, 0, xi) with |s1| = 1.
  bool unproject(const Vector2d& uv, Vector3d& ray) const {
    const Vector3d d((uv.x() - cx) * (1 - alpha) / fx, (uv.y() - cy) * (1 - alpha) / fy, 1);
    const double cc = c(), d2 = d.squaredNorm();
    const double disc = cc * cc - d2 * (cc * cc - 1);
    if (disc < 0) return false;  // the ray misses the sphere
    const double t = (cc + std::sqrt(disc)) / d2;
    const Vector3d s2 = Vector3d(0, 0, -cc) + t * d;
    const double lambda = xi * s2.z() + std::sqrt(xi * xi * s2.z() * s2.z() - xi * xi + 1);
    ray = lambda * s2 - Vector3d(0, 0, xi);
    return true;
  }

  /// The angle off +z of the rim: the point of the rim circle on the second sphere, carried back
  /// onto the first.
  double rim_angle() const {
    const double s2z = rim_s2z();
    const double lambda = xi * s2z + std::sqrt(xi * xi * s2z * s2z - xi * xi + 1);
    return std::acos(std::clamp(lambda * s2z - xi, -1.0, 1.0));
  }
};

/// A direction theta off +z at azimuth phi around it.
Vector3d direction(double theta, double phi) {
  return Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                  std::cos(theta));
}

/// xi = 0, alpha = 0.5 is the stereographic projection r = 2 f tan(theta / 2), and xi = 1,
/// alpha = 0 is the stereographic projection of half that focal length: values by hand.
TEST(DoubleSphereReference, StereographicSpecialCasesByHand) {
  const fishproj::DoubleSphere<double> stereo(ds_params(0, 0.5)), unified(ds_params(1, 0));
  const double fx = 400, fy = 380, cx = 640.5, cy = 480.25;
  struct Case {
    Vector3d point;
    Vector2d stereo_uv, unified_uv;
  };
  const double t225 = std::sqrt(2.0) - 1;  // tan(22.5 deg)
  const double t60 = std::sqrt(3.0);       // tan(60 deg), 120 deg off the axis
  const std::vector<Case> cases = {
      {{0, 0, 2}, {cx, cy}, {cx, cy}},
      {{3, 0, 0}, {cx + 2 * fx, cy}, {cx + fx, cy}},                // 90 deg: tan(45 deg) = 1
      {{0, 1, 1}, {cx, cy + 2 * fy * t225}, {cx, cy + fy * t225}},  // 45 deg
      {{0, -1, 1}, {cx, cy - 2 * fy * t225}, {cx, cy - fy * t225}},
      {{-std::sqrt(3.0), 0, -1}, {cx - 2 * fx * t60, cy}, {cx - fx * t60, cy}},  // 120 deg
  };
  for (const Case& c : cases) {
    Vector2d uv;
    ASSERT_TRUE(stereo.project(c.point, uv)) << c.point.transpose();
    // The model's arithmetic against the hand values: a few roundings of pixel values up to
    // ~2000 (1 ulp there is 2.3e-13).
    EXPECT_LT((uv - c.stereo_uv).norm(), 1e-11) << c.point.transpose();
    ASSERT_TRUE(unified.project(c.point, uv)) << c.point.transpose();
    EXPECT_LT((uv - c.unified_uv).norm(), 1e-11) << c.point.transpose();
    Vector3d ray;
    ASSERT_TRUE(stereo.unproject(c.stereo_uv, ray));
    EXPECT_LT((ray - c.point.normalized()).norm(), 1e-14) << c.point.transpose();  // ~10 ulps
  }
}

/// Parameter sets: the real lenses of lenses.hpp (xi < 0, alpha > 0.5) and each other sign
/// combination, with alpha on both sides of 0.5.
std::vector<Vector6d> ds_sets() {
  return {ds_params(-0.172, 0.593), ds_params(-0.02, 0.56), ds_params(-0.10, 0.62),
          ds_params(0.5, 0.3),      ds_params(0.8, 0.7),    ds_params(-0.5, 0.2),
          ds_params(0.2, 0.5),      ds_params(0, 0)};
}

/// The model equals the two-sphere construction at random points over its whole projection
/// domain, and unprojects the construction's pixels to the construction's rays.
TEST(DoubleSphereReference, EqualsTheTwoSphereConstruction) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> unit(0, 1);
  double worst_px = 0, worst_ray = 0;
  for (const Vector6d& k : ds_sets()) {
    const fishproj::DoubleSphere<double> cam(k);
    const TwoSpheres ref(k);
    int compared = 0;
    for (int i = 0; i < 2000; ++i) {
      const double theta = std::acos(1 - 2 * unit(rng)), phi = 2 * kPi * unit(rng);
      const Vector3d p = direction(theta, phi) * std::exp(6 * unit(rng) - 3);
      Vector2d uv, uv_ref;
      if (!cam.project(p, uv)) continue;
      // Every point the model accepts lies inside the construction's domain.
      ASSERT_TRUE(ref.project(p, uv_ref)) << k.transpose() << " theta " << theta / kDeg;
      worst_px =
          std::max(worst_px, (uv - uv_ref).norm() / (1 + (uv_ref - Vector2d(k[2], k[3])).norm()));
      Vector3d ray, ray_ref;
      ASSERT_TRUE(cam.unproject(uv_ref, ray)) << k.transpose();
      ASSERT_TRUE(ref.unproject(uv_ref, ray_ref)) << k.transpose();
      worst_ray = std::max(worst_ray, (ray - ray_ref).norm());
      EXPECT_LT((ray_ref - p.normalized()).norm(), 1e-9);  // the reference's own round trip
      ++compared;
    }
    EXPECT_GT(compared, 200) << k.transpose();
  }
  std::cout << "DS vs two spheres: pixel error relative to (1 + radius) " << worst_px
            << ", ray error " << worst_ray << "\n";
  // Measured (g++ 12, x86-64): 2.0e-13 relative pixel error, 3.7e-14 on the rays
  // (largest near the rim, where the inverse is worst conditioned); the bounds leave a factor
  // of 10 for other compilers' contractions and libm.
  EXPECT_LT(worst_px, 2e-12);
  EXPECT_LT(worst_ray, 4e-13);
}

/// The model's projection domain, z > -w2 |p| with the paper's w2, against the rim of the
/// construction. The paper's rim is exact where xi = 0 or lambda = 1 on the rim and lies
/// inside the construction's rim for every parameter set here (the model rejects a thin ring
/// of rays it could project correctly, at most 18 deg for xi = 0.8, alpha = 0.7; 0.9 deg for
/// the real lenses), so no ray the model accepts is outside the construction's domain. Its flag
/// switches at the paper's rim, which is computed here from the paper, not the model.
TEST(DoubleSphereReference, DomainLiesInsideTheConstructionsRim) {
  for (const Vector6d& k : ds_sets()) {
    const fishproj::DoubleSphere<double> cam(k);
    const TwoSpheres ref(k);
    const double xi = k[4], alpha = k[5];
    const double w1 = alpha <= 0.5 ? alpha / (1 - alpha) : (1 - alpha) / alpha;
    const double paper_rim = std::acos(-(w1 + xi) / std::sqrt(2 * w1 * xi + xi * xi + 1));
    const double rim = ref.rim_angle();
    std::cout << "xi " << xi << " alpha " << alpha << ": rim " << rim / kDeg
              << " deg (two spheres), " << paper_rim / kDeg << " deg (paper)\n";
    // 1e-12 rad: the two closed forms agree to rounding where they coincide.
    EXPECT_LE(paper_rim, rim + 1e-12) << k.transpose();
    for (double phi : {0.0, 1.0, 2.5, 4.0}) {
      Vector2d uv;
      // 1e-6 rad either side: far above the rounding of the rim (1e-15), far below any sampling
      // of the field.
      if (paper_rim > 1e-6 && paper_rim < kPi - 1e-6) {
        EXPECT_TRUE(cam.project(direction(paper_rim - 1e-6, phi), uv)) << k.transpose();
        EXPECT_FALSE(cam.project(direction(paper_rim + 1e-6, phi), uv)) << k.transpose();
      }
      if (rim < kPi - 1e-6) {
        EXPECT_FALSE(ref.project(direction(rim + 1e-6, phi), uv)) << k.transpose();
      }
      EXPECT_TRUE(ref.project(direction(rim - 1e-6, phi), uv)) << k.transpose();
    }
  }
}

#ifdef FISHPROJ_HAVE_CV_OMNIDIR
/// With alpha = 0 the model is Mei's unified model without distortion, which OpenCV's
/// cv::omnidir implements independently.
TEST(DoubleSphereReference, AlphaZeroMatchesCvOmnidir) {
  for (double xi : {0.0, 0.3, 0.9}) {
    const Vector6d k = ds_params(xi, 0);
    const fishproj::DoubleSphere<double> cam(k);
    const cv::Matx33d K(k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1);
    const cv::Mat D = cv::Mat::zeros(1, 4, CV_64F);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> unit(0, 1);
    std::vector<cv::Vec3d> points;
    std::vector<Vector2d> ours;
    while (points.size() < 500) {
      const Vector3d p = direction(std::acos(1 - 2 * unit(rng)), 2 * kPi * unit(rng));
      Vector2d uv;
      if (!cam.project(p, uv)) continue;
      points.emplace_back(p.x(), p.y(), p.z());
      ours.push_back(uv);
    }
    std::vector<cv::Vec2d> cv_uv;
    cv::omnidir::projectPoints(points, cv_uv, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, xi, D);
    double worst = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Vector2d theirs(cv_uv[i][0], cv_uv[i][1]);
      worst =
          std::max(worst, (theirs - ours[i]).norm() / (1 + (theirs - Vector2d(k[2], k[3])).norm()));
    }
    std::cout << "xi " << xi << ": relative pixel difference to cv::omnidir " << worst << "\n";
    // The same formula in another order: measured at most 1.2e-15 relative (g++ 12); the
    // bound leaves a factor of about 10.
    EXPECT_LT(worst, 1e-14) << "xi " << xi;
  }
}
#else
TEST(DoubleSphereReference, AlphaZeroMatchesCvOmnidir) {
  GTEST_SKIP() << "OpenCV without the ccalib module (opencv-contrib): no cv::omnidir";
}
#endif

// ---------------------------------------------------------------------------------------------
// The cylindrical models from azimuth phi (around the y axis, from +z towards +x) and elevation
// psi (towards +y, the image's down): direction (cos psi sin phi, sin psi, cos psi cos phi).
// CC: u = fx phi + cx, v = fy tan(psi) + cy. EC: u = fx phi + cx, v = fy psi + cy.

Vector3d azimuth_elevation(double phi, double psi) {
  return Vector3d(std::cos(psi) * std::sin(phi), std::sin(psi), std::cos(psi) * std::cos(phi));
}

const Eigen::Vector4d kCyl(300, 290, 500.5, 250.25);

/// Points whose azimuth and elevation are known by hand.
TEST(CylinderReference, HandValues) {
  const fishproj::CentralCylindrical<double> cc(kCyl);
  const fishproj::EquidistantCylindrical<double> ec(kCyl);
  const double fx = kCyl[0], fy = kCyl[1], cx = kCyl[2], cy = kCyl[3];
  struct Case {
    Vector3d point;
    double phi, tan_psi, psi;
  };
  const std::vector<Case> cases = {
      {{0, 0, 5}, 0, 0, 0},
      {{1, std::sqrt(2.0), 1}, kPi / 4, 1, kPi / 4},
      {{2, 0, 0}, kPi / 2, 0, 0},
      {{-std::sqrt(3.0), -1, -1}, -2 * kPi / 3, -0.5, std::atan(-0.5)},  // behind, left, up
      {{0, 3, -std::sqrt(3.0)}, kPi, std::sqrt(3.0), kPi / 3},           // on the seam
  };
  for (const Case& c : cases) {
    Vector2d uv;
    ASSERT_TRUE(cc.project(c.point, uv)) << c.point.transpose();
    // A few roundings of pixel values up to ~1500 (1 ulp there is 2.3e-13).
    EXPECT_LT((uv - Vector2d(fx * c.phi + cx, fy * c.tan_psi + cy)).norm(), 1e-11)
        << "CC " << c.point.transpose();
    ASSERT_TRUE(ec.project(c.point, uv)) << c.point.transpose();
    EXPECT_LT((uv - Vector2d(fx * c.phi + cx, fy * c.psi + cy)).norm(), 1e-11)
        << "EC " << c.point.transpose();
    Vector3d ray;
    ASSERT_TRUE(ec.unproject(Vector2d(fx * c.phi + cx, fy * c.psi + cy), ray));
    EXPECT_LT((ray - c.point.normalized()).norm(), 1e-14) << c.point.transpose();  // ~10 ulps
    ASSERT_TRUE(cc.unproject(Vector2d(fx * c.phi + cx, fy * c.tan_psi + cy), ray));
    EXPECT_LT((ray - c.point.normalized()).norm(), 1e-14) << c.point.transpose();
  }
}

/// Random azimuths over the whole circle and elevations up to 85 deg: the pixel from the
/// formulas of azimuth and elevation, and the ray of that pixel.
TEST(CylinderReference, AzimuthAndElevationOverTheSphere) {
  const fishproj::CentralCylindrical<double> cc(kCyl);
  const fishproj::EquidistantCylindrical<double> ec(kCyl);
  const double fx = kCyl[0], fy = kCyl[1], cx = kCyl[2], cy = kCyl[3];
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> azimuth(-kPi + 1e-9, kPi - 1e-9),
      elevation(-85 * kDeg, 85 * kDeg), log_scale(-3, 3);
  double worst_px = 0, worst_ray = 0;
  for (int i = 0; i < 5000; ++i) {
    const double phi = azimuth(rng), psi = elevation(rng);
    const Vector3d dir = azimuth_elevation(phi, psi);
    const Vector3d p = dir * std::exp(log_scale(rng));
    const Vector2d cc_uv(fx * phi + cx, fy * std::tan(psi) + cy),
        ec_uv(fx * phi + cx, fy * psi + cy);
    Vector2d uv;
    ASSERT_TRUE(cc.project(p, uv));
    worst_px = std::max(worst_px, (uv - cc_uv).norm());
    ASSERT_TRUE(ec.project(p, uv));
    worst_px = std::max(worst_px, (uv - ec_uv).norm());
    Vector3d ray;
    ASSERT_TRUE(cc.unproject(cc_uv, ray));
    worst_ray = std::max(worst_ray, (ray - dir).norm());
    ASSERT_TRUE(ec.unproject(ec_uv, ray));
    worst_ray = std::max(worst_ray, (ray - dir).norm());
  }
  std::cout << "CC / EC vs azimuth and elevation: pixel error " << worst_px << ", ray error "
            << worst_ray << "\n";
  // Measured: 1.4e-12 px (pixels up to fy tan(85 deg) = 3300, where 1 ulp is 4.5e-13) and
  // 6.8e-16 on the rays; the bounds leave a factor of about 10.
  EXPECT_LT(worst_px, 1.5e-11);
  EXPECT_LT(worst_ray, 7e-15);
}

}  // namespace
