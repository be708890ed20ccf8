// Target calibration on synthetic observations: every embedded DS lens, the KB4, EF and pinhole
// models, closed-form against automatic derivatives, fixed parameters, the robust loss and the
// outlier report, the pose-from-rays initialisation past 90 degrees, and the input errors.
#include <ceres/autodiff_cost_function.h>
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>
#include <fishproj/calib/calibrate.hpp>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "lenses.hpp"
#include "render_board.hpp"

namespace {

using namespace fishproj;

constexpr double kNoisePx = 0.2;  // per-coordinate Gaussian corner noise of the synthetic sets
const examples::Board kBoard{6, 9, 0.04};

/// 20 board poses over the whole field of view (a third strongly oblique near the edge of what
/// the image sees), every corner projected and given N(0, noise^2) per coordinate.
template <class Camera>
std::vector<CalibrationView> synthetic_views(const Camera& camera, int width, int height,
                                             double half_fov_deg,
                                             std::vector<Eigen::Isometry3d>* true_poses = nullptr,
                                             double noise_px = kNoisePx, std::uint32_t seed = 3) {
  examples::PoseSampling sampling;
  sampling.num_views = 20;
  sampling.max_angle_deg = half_fov_deg;
  sampling.seed = seed;
  const auto poses = examples::random_board_poses(camera, width, height, kBoard, sampling);
  if (true_poses != nullptr) *true_poses = poses;
  std::mt19937 rng(seed + 100);
  std::vector<CalibrationView> views;
  for (const auto& T : poses)
    views.push_back({kBoard.points(), examples::project_corners(camera, kBoard, T, noise_px, rng)});
  return views;
}

int num_corners(const std::vector<CalibrationView>& views) {
  int n = 0;
  for (const auto& v : views) n += int(v.corners.size());
  return n;
}

/// The RMS of |r| expected at the solution for per-coordinate noise sigma: E sum |r|^2 =
/// sigma^2 (m - n) for m residual coordinates and n free parameters.
double expected_rms(double sigma, int corners, int free_params) {
  return sigma * std::sqrt(2.0 * (1.0 - double(free_params) / (2.0 * corners)));
}

/// Every parameter within 3 reported standard deviations of the truth, the RMS at the noise
/// floor (5 %: its relative spread is 1 / sqrt(2 (m - n)), about 1.6 % here), the robust noise
/// estimate within 10 % of the noise and no corner reported as an outlier.
void expect_recovered(const CalibrationResult& r, const Eigen::VectorXd& truth,
                      const std::vector<CalibrationView>& views, const std::string& what) {
  ASSERT_TRUE(r.std_devs.has_value()) << what;
  for (Eigen::Index i = 0; i < truth.size(); ++i)
    EXPECT_LE(std::abs(r.params[i] - truth[i]), 3 * (*r.std_devs)[i])
        << what << " " << r.param_names[std::size_t(i)] << " = " << r.params[i] << " +- "
        << (*r.std_devs)[i] << ", truth " << truth[i];
  const int free_params = int(truth.size()) + 6 * int(views.size());
  EXPECT_NEAR(r.rms_px, expected_rms(kNoisePx, num_corners(views), free_params),
              0.05 * kNoisePx * std::sqrt(2.0))
      << what;
  EXPECT_NEAR(r.sigma_px, kNoisePx, 0.1 * kNoisePx) << what;
  EXPECT_TRUE(r.outliers.empty()) << what << ": " << r.outliers.size() << " outliers";
}

/// The largest distance between where the fit (camera and poses) puts each corner and where it
/// truly is, without the noise: how well the fit predicts what the views saw, whatever its
/// parameters. (Comparing the two cameras alone at the true rays would count the near-gauge
/// freedom of a principal point shift traded for a rotation of every pose.)
template <class Truth>
double max_prediction_error(const CalibrationResult& fit, const Truth& truth,
                            const std::vector<Eigen::Isometry3d>& poses) {
  double worst = 0;
  for (std::size_t v = 0; v < poses.size(); ++v)
    for (const auto& p : kBoard.points()) {
      Eigen::Vector2d a, b;
      if (!fit.camera.project(fit.T_cam_board[v] * p, a) || !truth.project(poses[v] * p, b))
        return INFINITY;
      worst = std::max(worst, (a - b).norm());
    }
  return worst;
}

// --- every embedded DS lens -------------------------------------------------------------------

class EmbeddedLens : public ::testing::TestWithParam<const char*> {};

TEST_P(EmbeddedLens, DoubleSphereRecoveredFromTwentyNoisyViews) {
  const auto& lens = examples::lens(GetParam());
  const double half_fov = lens.approx_fov_deg / 2;
  std::vector<Eigen::Isometry3d> poses;
  const auto views = synthetic_views(lens.camera(), lens.width, lens.height, half_fov, &poses);
  const CalibrationResult r = calibrate<DoubleSphere>(lens.width, lens.height, views);
  expect_recovered(r, lens.params(), views, lens.name);
  // Whatever the parameters (DS's are nearly degenerate around xi = 0, see dscamera_640), the
  // fit must predict the noise-free corners: 0.3 px is 1.5 sigma of a single corner, while each
  // prediction rests on about a thousand.
  EXPECT_LT(max_prediction_error(r, lens.camera(), poses), 0.3) << lens.name;
}

INSTANTIATE_TEST_SUITE_P(Calibrate, EmbeddedLens,
                         ::testing::Values("tumvi_512_cam0", "tumvi_512_cam1", "dscamera_640",
                                           "mv_2p4mp_195", "mv_5p1mp_185"));

// --- the unified, FOV, radial-tangential and omnidirectional models ---------------------------

struct ModelCase {
  const char* model;
  std::vector<double> params;
  double half_fov_deg;
};

class OtherModel : public ::testing::TestWithParam<ModelCase> {};

TEST_P(OtherModel, RecoveredFromTwentyNoisyViewsByName) {
  const ModelCase& c = GetParam();
  const Eigen::VectorXd truth =
      Eigen::Map<const Eigen::VectorXd>(c.params.data(), Eigen::Index(c.params.size()));
  const AnyCamera<double> camera = AnyCamera<double>::from_name(c.model, truth);
  std::vector<Eigen::Isometry3d> poses;
  const auto views = synthetic_views(camera, 640, 480, c.half_fov_deg, &poses);
  // By name, with no initial guess: the dispatch and each model's start.
  const CalibrationResult r = calibrate(c.model, 640, 480, views, CalibrationOptions{});
  EXPECT_EQ(r.model, c.model);
  expect_recovered(r, truth, views, c.model);
  EXPECT_LT(max_prediction_error(r, camera, poses), 0.3) << c.model;
}

INSTANTIATE_TEST_SUITE_P(
    Calibrate, OtherModel,
    ::testing::Values(ModelCase{"ucm", {300, 300, 320, 240, 0.6}, 95},
                      ModelCase{"eucm", {300, 300, 320, 240, 0.6, 1.1}, 95},
                      ModelCase{"fov", {300, 300, 320, 240, 0.93}, 90},
                      ModelCase{"radtan", {500, 500, 320, 240, -0.25, 0.08, 1e-3, -5e-4, 0}, 45},
                      ModelCase{"omni", {600, 600, 320, 240, 1.2, -0.1, 0.05, 1e-3, -5e-4}, 90}),
    [](const ::testing::TestParamInfo<ModelCase>& c) { return std::string(c.param.model); });

TEST(Calibrate, DoubleSphereReportsBothMinima) {
  // tumvi_512_cam0 (xi = -0.172) has a second minimum near xi = +0.26 that fits these views
  // about as well; a start at xi = 0 rolls into either. calibrate() starts on both sides,
  // returns the xi < 0 one on a tie and reports the other.
  const auto& lens = examples::lens("tumvi_512_cam0");
  const auto views = synthetic_views(lens.camera(), lens.width, lens.height, 97.5);
  const CalibrationResult r = calibrate<DoubleSphere>(lens.width, lens.height, views);
  EXPECT_NEAR(r.params[4], lens.ds[4], 0.03);
  ASSERT_TRUE(r.other_minimum.has_value());
  EXPECT_GT((*r.other_minimum)[4], 0.15);
  EXPECT_LT(std::abs(r.other_minimum_delta_chi2), 4.0);  // a tie: these views cannot tell

  // Without the tie rule the lower cost wins, whichever side it is on.
  CalibrationOptions options;
  options.tie_delta_chi2 = 0;
  const CalibrationResult lowest = calibrate<DoubleSphere>(lens.width, lens.height, views, options);
  ASSERT_TRUE(lowest.other_minimum.has_value());
  EXPECT_GE(lowest.other_minimum_delta_chi2, 0.0);
}

TEST(Calibrate, DoubleSphereJacobianIsRankDeficientAtXiZero) {
  // Why the two starts: at xi = 0 a change of xi is, to first order, one of f and alpha, so the
  // intrinsics' Jacobian over any set of points loses rank there (and only there).
  auto smallest_singular_ratio = [](double xi) {
    Eigen::Matrix<double, 6, 1> k;
    k << 200, 200, 256, 256, xi, 0.6;
    const DoubleSphere<double> camera(k);
    Eigen::MatrixXd J(2 * 200, 6);
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> unit(-1, 1);
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector3d p(unit(rng), unit(rng), unit(rng) + 1.2);
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 6> j;
      camera.project(p, uv, nullptr, &j);
      J.middleRows<2>(2 * i) = j;
    }
    const Eigen::VectorXd s = Eigen::JacobiSVD<Eigen::MatrixXd>(J).singularValues();
    return s[5] / s[0];
  };
  EXPECT_LT(smallest_singular_ratio(0.0), 1e-12);  // rounding level
  EXPECT_GT(smallest_singular_ratio(-0.17), 1e-5);
}

// --- the other models -------------------------------------------------------------------------

TEST(Calibrate, KannalaBrandt4RecoveredPast90Degrees) {
  // TUM-VI's published 512x512 equidistant (KB4) calibration of the 195 degree lens.
  Eigen::Matrix<double, 8, 1> k;
  k << 190.978, 190.973, 254.932, 256.897, 0.0034823894, 0.0007150348, -0.0020532361, 0.0002029367;
  const KannalaBrandt4<double> truth(k);
  const auto views = synthetic_views(truth, 512, 512, 95.0);
  expect_recovered(calibrate<KannalaBrandt4>(512, 512, views), k, views, "kb4");
}

TEST(Calibrate, EquidistantRecoveredPast90Degrees) {
  const Eigen::Vector4d k(190.0, 189.5, 255.2, 256.1);
  const Equidistant<double> truth(k);
  const auto views = synthetic_views(truth, 512, 512, 95.0);
  const CalibrationResult r = calibrate("ef", 512, 512, views);
  EXPECT_EQ(r.model, "equidistant");
  expect_recovered(r, k, views, "equidistant");
}

TEST(Calibrate, PinholeRecovered) {
  const Eigen::Vector4d k(450.0, 451.0, 321.0, 238.5);
  const Pinhole<double> truth(k);
  const auto views = synthetic_views(truth, 640, 480, 35.0);
  expect_recovered(calibrate("pinhole", 640, 480, views), k, views, "pinhole");
}

// --- closed form against automatic derivatives --------------------------------------------------

template <template <class> class ModelT>
void expect_costs_agree(const Eigen::Matrix<double, ModelT<double>::kNumParams, 1>& k) {
  constexpr int kN = ModelT<double>::kNumParams;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1, 1);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Quaterniond q =
        Eigen::Quaterniond(unit(rng), unit(rng), unit(rng), unit(rng)).normalized();
    double pose[7] = {q.x(), q.y(), q.z(), q.w(), 0.2 * unit(rng), 0.2 * unit(rng), 0};
    const Eigen::Vector3d board(0.3 * unit(rng), 0.3 * unit(rng), 0.0);
    // Put the point in front (within 70 degrees of the axis) so that every model projects it.
    const Eigen::Vector3d p = detail::calib::transform_point(pose, board);
    pose[6] = 1.0 - p.z() + 0.5 * p.head<2>().norm();
    const Eigen::Vector2d observed(300 + 50 * unit(rng), 250 + 50 * unit(rng));

    detail::calib::ReprojectionCost<ModelT> closed(board, observed);
    std::unique_ptr<ceres::CostFunction> autodiff(
        detail::calib::ReprojectionFunctor<ModelT>::create(board, observed));
    const double* blocks[] = {k.data(), pose};
    Eigen::Vector2d r1, r2;
    Eigen::Matrix<double, 2, kN, Eigen::RowMajor> jk1, jk2;
    Eigen::Matrix<double, 2, 7, Eigen::RowMajor> jp1, jp2;
    double* j1[] = {jk1.data(), jp1.data()};
    double* j2[] = {jk2.data(), jp2.data()};
    ASSERT_TRUE(closed.Evaluate(blocks, r1.data(), j1));
    ASSERT_TRUE(autodiff->Evaluate(blocks, r2.data(), j2));
    // Same function, same operations up to reordering: agreement to a few ulps of the largest
    // entry of each block.
    EXPECT_LT((r1 - r2).norm(), 1e-12 * (1 + r1.norm()));
    EXPECT_LT((jk1 - jk2).norm(), 1e-12 * (1 + jk1.norm())) << jk1 << "\n" << jk2;
    EXPECT_LT((jp1 - jp2).norm(), 1e-12 * (1 + jp1.norm())) << jp1 << "\n" << jp2;
  }
}

TEST(Calibrate, ClosedFormJacobiansMatchAutodiff) {
  expect_costs_agree<DoubleSphere>(examples::lens("tumvi_512_cam0").params());
  Eigen::Matrix<double, 8, 1> kb4;
  kb4 << 190.9, 190.8, 254.9, 256.8, 0.0035, 0.0007, -0.0021, 0.0002;
  expect_costs_agree<KannalaBrandt4>(kb4);
  expect_costs_agree<Equidistant>(Eigen::Vector4d(190, 189, 255, 256));
  expect_costs_agree<Pinhole>(Eigen::Vector4d(450, 451, 321, 238));
}

TEST(Calibrate, AutodiffPathGivesTheSameCalibration) {
  const auto& lens = examples::lens("mv_2p4mp_195");
  const auto views = synthetic_views(lens.camera(), lens.width, lens.height, 97.5);
  CalibrationOptions options;
  const CalibrationResult closed = calibrate<DoubleSphere>(lens.width, lens.height, views, options);
  options.autodiff = true;
  const CalibrationResult autodiff =
      calibrate<DoubleSphere>(lens.width, lens.height, views, options);
  // Both stop at the same tolerance from the same start; 1e-3 of a standard deviation apart.
  for (int i = 0; i < 6; ++i)
    EXPECT_NEAR(closed.params[i], autodiff.params[i], 1e-3 * (*closed.std_devs)[i]);
  EXPECT_NEAR(closed.rms_px, autodiff.rms_px, 1e-9);
}

// --- options ----------------------------------------------------------------------------------

TEST(Calibrate, FixedParametersKeepTheirValue) {
  const auto& lens = examples::lens("tumvi_512_cam1");
  const auto views = synthetic_views(lens.camera(), lens.width, lens.height, 97.5);
  CalibrationOptions options;
  options.initial_params = lens.params();
  options.initial_params[2] += 1.5;  // a principal point off by 1.5 px, held there
  options.initial_params[3] -= 1.0;
  options.fixed = {"cx", "cy"};
  const CalibrationResult r = calibrate<DoubleSphere>(lens.width, lens.height, views, options);
  EXPECT_EQ(r.params[2], options.initial_params[2]);
  EXPECT_EQ(r.params[3], options.initial_params[3]);
  ASSERT_TRUE(r.std_devs.has_value());
  EXPECT_EQ((*r.std_devs)[2], 0.0);
  EXPECT_EQ((*r.std_devs)[3], 0.0);
  EXPECT_GT((*r.std_devs)[0], 0.0);

  options.fixed = {"fx", "fy", "cx", "cy", "xi", "alpha"};  // only the poses move
  const CalibrationResult all = calibrate<DoubleSphere>(lens.width, lens.height, views, options);
  EXPECT_EQ(all.params, options.initial_params);
  EXPECT_EQ(*all.std_devs, Eigen::VectorXd::Zero(6));
}

TEST(Calibrate, RobustLossAndOutlierReport) {
  const auto& lens = examples::lens("mv_5p1mp_185");
  auto views = synthetic_views(lens.camera(), lens.width, lens.height, 92.5);
  const std::vector<std::pair<int, int>> bad = {{0, 3}, {2, 40},  {5, 17},
                                                {9, 0}, {13, 53}, {19, 26}};
  for (const auto& [v, i] : bad)
    views[std::size_t(v)].corners[std::size_t(i)] += Eigen::Vector2d(12, -9);
  const CalibrationResult r = calibrate<DoubleSphere>(lens.width, lens.height, views);
  ASSERT_EQ(r.outliers.size(), bad.size());
  for (std::size_t j = 0; j < bad.size(); ++j) {
    EXPECT_EQ(r.outliers[j].view, bad[j].first);
    EXPECT_EQ(r.outliers[j].point, bad[j].second);
    EXPECT_NEAR(r.outliers[j].error_px, 15.0, 1.0);
  }
  // The Huber loss keeps the parameters where the clean data puts them.
  const Eigen::VectorXd truth = lens.params();
  for (int i = 0; i < 6; ++i) EXPECT_LE(std::abs(r.params[i] - truth[i]), 3 * (*r.std_devs)[i]);
}

TEST(Calibrate, ProgressIsReported) {
  const auto& lens = examples::lens("mv_2p4mp_195");
  const auto views = synthetic_views(lens.camera(), lens.width, lens.height, 97.5);
  CalibrationOptions options;
  int calls = 0;
  options.progress = [&](int, double cost) {
    ++calls;
    EXPECT_TRUE(std::isfinite(cost));
  };
  const CalibrationResult r = calibrate<DoubleSphere>(lens.width, lens.height, views, options);
  EXPECT_GE(calls, r.iterations);
  EXPECT_GT(r.iterations, 0);
}

// --- initialisation -----------------------------------------------------------------------------

TEST(Calibrate, PoseFromRaysOfABoardBeyond90Degrees) {
  // A board whose centre is 100 degrees off the axis: every ray has z < 0.
  const Eigen::Vector3d dir(std::sin(100 * M_PI / 180), 0, std::cos(100 * M_PI / 180));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.3, -1, 0.2).normalized()).matrix();
  T.translation() = 0.6 * dir - T.linear() * kBoard.centre();
  std::vector<Eigen::Vector3d> rays;
  for (const auto& p : kBoard.points()) rays.push_back((T * p).normalized());
  double pose[7];
  ASSERT_TRUE(detail::calib::pose_from_rays(kBoard.points(), rays, pose));
  const Eigen::Isometry3d found =
      detail::calib::to_isometry({pose[0], pose[1], pose[2], pose[3], pose[4], pose[5], pose[6]});
  // Exact rays: the DLT recovers the pose to rounding (conditioning of the 9x9 normal
  // equations: a few 1e-10).
  EXPECT_LT((found.linear() - T.linear()).norm(), 1e-9);
  EXPECT_LT((found.translation() - T.translation()).norm(), 1e-9);
}

// --- errors -----------------------------------------------------------------------------------

void expect_error(const std::vector<CalibrationView>& views, const std::string& needle,
                  const CalibrationOptions& options = {}, const char* model = "ds") {
  try {
    calibrate(model, 512, 512, views, options);
    ADD_FAILURE() << "no error; expected one containing '" << needle << "'";
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(CalibrateErrors, ClearMessages) {
  const auto& lens = examples::lens("tumvi_512_cam0");
  const auto good = synthetic_views(lens.camera(), 512, 512, 97.5);
  expect_error({good[0], good[1]}, "too few views: 2 given, at least 3 needed");
  expect_error({}, "too few views: 0 given");

  auto v = good;
  v[2].corners[5].x() = NAN;
  expect_error(v, "view 2: corner 5 is not finite (nan, ");
  v = good;
  v[1].board_points[7].y() = INFINITY;
  expect_error(v, "view 1: board point 7 is not finite");

  v = good;
  for (auto& p : v[1].board_points) p.y() = 0.0;  // one row of the board, repeated
  expect_error(v, "view 1: the board points are collinear");
  v = good;
  for (std::size_t i = 0; i < v[3].corners.size(); ++i)
    v[3].corners[i] = Eigen::Vector2d(100 + 2.0 * double(i), 50 + 1.0 * double(i));
  expect_error(v, "view 3: the image corners are collinear");

  v = good;
  v[0].corners.pop_back();
  expect_error(v, "view 0: 54 board points but 53 corners");
  v = good;
  v[4].corners.resize(5);
  v[4].board_points.resize(5);
  expect_error(v, "view 4: 5 points, at least 6 needed");
  v = good;
  v[0].board_points[3].z() = 0.01;
  expect_error(v, "view 0: board point 3 is off the z = 0 plane");

  expect_error(good, "unknown model 'mei'", {}, "mei");
  CalibrationOptions options;
  options.fixed = {"k1"};
  expect_error(good, "unknown parameter 'k1' to fix (this model has: fx, fy, cx, cy, xi, alpha)",
               options);
  options = {};
  options.initial_params = Eigen::VectorXd::Ones(5);
  expect_error(good, "initial_params has 5 values, model 'ds' takes 6", options);
  options.initial_params = lens.params();
  options.initial_params[5] = 1.5;
  expect_error(good, "initial_params are out of the model's range", options);

  EXPECT_THROW(calibrate<DoubleSphere>(0, 512, good), CalibrationError);
}

}  // namespace
