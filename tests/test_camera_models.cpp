// fishproj — wide-angle camera geometry. BSD-3-Clause.
// Properties of every camera model, in float and double: accuracy against a long double
// evaluation, round trips over the full valid field of view (the DS lenses of lenses.hpp up to
// their ~195 degrees, EF up to 179 degrees, EC over the sphere without the poles), and
// identities between models and with OpenCV.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <fishproj/fishproj.hpp>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "camera_test_utils.hpp"
#include "lenses.hpp"

namespace fishproj::test {
namespace {

template <class T>
double eps() {
  return double(std::numeric_limits<T>::epsilon());
}

/// The angle between two directions, accurate also for tiny angles.
inline double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

/// Errors below are in units of eps of T times the error scale of the operation
/// (project_error_scale, unproject_error_scale: one rounding of the input and of the output,
/// carried through the Jacobian). The models take a handful of operations more, each on
/// terms no larger than that scale: measured up to 1.1; 4 leaves room for other compilers'
/// rounding and would still catch a single lost bit in a term.
constexpr double kUlpTolerance = 4;

/// Checks project -> unproject -> project at p, with errors against the scales above.
template <class Model>
struct RoundTrip {
  using T = typename Model::Scalar;
  MaxError angle, px;
  int invalid = 0;

  void run(const Model& cam, const Eigen::Matrix<T, 3, 1>& p) {
    const auto cam_d = cast_model<double>(cam);
    Eigen::Matrix<T, 2, 1> uv, uv2;
    Eigen::Matrix<T, 3, 1> ray;
    if (!cam.project(p, uv) || !cam.unproject(uv, ray) || !cam.project(ray, uv2)) {
      ++invalid;
      angle.update(std::numeric_limits<double>::infinity(),
                   "invalid at " + str(p.template cast<double>()));
      return;
    }
    const Eigen::Vector3d p_d = p.template cast<double>(), ray_d = ray.template cast<double>();
    const Eigen::Vector2d uv_d = uv.template cast<double>();
    // p -> uv rounds uv, which unproject amplifies by ||d ray / d uv||; unproject rounds in
    // turn. uv -> ray -> uv2 likewise.
    const auto ju = closed_form<UnprojectOp>(cam_d, uv_d);
    const auto jp = closed_form<ProjectOp>(cam_d, ray_d);
    const double angle_scale =
        unproject_error_scale(cam_d, uv_d) + ju.d_x.norm() * project_error_scale(cam_d, p_d);
    const double px_scale =
        project_error_scale(cam_d, ray_d) + jp.d_x.norm() * unproject_error_scale(cam_d, uv_d);
    angle.update(angle_between(p_d, ray_d) / (eps<T>() * angle_scale), "point " + str(p_d));
    px.update((uv2 - uv).template cast<double>().norm() / (eps<T>() * px_scale),
              "pixel " + str(uv_d));
  }

  void expect_within_tolerance() const {
    EXPECT_EQ(invalid, 0);
    EXPECT_LT(angle.value, kUlpTolerance) << "unproject(project(p)) vs p, " << angle.where;
    EXPECT_LT(px.value, kUlpTolerance) << "project(unproject(uv)) vs uv, " << px.where;
  }
};

template <class Model>
class CameraModels : public ::testing::Test {};
TYPED_TEST_SUITE(CameraModels, AllModels);

constexpr int kSamples = 1000;  // per parameter set and band

TYPED_TEST(CameraModels, AccurateToTheLastBitsAgainstLongDouble) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  MaxError uv_err, ray_err;
  Rng rng(1);
  for (const auto& k : SpecOf<Model>::param_sets()) {
    const Model cam(k.template cast<T>());
    for (const Band band : {Band::kAll, Band::kBoundary}) {
      for (int i = 0; i < kSamples; ++i) {
        const Eigen::Matrix<T, 3, 1> p = sample_point<Model>(rng, k, band).template cast<T>();
        Eigen::Matrix<T, 2, 1> uv;
        Eigen::Matrix<T, 3, 1> ray;
        ASSERT_TRUE(cam.project(p, uv) && cam.unproject(uv, ray));
        uv_err.update(rounding_error<ProjectOp>(cam, p), "point " + str(p.template cast<double>()));
        ray_err.update(rounding_error<UnprojectOp>(cam, uv),
                       "pixel " + str(uv.template cast<double>()));
        EXPECT_NEAR(double(ray.norm()), 1.0, 4 * eps<T>()) << "a ray is unit";
      }
    }
  }
  EXPECT_LT(uv_err.value, kUlpTolerance) << "project, " << uv_err.where;
  EXPECT_LT(ray_err.value, kUlpTolerance) << "unproject, " << ray_err.where;
}

TYPED_TEST(CameraModels, RoundTripsOverTheWholeDomain) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  RoundTrip<Model> check;
  Rng rng(2);
  for (const auto& k : SpecOf<Model>::param_sets()) {
    const Model cam(k.template cast<T>());
    for (const Band band : {Band::kAll, Band::kBoundary}) {
      for (int i = 0; i < kSamples; ++i) {
        check.run(cam, sample_point<Model>(rng, k, band).template cast<T>());
      }
    }
  }
  check.expect_within_tolerance();
}

/// Every pixel of the unprojection domain unprojects to a ray that projects back onto it;
/// DS is the exception the paper's bounds make: its r^2 bound (alpha > 0.5) and its whole
/// image plane (alpha <= 0.5) reach rays beyond the w2 cone of the projection, which
/// project() then rejects.
TYPED_TEST(CameraModels, UnprojectionDomainProjectsBack) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  constexpr bool kIsDs = std::is_same_v<RebindT<Model, double>, DoubleSphere<double>>;
  MaxError px_err;
  Rng rng(3);
  for (const auto& k : SpecOf<Model>::param_sets()) {
    const Model cam(k.template cast<T>());
    const auto cam_d = cast_model<double>(cam);
    for (int i = 0; i < kSamples; ++i) {
      const Eigen::Matrix<T, 2, 1> uv = sample_pixel<Model>(rng, k).template cast<T>();
      Eigen::Matrix<T, 3, 1> ray;
      Eigen::Matrix<T, 2, 1> uv2;
      ASSERT_TRUE(cam.unproject(uv, ray)) << str(uv.template cast<double>());
      if (!cam.project(ray, uv2)) {
        ASSERT_TRUE(kIsDs) << "pixel " << str(uv.template cast<double>());
        if constexpr (kIsDs) {
          const double theta = std::acos(double(ray.z()));
          EXPECT_GE(theta, SpecOf<Model>::max_angle(k) - 1e3 * eps<T>())
              << "a ray inside the cone was rejected";
        }
        continue;
      }
      const Eigen::Vector2d uv_d = uv.template cast<double>();
      const Eigen::Vector3d ray_d = ray.template cast<double>();
      const double scale =
          project_error_scale(cam_d, ray_d) +
          closed_form<ProjectOp>(cam_d, ray_d).d_x.norm() * unproject_error_scale(cam_d, uv_d);
      px_err.update((uv2 - uv).template cast<double>().norm() / (eps<T>() * scale),
                    "pixel " + str(uv_d));
    }
  }
  EXPECT_LT(px_err.value, kUlpTolerance) << px_err.where;
}

/// The DS lenses of lenses.hpp (TUM-VI, dscamera and the paper-like sensors): every direction
/// up to half their field of view (~195 degrees) and beyond, to the edge of the model's
/// domain, and every pixel of their sensors that unprojects, round-trip.
TYPED_TEST(CameraModels, DoubleSphereLensesRoundTripOverTheirFieldOfView) {
  using T = typename TypeParam::Scalar;
  if constexpr (std::is_same_v<RebindT<TypeParam, double>, DoubleSphere<double>>) {
    for (const auto& lens : examples::kLenses) {
      SCOPED_TRACE(lens.name);
      const auto cam = lens.camera<T>();
      const double max_angle = Spec<DoubleSphere<double>>::max_angle(lens.params());
      ASSERT_GT(max_angle, lens.approx_fov_deg / 2 * kDeg) << "the lens's field of view fits";
      RoundTrip<DoubleSphere<T>> check;
      Rng rng(4);
      for (int i = 0; i < kSamples; ++i) {
        const double theta = i * (max_angle - kMargin) / (kSamples - 1);
        const double phi = uniform(rng, -kPi, kPi);
        const Eigen::Vector3d p(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                                std::cos(theta));
        check.run(cam, (p * std::pow(10.0, uniform(rng, -1, 1))).template cast<T>());
      }
      // The sensor, every 16th pixel: each that unprojects (the corners of the larger sensors
      // lie outside the image circle) comes back.
      int unprojected = 0;
      for (int v = 0; v < lens.height; v += 16) {
        for (int u = 0; u < lens.width; u += 16) {
          Eigen::Matrix<T, 3, 1> ray;
          if (!cam.unproject(Eigen::Matrix<T, 2, 1>(T(u), T(v)), ray)) continue;
          ++unprojected;
          check.run(cam, ray);
        }
      }
      EXPECT_GT(unprojected, lens.width * lens.height / 256 / 2);
      check.expect_within_tolerance();
    }
  }
}

/// EF up to 179 degrees and beyond; EC over the whole sphere, down every power of ten onto its
/// poles (the domain ends at eps).
TYPED_TEST(CameraModels, EquidistantTo179DegreesAndCylinderNearItsPoles) {
  using Model = TypeParam;
  using T = typename Model::Scalar;
  using ModelD = RebindT<Model, double>;
  RoundTrip<Model> check;
  const Model cam(SpecOf<Model>::param_sets()[0].template cast<T>());
  if constexpr (std::is_same_v<ModelD, Equidistant<double>>) {
    for (const double deg : {90.0, 120.0, 150.0, 170.0, 179.0, 179.9}) {
      for (const double phi : {0.0, 1.0, 2.0, -2.5}) {
        const double theta = deg * kDeg;
        check.run(cam, Eigen::Vector3d(std::sin(theta) * std::cos(phi),
                                       std::sin(theta) * std::sin(phi), std::cos(theta))
                           .template cast<T>());
      }
    }
  }
  if constexpr (SpecOf<Model>::kShape == Shape::kCylinder) {
    for (double d = 0.1; d > 1e3 * eps<T>(); d *= 0.1) {
      for (const double y : {1.0, -1.0}) {
        check.run(cam, Eigen::Vector3d(0.6 * d, y, 0.8 * d).template cast<T>());
        check.run(cam, Eigen::Vector3d(-d, y, -d).template cast<T>());
      }
    }
  }
  check.expect_within_tolerance();
}

// ---- Identities ------------------------------------------------------------------------------

/// Relative closeness of two results: rounding differs between two formulas of the same map
/// by a few ulp of the terms; 1e-13 relative leaves room for the conditioning at the samples.
constexpr double kIdentityTolerance = 1e-13;

template <class A, class B>
void expect_same_model(const A& a, const B& b, const std::vector<Eigen::Vector3d>& points) {
  for (const auto& p : points) {
    SCOPED_TRACE(str(p));
    const auto ea = closed_form<ProjectOp>(a, p);
    const auto eb = closed_form<ProjectOp>(b, p);
    ASSERT_TRUE(ea.valid && eb.valid);
    EXPECT_LT((ea.y - eb.y).norm(), kIdentityTolerance * eb.y.norm());
    EXPECT_LT((ea.d_x - eb.d_x).norm(), kIdentityTolerance * eb.d_x.norm());
    EXPECT_LT((ea.d_k.template leftCols<4>() - eb.d_k.template leftCols<4>()).norm(),
              kIdentityTolerance * eb.d_k.template leftCols<4>().norm());
    const auto ua = closed_form<UnprojectOp>(a, eb.y);
    const auto ub = closed_form<UnprojectOp>(b, eb.y);
    ASSERT_TRUE(ua.valid && ub.valid);
    EXPECT_LT((ua.y - ub.y).norm(), kIdentityTolerance);
    EXPECT_LT((ua.d_x - ub.d_x).norm(), kIdentityTolerance * ub.d_x.norm());
    EXPECT_LT((ua.d_k.template leftCols<4>() - ub.d_k.template leftCols<4>()).norm(),
              kIdentityTolerance * ub.d_k.template leftCols<4>().norm());
  }
}

/// Points less than max_deg off the axis, at several distances.
std::vector<Eigen::Vector3d> points_within(double max_deg, int n) {
  Rng rng(5);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < n; ++i) {
    const double theta = uniform(rng, 0, max_deg * kDeg), phi = uniform(rng, -kPi, kPi);
    points.push_back(Eigen::Vector3d(std::sin(theta) * std::cos(phi),
                                     std::sin(theta) * std::sin(phi), std::cos(theta)) *
                     std::pow(10.0, uniform(rng, -1, 1)));
  }
  return points;
}

TEST(CameraIdentities, DoubleSphereWithZeroXiAndAlphaIsThePinhole) {
  const Eigen::Vector4d k(500, 480, 320, 240);
  Eigen::Matrix<double, 6, 1> k_ds;
  k_ds << k, 0, 0;
  expect_same_model(DoubleSphere<double>(k_ds), Pinhole<double>(k), points_within(89, 500));
}

TEST(CameraIdentities, KannalaBrandtWithZeroKIsTheEquidistant) {
  const Eigen::Vector4d k(300, 310, 640, 480);
  Eigen::Matrix<double, 8, 1> k_kb;
  k_kb << k, 0, 0, 0, 0;
  expect_same_model(KannalaBrandt4<double>(k_kb), Equidistant<double>(k), points_within(179, 500));
}

/// Runs cv::projectPoints or cv::fisheye::projectPoints (rvec = tvec = 0) on points and
/// returns the pixels and the 2N x M Jacobian.
template <class F>
std::pair<std::vector<cv::Point2d>, cv::Mat> opencv_project(const std::vector<Eigen::Vector3d>& ps,
                                                            F&& project) {
  std::vector<cv::Point3d> object;
  for (const auto& p : ps) object.emplace_back(p.x(), p.y(), p.z());
  std::vector<cv::Point2d> image;
  cv::Mat jacobian;
  project(object, image, jacobian);
  return {image, jacobian};
}

/// A model against OpenCV: pixels, d uv / d point (OpenCV's tvec columns, the point being
/// p + tvec) and d uv / d params (its f, c and distortion columns, in the model's order).
/// OpenCV evaluates theta as atan(r) and its Jacobians by its own chain rule: the results
/// agree to rounding, 1e-12 relative.
template <class Model>
void expect_matches_opencv(const Model& cam, const std::vector<Eigen::Vector3d>& points,
                           const std::vector<cv::Point2d>& image, const cv::Mat& jacobian,
                           int tvec_col, const std::vector<int>& param_cols) {
  constexpr double kTol = 1e-12;
  for (size_t i = 0; i < points.size(); ++i) {
    SCOPED_TRACE(str(points[i]));
    const auto e = closed_form<ProjectOp>(cam, points[i]);
    ASSERT_TRUE(e.valid);
    EXPECT_LT((e.y - Eigen::Vector2d(image[i].x, image[i].y)).norm(), kTol * e.y.norm());
    Eigen::Matrix<double, 2, 3> d_p;
    Eigen::Matrix<double, 2, Model::kNumParams> d_k;
    for (int r = 0; r < 2; ++r) {
      for (int c = 0; c < 3; ++c) d_p(r, c) = jacobian.at<double>(2 * i + r, tvec_col + c);
      for (int c = 0; c < Model::kNumParams; ++c) {
        d_k(r, c) = jacobian.at<double>(2 * i + r, param_cols[c]);
      }
    }
    EXPECT_LT((e.d_x - d_p).norm(), kTol * d_p.norm());
    EXPECT_LT((e.d_k - d_k).norm(), kTol * d_k.norm());
  }
}

cv::Matx33d camera_matrix(const Eigen::Vector4d& k) {
  return cv::Matx33d(k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1);
}

TEST(CameraIdentities, PinholeMatchesOpenCvProjectPoints) {
  const Eigen::Vector4d k(500, 480, 320, 240);
  const auto points = points_within(85, 300);
  const auto [image, jacobian] = opencv_project(points, [&](auto& obj, auto& img, auto& jac) {
    cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), camera_matrix(k), cv::noArray(),
                      img, jac);
  });
  // Columns: rvec 0-2, tvec 3-5, fx fy 6-7, cx cy 8-9, distortion after.
  expect_matches_opencv(Pinhole<double>(k), points, image, jacobian, 3, {6, 7, 8, 9});
}

/// cv::fisheye Jacobian columns: fx fy 0-1, cx cy 2-3, k1..k4 4-7, rvec 8-10, tvec 11-13,
/// skew 14. OpenCV's fisheye uses atan(r), valid below 90 degrees only.
void expect_kb4_matches_opencv_fisheye(const Eigen::Matrix<double, 8, 1>& k) {
  const Eigen::Vector4d intrinsics = k.head<4>();
  const cv::Vec4d d(k[4], k[5], k[6], k[7]);
  const auto points = points_within(89, 300);
  const auto [image, jacobian] = opencv_project(points, [&](auto& obj, auto& img, auto& jac) {
    cv::fisheye::projectPoints(obj, img, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0),
                               camera_matrix(intrinsics), d, 0, jac);
  });
  expect_matches_opencv(KannalaBrandt4<double>(k), points, image, jacobian, 11,
                        {0, 1, 2, 3, 4, 5, 6, 7});
  if (k.tail<4>().isZero()) {
    expect_matches_opencv(Equidistant<double>(intrinsics), points, image, jacobian, 11,
                          {0, 1, 2, 3});
  }
  // And back: cv::fisheye::undistortPoints gives (x/z, y/z) of the ray, by its own iteration
  // to 1e-8 in theta_d: the directions agree to about that.
  std::vector<cv::Point2d> undistorted;
  cv::fisheye::undistortPoints(image, undistorted, camera_matrix(intrinsics), d);
  const KannalaBrandt4<double> cam(k);
  for (size_t i = 0; i < points.size(); ++i) {
    Eigen::Vector3d ray;
    ASSERT_TRUE(cam.unproject(Eigen::Vector2d(image[i].x, image[i].y), ray));
    const Eigen::Vector3d cv_ray = Eigen::Vector3d(undistorted[i].x, undistorted[i].y, 1);
    EXPECT_LT(angle_between(ray, cv_ray), 1e-7) << str(points[i]);
  }
}

TEST(CameraIdentities, EquidistantMatchesOpenCvFisheyeWithZeroK) {
  Eigen::Matrix<double, 8, 1> k;
  k << 300, 310, 640, 480, 0, 0, 0, 0;
  expect_kb4_matches_opencv_fisheye(k);
}

TEST(CameraIdentities, KannalaBrandtMatchesOpenCvFisheye) {
  for (const auto& k : Spec<KannalaBrandt4<double>>::param_sets()) {
    SCOPED_TRACE(str(k));
    expect_kb4_matches_opencv_fisheye(k);
  }
}

}  // namespace
}  // namespace fishproj::test
