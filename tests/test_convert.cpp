// Model-to-model conversion: exact cases (a model into itself, EF into KB4, PH into DS) end at
// rounding level; a typical 190 deg Kannala-Brandt lens goes to DS and back under 0.1 px RMS;
// the fit's cost function uses the models' closed-form Jacobians correctly; bad input throws;
// a polynomial source followed beyond its lens warns, `best` picks the model that fits a T265
// lens, a DS lens goes to EUCM, UCM and FOV within the errors the fits report, and the
// parameter ranges of calibration and conversion (one table) are each model's own validity.
#include <ceres/autodiff_cost_function.h>
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fishproj/calib/convert.hpp>
#include <fishproj/fishproj.hpp>
#include <limits>
#include <random>
#include <vector>

#include "lenses.hpp"

using fishproj::ConversionOptions;
using fishproj::ConversionResult;
using fishproj::convert_camera;

namespace {

/// TUM-VI 512x512 cam0 as published with the dataset ("pinhole-equi", i.e. KB4): a typical
/// 190-195 deg fisheye.
fishproj::KannalaBrandt4<double> tumvi_kb4() {
  Eigen::Matrix<double, 8, 1> k;
  k << 190.97847715128717, 190.9733070521226, 254.93170605935475, 256.8974428996504,
      0.0034823894022493434, 0.0007150348452162257, -0.0020532361418706202, 0.00020293673591811182;
  return fishproj::KannalaBrandt4<double>(k);
}

/// RMS and max of |a(ray) - b(ray)| in pixels over the rays of b's valid pixels on a grid,
/// up to max_angle_deg off the axis.
template <class A, class B>
std::pair<double, double> pixel_difference(const A& a, const B& b, int w, int h,
                                           double max_angle_deg) {
  double sum = 0, max = 0;
  int n = 0;
  for (int v = 0; v < h; v += 4) {
    for (int u = 0; u < w; u += 4) {
      Eigen::Vector3d ray;
      Eigen::Vector2d uv_a, uv_b;
      if (!b.unproject(Eigen::Vector2d(u, v), ray) || !b.project(ray, uv_b)) continue;
      if (std::acos(ray.z()) * 180 / M_PI > max_angle_deg) continue;
      EXPECT_TRUE(a.project(ray, uv_a)) << "u " << u << " v " << v;
      const double e = (uv_a - uv_b).norm();
      sum += e * e;
      max = std::max(max, e);
      ++n;
    }
  }
  EXPECT_GT(n, 0);
  return {std::sqrt(sum / std::max(n, 1)), max};
}

void expect_consistent_report(const ConversionResult& r) {
  int in_bands = 0;
  double max = 0;
  for (const auto& b : r.bands) {
    in_bands += b.samples;
    EXPECT_LE(b.rms_px, b.max_px + 1e-300);
    max = std::max(max, b.max_px);
  }
  EXPECT_EQ(in_bands, r.samples);
  EXPECT_EQ(max, r.max_px);
  EXPECT_LE(r.rms_px, r.max_px);
  EXPECT_FALSE(r.solver_report.empty());
}

}  // namespace

TEST(Convert, KannalaBrandtToDoubleSphereAndBackUnderATenthOfAPixel) {
  const auto kb4 = tumvi_kb4();
  ConversionOptions o;
  o.max_angle_deg = 95;  // the lens's 190 deg; beyond it the KB4 polynomial is extrapolation
  const ConversionResult ds = convert_camera<fishproj::DoubleSphere>(kb4, 512, 512, o);
  EXPECT_TRUE(ds.converged) << ds.solver_report;
  EXPECT_LT(ds.rms_px, 0.1);
  EXPECT_GT(ds.fov_deg, 189.0);
  EXPECT_LE(ds.fov_deg, 190.0);
  expect_consistent_report(ds);
  const auto* fitted = ds.camera.get_if<fishproj::DoubleSphere<double>>();
  ASSERT_NE(fitted, nullptr);
  // No check of xi and alpha against basalt's own DS calibration of this camera (lenses.hpp:
  // -0.172, 0.593): DS fits of one lens have several nearly equal minima in (f, xi, alpha).

  const ConversionResult back = convert_camera(*fitted, 512, 512, "kb4", o);
  EXPECT_TRUE(back.converged) << back.solver_report;
  EXPECT_LT(back.rms_px, 0.1);
  const auto [rms, max] = pixel_difference(back.camera, kb4, 512, 512, o.max_angle_deg);
  EXPECT_LT(rms, 0.1);
  std::printf(
      "KB4 -> DS: RMS %.4f px, max %.4f px; -> KB4: RMS %.4f px; KB4'' vs KB4: RMS %.4f "
      "px, max %.4f px over %.1f deg\n",
      ds.rms_px, ds.max_px, back.rms_px, rms, max, ds.fov_deg);
}

TEST(Convert, DoubleSphereIntoItselfIsExact) {
  for (const auto& lens : fishproj::examples::kLenses) {
    SCOPED_TRACE(lens.name);
    const auto source = lens.camera();
    const ConversionResult r = convert_camera(source, lens.width, lens.height, "ds");
    EXPECT_TRUE(r.converged) << r.solver_report;
    // Rounding level: pixel coordinates of ~1e3 carry ~1e-13 of rounding each.
    EXPECT_LT(r.max_px, 1e-9);
    const Eigen::VectorXd p = r.camera.params();
    for (int i = 0; i < 6; ++i)
      EXPECT_NEAR(p[i], lens.ds[std::size_t(i)], 1e-9 * (1 + std::abs(p[i])));
    EXPECT_EQ(r.samples_dropped, 0);
    expect_consistent_report(r);
  }
}

TEST(Convert, EquidistantIntoKannalaBrandtIsExactWithZeroCoefficients) {
  // EF is KB4 with k1..k4 = 0; the start (k = 0 and the linear focal fit) is already exact.
  const fishproj::Equidistant<double> ef(Eigen::Vector4d(300.5, 301.25, 640.5, 480.25));
  const ConversionResult r = convert_camera<fishproj::KannalaBrandt4>(ef, 1280, 960);
  EXPECT_LT(r.max_px, 1e-9);
  const Eigen::VectorXd p = r.camera.params();
  EXPECT_NEAR(p[0], 300.5, 1e-9);
  EXPECT_NEAR(p[1], 301.25, 1e-9);
  EXPECT_NEAR(p[2], 640.5, 1e-9);
  EXPECT_NEAR(p[3], 480.25, 1e-9);
  for (int i = 4; i < 8; ++i) EXPECT_NEAR(p[i], 0, 1e-12);
  EXPECT_GT(r.fov_deg, 250);  // a 1280 px wide image at f = 300 covers about 270 deg across
}

TEST(Convert, PinholeIntoDoubleSphereIsExact) {
  // DS with xi = alpha = 0 is the pinhole: the fit ends at that corner of the bounds.
  const fishproj::Pinhole<double> ph(Eigen::Vector4d(500, 505, 320.5, 240.5));
  const ConversionResult r = convert_camera<fishproj::DoubleSphere>(ph, 640, 480);
  EXPECT_TRUE(r.converged) << r.solver_report;
  const Eigen::VectorXd p = r.camera.params();
  std::printf("PH -> DS: fx %+.3g fy %+.3g cx %+.3g cy %+.3g xi %.3g alpha %.3g, max %.3g px\n",
              p[0] - 500, p[1] - 505, p[2] - 320.5, p[3] - 240.5, p[4], p[5], r.max_px);
  // An exact fit: measured (g++ 12, x86-64) 2.4e-13 px at most, focal lengths 1.2e-12 px off,
  // the principal point exact, xi and alpha 2.4e-15 from 0. The bounds leave a factor of ~1000
  // (the focal lengths, the pixels) and ~400 (xi, alpha) for a solver that stops one step
  // earlier or rounds differently in another build.
  EXPECT_LT(r.max_px, 1e-9);
  EXPECT_NEAR(p[0], 500, 1e-9);
  EXPECT_NEAR(p[1], 505, 1e-9);
  EXPECT_NEAR(p[2], 320.5, 1e-9);
  EXPECT_NEAR(p[3], 240.5, 1e-9);
  EXPECT_NEAR(p[4], 0, 1e-12);
  EXPECT_NEAR(p[5], 0, 1e-12);
}

TEST(Convert, EquidistantIntoDoubleSphereIsCloseButNotExact) {
  // No DS reproduces r = f theta exactly; over 180 deg at f = 300 the best fit found is about
  // 1e-3 px RMS (measured 0.0012); the bound leaves a factor of ~8 for other builds.
  const fishproj::Equidistant<double> ef(Eigen::Vector4d(300, 300, 479.5, 479.5));
  ConversionOptions o;
  o.max_angle_deg = 90;
  const ConversionResult r = convert_camera<fishproj::DoubleSphere>(ef, 960, 960, o);
  EXPECT_TRUE(r.converged) << r.solver_report;
  EXPECT_GT(r.rms_px, 1e-6);  // not exact
  EXPECT_LT(r.rms_px, 0.01);
  EXPECT_NEAR(r.fov_deg, 180, 0.5);
  std::printf("EF -> DS over %.1f deg: RMS %.4f px, max %.4f px\n", r.fov_deg, r.rms_px, r.max_px);
}

TEST(Convert, PinholeTargetDropsRaysItCannotRepresent) {
  const auto& lens = fishproj::examples::lens("dscamera_640");
  ConversionOptions o;
  o.max_angle_deg = 60;
  const ConversionResult r = convert_camera(lens.camera(), lens.width, lens.height, "pinhole", o);
  EXPECT_GT(r.samples_dropped, 0);
  EXPECT_LE(r.fov_deg, 120.0);
  expect_consistent_report(r);
  // Without the angle limit the rays at 90 deg and more are dropped by the target itself.
  const ConversionResult wide = convert_camera(lens.camera(), lens.width, lens.height, "pinhole");
  EXPECT_LT(wide.fov_deg, 180.0);
  EXPECT_GT(wide.fov_deg, 170.0);
  EXPECT_GT(wide.samples_dropped, 0);
  EXPECT_GT(wide.samples, r.samples);
  EXPECT_EQ(wide.samples + wide.samples_dropped, r.samples + r.samples_dropped);
}

TEST(Convert, FixedPrincipalPointStaysAtTheSourceAxis) {
  const auto kb4 = tumvi_kb4();
  ConversionOptions o;
  o.max_angle_deg = 95;
  o.fix_principal_point = true;
  const ConversionResult r = convert_camera(kb4, 512, 512, "ds", o);
  EXPECT_EQ(r.camera.params()[2], kb4.params()[2]);
  EXPECT_EQ(r.camera.params()[3], kb4.params()[3]);
  EXPECT_LT(r.rms_px, 0.1);
}

namespace {

/// The conversion residual of one ray for ceres::AutoDiffCostFunction: the model at Jets.
template <template <class> class ModelT>
struct RayToPixelFunctor {
  template <class T>
  bool operator()(const T* params, T* residuals) const {
    const ModelT<T> camera{typename ModelT<T>::Params(params)};
    Eigen::Matrix<T, 2, 1> uv;
    const bool ok = camera.project(ray.cast<T>().eval(), uv);
    residuals[0] = uv(0) - T(observed(0));
    residuals[1] = uv(1) - T(observed(1));
    return ok;
  }
  Eigen::Vector3d ray;
  Eigen::Vector2d observed;
};

/// The cost's closed-form Jacobian against Ceres autodiff of the same residual.
template <template <class> class ModelT>
void expect_jacobian_matches_autodiff(const typename ModelT<double>::Params& params,
                                      const Eigen::Vector3d& ray, const Eigen::Vector2d& uv) {
  constexpr int kN = ModelT<double>::kNumParams;
  const fishproj::detail::convert::RayToPixelCost<ModelT<double>> closed(ray, uv);
  const ceres::AutoDiffCostFunction<RayToPixelFunctor<ModelT>, 2, kN> autodiff(
      new RayToPixelFunctor<ModelT>{ray, uv});
  const double* blocks[] = {params.data()};
  Eigen::Vector2d r_closed, r_auto;
  Eigen::Matrix<double, 2, kN, Eigen::RowMajor> j_closed, j_auto;
  double* j_closed_ptr[] = {j_closed.data()};
  double* j_auto_ptr[] = {j_auto.data()};
  ASSERT_TRUE(closed.Evaluate(blocks, r_closed.data(), j_closed_ptr));
  ASSERT_TRUE(autodiff.Evaluate(blocks, r_auto.data(), j_auto_ptr));
  EXPECT_LT((r_closed - r_auto).norm(), 1e-9);
  // Two evaluations of the same derivative in different orders: agreement to ~1e-12 relative.
  EXPECT_LT((j_closed - j_auto).cwiseAbs().maxCoeff(), 1e-11 * (1 + j_auto.cwiseAbs().maxCoeff()))
      << "closed\n"
      << j_closed << "\nautodiff\n"
      << j_auto;
}

}  // namespace

TEST(Convert, CostUsesTheClosedFormJacobiansCorrectly) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> d(-1, 1);
  const Eigen::Matrix<double, 6, 1> ds = fishproj::examples::lens("mv_2p4mp_195").params();
  const Eigen::Matrix<double, 8, 1> kb4 = tumvi_kb4().params();
  for (int i = 0; i < 20; ++i) {
    // Rays up to 95 deg off the axis, inside both lenses' fields of view.
    const double theta = (d(rng) + 1) * 95 * M_PI / 360, phi = d(rng) * M_PI;
    const Eigen::Vector3d ray(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                              std::cos(theta));
    const Eigen::Vector2d uv(d(rng) * 500 + 900, d(rng) * 500 + 600);
    expect_jacobian_matches_autodiff<fishproj::DoubleSphere>(ds, ray, uv);
    expect_jacobian_matches_autodiff<fishproj::KannalaBrandt4>(kb4, ray, uv);
    expect_jacobian_matches_autodiff<fishproj::Equidistant>(kb4.head<4>(), ray, uv);
  }
}

TEST(Convert, BadInputThrows) {
  const auto ds = fishproj::examples::lens("tumvi_512_cam0").camera();
  try {
    convert_camera(ds, 512, 512, "no_such_model");
    FAIL() << "converted to an unknown model";
  } catch (const fishproj::ConversionError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown target model 'no_such_model'"),
              std::string::npos);
    EXPECT_NE(std::string(e.what()).find("'kb4'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(convert_camera(ds, 1, 512, "ds"), fishproj::ConversionError);
  Eigen::Matrix<double, 6, 1> bad = ds.params();
  bad[0] = -1;  // invalid source: no pixel unprojects validly
  EXPECT_THROW(convert_camera(fishproj::DoubleSphere<double>(bad), 512, 512, "kb4"),
               fishproj::ConversionError);
  ConversionOptions o;
  o.initial_params = Eigen::VectorXd::Ones(3);
  EXPECT_THROW(convert_camera(ds, 512, 512, "ds", o), fishproj::ConversionError);
  o.initial_params = Eigen::VectorXd::Zero(6);  // fx = 0
  EXPECT_THROW(convert_camera(ds, 512, 512, "ds", o), fishproj::ConversionError);
  // Options out of range, NaN included.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k < 7; ++k) {
    ConversionOptions bad_options;
    if (k == 0) bad_options.samples = 1;
    if (k == 1) bad_options.max_angle_deg = nan;
    if (k == 2) bad_options.max_angle_deg = 0;
    if (k == 3) bad_options.max_angle_deg = 181;
    if (k == 4) bad_options.band_deg = nan;
    if (k == 5) bad_options.band_deg = -10;
    if (k == 6) bad_options.max_iterations = 0;
    EXPECT_THROW(convert_camera(ds, 512, 512, "ds", bad_options), fishproj::ConversionError) << k;
  }
}

namespace {

/// basalt's KB4 calibration of an Intel RealSense T265 (848 x 800), a lens of about 165 deg
/// whose image corners lie beyond it: the polynomial is followed there to 227 deg.
fishproj::KannalaBrandt4<double> t265_kb4() {
  Eigen::Matrix<double, 8, 1> k;
  k << 286.60, 286.46, 422.28, 395.22, -0.006762, 0.045170, -0.043515, 0.008375;
  return fishproj::KannalaBrandt4<double>(k);
}

bool contains(const std::vector<std::string>& warnings, const std::string& text) {
  for (const auto& w : warnings) {
    if (w.find(text) != std::string::npos) return true;
  }
  return false;
}

}  // namespace

TEST(Convert, PolynomialExtrapolatedIntoTheCornersWarns) {
  // Over the whole image the DS fit follows the KB4 polynomial to 227 deg and misses it by
  // pixels: both warnings, the error's angle band named.
  const ConversionResult r = convert_camera<fishproj::DoubleSphere>(t265_kb4(), 848, 800);
  EXPECT_GT(r.fov_deg, 220);
  EXPECT_GT(r.rms_px, 1.0);
  ASSERT_EQ(r.warnings.size(), 2u) << ::testing::PrintToString(r.warnings);
  EXPECT_TRUE(contains(r.warnings, "does not reproduce the source")) << r.warnings[0];
  EXPECT_TRUE(contains(r.warnings, "deg off the axis (")) << r.warnings[0];
  EXPECT_TRUE(contains(r.warnings, "polynomial model")) << r.warnings[1];
  // Within the lens (82 deg, about half its field of view) the polynomial is a lens's, and the
  // warning about it is gone.
  ConversionOptions o;
  o.max_angle_deg = 82;
  const ConversionResult inside = convert_camera<fishproj::DoubleSphere>(t265_kb4(), 848, 800, o);
  EXPECT_FALSE(contains(inside.warnings, "polynomial model"));
  // An exact conversion warns of nothing.
  EXPECT_TRUE(convert_camera<fishproj::KannalaBrandt4>(t265_kb4(), 848, 800, o).warnings.empty());
}

TEST(Convert, BestPicksTheModelThatFitsTheT265WithinItsFieldOfView) {
  ConversionOptions o;
  o.max_angle_deg = 82;
  const fishproj::BestConversion best = fishproj::convert_best(t265_kb4(), 848, 800, o);
  ASSERT_EQ(best.fits.size(), std::size(fishproj::kClosedFormModels));
  const ConversionResult& r = *best.fits[best.best].result;
  EXPECT_LT(r.rms_px, 0.3) << r.camera.name();
  // Within the lens the source's polynomial is a lens's shape (the best fit, EUCM at about
  // 0.21 px, may still be reported as above the 0.2 px threshold).
  EXPECT_FALSE(contains(r.warnings, "polynomial model")) << ::testing::PrintToString(r.warnings);
  // The best has the lowest RMS among the fits over all the rays; the pinhole takes them all
  // too here (82 deg), DS fits worse than the chosen model.
  for (const auto& f : best.fits) {
    if (f.result && f.result->samples == r.samples) {
      EXPECT_GE(f.result->rms_px, r.rms_px) << f.model;
    }
  }
  const auto& ds = best.fits[0];
  ASSERT_EQ(ds.model, "ds");
  ASSERT_TRUE(ds.result.has_value());
  EXPECT_GT(ds.result->rms_px, r.rms_px);
  // The error each fit reports is what it does on a denser grid of the source's pixels.
  const auto [rms, max] = pixel_difference(r.camera, t265_kb4(), 848, 800, 82);
  EXPECT_LE(rms, 1.25 * r.rms_px);
  EXPECT_LE(max, 1.25 * r.max_px);
}

TEST(Convert, DoubleSphereLensIntoTheUnifiedModelsAndFovWithinTheReportedError) {
  // tumvi_512_cam0 (DS, 195 deg) into EUCM, UCM and FOV over its field of view. Each fit's
  // report (RMS and max over the fit's 80-sample grid) must hold on a grid of every fourth
  // pixel, 1.6 times as dense: within a quarter more, as the errors vary smoothly between the
  // fit's samples.
  const auto& lens = fishproj::examples::lens("tumvi_512_cam0");
  const fishproj::DoubleSphere<double> ds(lens.params());
  ConversionOptions o;
  o.max_angle_deg = lens.approx_fov_deg / 2;
  for (const char* model : {"eucm", "ucm", "fov"}) {
    SCOPED_TRACE(model);
    const ConversionResult r = convert_camera(ds, 512, 512, model, o);
    EXPECT_EQ(r.camera.name(), model);
    EXPECT_TRUE(r.converged);
    const auto [rms, max] = pixel_difference(r.camera, ds, 512, 512, o.max_angle_deg);
    EXPECT_LE(rms, 1.25 * r.rms_px + 1e-9);
    EXPECT_LE(max, 1.25 * r.max_px + 1e-9);
    EXPECT_EQ(r.warnings.empty(), r.rms_px <= fishproj::kConversionWarnRmsPx);
    RecordProperty(std::string(model) + "_rms_px", std::to_string(r.rms_px));
    std::printf(
        "tumvi_512_cam0 -> %s: RMS %.4f px, max %.4f px (grid of every 4th pixel: "
        "%.4f, %.4f)\n",
        model, r.rms_px, r.max_px, rms, max);
  }
  // EUCM holds DS to a fraction of a pixel (both are unified models with an ellipsoid or a
  // second sphere).
  EXPECT_LT(convert_camera(ds, 512, 512, "eucm", o).rms_px, 0.1);
}

namespace {

/// Values of every sign over 1e-9 to 1e9 by decades, 0, and each bound in `ranges` with its
/// neighbours 1e-3 (relative) either side.
std::vector<double> sweep(const std::vector<std::array<double, 3>>& ranges) {
  std::vector<double> v = {0};
  for (int e = -9; e <= 9; ++e) {
    v.push_back(std::pow(10.0, e));
    v.push_back(-std::pow(10.0, e));
  }
  for (const auto& [index, lower, upper] : ranges) {
    for (const double b : {lower, upper}) {
      for (const double s : {1.0, 1 - 1e-3, 1 + 1e-3}) v.push_back(b == 0 ? s - 1 : b * s);
    }
  }
  return v;
}

/// The ranges of calibration and conversion, one table, are each model's own validity: along
/// each parameter beyond the intrinsics (the others at the model's calibration start), a value
/// is in the range exactly when params_valid() takes it (a parameter without a range: for
/// every value). An open end (FOV's w < pi) is 1e-6 inside, which the sweep does not probe.
template <template <class> class M>
void expect_ranges_are_validity() {
  using Model = M<double>;
  using Traits = fishproj::CalibrationModelTraits<M>;
  const auto ranges = Traits::bounds();
  const auto converted = fishproj::detail::convert::parameter_ranges<Model>();
  ASSERT_EQ(converted.size(), ranges.size()) << Model::kName;
  for (std::size_t r = 0; r < ranges.size(); ++r) EXPECT_EQ(converted[r], ranges[r]);
  const typename Model::Params start = Traits::start(300, 320, 240);
  ASSERT_TRUE(Model(start).params_valid()) << Model::kName;
  for (int i = 4; i < Model::kNumParams; ++i) {
    double lower = -std::numeric_limits<double>::infinity(), upper = -lower;
    for (const auto& [index, lo, hi] : ranges) {
      if (int(index) == i) {
        lower = lo;
        upper = hi;
      }
    }
    for (const double v : sweep(ranges)) {
      typename Model::Params k = start;
      k[i] = v;
      EXPECT_EQ(Model(k).params_valid(), v >= lower && v <= upper)
          << Model::kName << " parameter " << Traits::names()[std::size_t(i)] << " = " << v;
    }
  }
  for (const auto& [index, lo, hi] : ranges) {
    EXPECT_TRUE(index >= 4 && index < Model::kNumParams && lo < hi) << Model::kName;
  }
}

}  // namespace

TEST(Convert, ParameterRangesAreTheModelsValidity) {
  expect_ranges_are_validity<fishproj::Pinhole>();
  expect_ranges_are_validity<fishproj::Equidistant>();
  expect_ranges_are_validity<fishproj::KannalaBrandt4>();
  expect_ranges_are_validity<fishproj::DoubleSphere>();
  expect_ranges_are_validity<fishproj::UnifiedCamera>();
  expect_ranges_are_validity<fishproj::ExtendedUnifiedCamera>();
  expect_ranges_are_validity<fishproj::FieldOfView>();
  expect_ranges_are_validity<fishproj::PinholeRadTan>();
  expect_ranges_are_validity<fishproj::Omnidirectional>();
  // The models calibrate() does not take have no parameters beyond the intrinsics.
  EXPECT_TRUE(
      fishproj::detail::convert::parameter_ranges<fishproj::CentralCylindrical<double>>().empty());
  EXPECT_TRUE(
      fishproj::detail::convert::parameter_ranges<fishproj::EquidistantCylindrical<double>>()
          .empty());
}
