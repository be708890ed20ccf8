// Tests of the HPE metrics (fishproj/pose/metrics.hpp) against values computed by hand.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fishproj/pose/metrics.hpp>
#include <limits>
#include <random>
#include <stdexcept>

namespace fishproj {
namespace {

constexpr double kDeg = EIGEN_PI / 180.0;

/// Three joints with absolute errors (3, 4, 0) * 10 = 50, (0, 0, 120) = 120, (0, 150, 200) = 250.
struct Tiny : ::testing::Test {
  Eigen::Matrix3d gt, pred, err;
  Tiny() {
    gt << 0, 100, 0,  //
        0, 0, 200,    //
        0, 0, 0;
    err << 30, 0, 0,  //
        40, 0, 150,   //
        0, 120, 200;
    pred = gt + err;
  }
};

TEST_F(Tiny, AbsoluteErrorsAndTheirAggregates) {
  const JointRow<double> e = joint_errors(pred, gt);
  EXPECT_DOUBLE_EQ(e(0), 50);
  EXPECT_DOUBLE_EQ(e(1), 120);
  EXPECT_DOUBLE_EQ(e(2), 250);
  EXPECT_DOUBLE_EQ(pck(e, 150), 200.0 / 3);
  EXPECT_DOUBLE_EQ(pck(e, 120), 200.0 / 3);  // inclusive
  EXPECT_DOUBLE_EQ(pck(e, 119.9), 100.0 / 3);
  EXPECT_DOUBLE_EQ(pck(e, 49.9), 0);
  EXPECT_DOUBLE_EQ(pck(e, 250), 100);
  // AUC over 0, 5, ..., 150: 0 below 50; 1/3 at the 14 thresholds 50..115; 2/3 at the 7
  // thresholds 120..150.
  EXPECT_NEAR(auc(e), (14 * 100.0 / 3 + 7 * 200.0 / 3) / 31, 1e-12);
  // A coarser grid: thresholds 0, 50, 100, 150 -> 0, 1/3, 1/3, 2/3.
  EXPECT_NEAR(auc(e, 150, 50), (0 + 100.0 / 3 + 100.0 / 3 + 200.0 / 3) / 4, 1e-12);
}

TEST_F(Tiny, RootRelativeAndMeanCentredErrors) {
  // Root joint 0: the error of joint j is |err_j - err_0|.
  const JointRow<double> root = relative_joint_errors(pred, gt);
  EXPECT_DOUBLE_EQ(root(0), 0);
  EXPECT_DOUBLE_EQ(root(1), std::sqrt(30.0 * 30 + 40 * 40 + 120 * 120));  // 130
  EXPECT_DOUBLE_EQ(root(2), std::sqrt(30.0 * 30 + 110 * 110 + 200 * 200));
  MetricOptions by_joint_1;
  by_joint_1.root_joint = 1;
  EXPECT_DOUBLE_EQ(relative_joint_errors(pred, gt, by_joint_1)(1), 0);
  EXPECT_DOUBLE_EQ(relative_joint_errors(pred, gt, by_joint_1)(0), 130);
  // Mean-centred: |err_j - mean(err)| with mean(err) = (10, 190/3, 320/3).
  MetricOptions mean;
  mean.centering = Centering::kMean;
  const JointRow<double> m = relative_joint_errors(pred, gt, mean);
  EXPECT_NEAR(m(0), std::sqrt(20.0 * 20 + std::pow(40 - 190.0 / 3, 2) + std::pow(320.0 / 3, 2)),
              1e-12);
  EXPECT_NEAR(m(1), std::sqrt(10.0 * 10 + std::pow(190.0 / 3, 2) + std::pow(120 - 320.0 / 3, 2)),
              1e-12);
  EXPECT_NEAR(m(2),
              std::sqrt(10.0 * 10 + std::pow(150 - 190.0 / 3, 2) + std::pow(200 - 320.0 / 3, 2)),
              1e-12);
}

TEST_F(Tiny, SampleSummary) {
  const MetricSummary s = sample_metrics(pred, gt);
  EXPECT_DOUBLE_EQ(s.a_mpjpe, 140);
  EXPECT_DOUBLE_EQ(s.mpjpe, (0 + 130 + std::sqrt(53000.0)) / 3);
  EXPECT_DOUBLE_EQ(s.a_pck, 200.0 / 3);
  EXPECT_DOUBLE_EQ(s.pck, 200.0 / 3);  // 0 and 130 <= 150 < 230.2
  EXPECT_EQ(s.num_samples, 1u);
  EXPECT_EQ(s.num_joints, 3u);
  MetricOptions strict;
  strict.pck_threshold = 100;
  EXPECT_DOUBLE_EQ(sample_metrics(pred, gt, strict).a_pck, 100.0 / 3);
  EXPECT_DOUBLE_EQ(sample_metrics(pred, gt, strict).pck, 100.0 / 3);
}

// ---------------------------------------------------------------------------------------------

Eigen::Matrix3Xd random_pose(std::mt19937_64& rng, int n = 17) {
  std::uniform_real_distribution<double> u(-800, 800);
  Eigen::Matrix3Xd p(3, n);
  for (int j = 0; j < n; ++j) p.col(j) = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return p;
}

TEST(Procrustes, UndoesAKnownSimilarity) {
  std::mt19937_64 rng(11);
  const Eigen::Matrix3Xd gt = random_pose(rng);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(1.2, Eigen::Vector3d(0.3, -1, 0.5).normalized()).matrix();
  const double s = 0.73;
  const Eigen::Vector3d t(250, -40, 3100);
  const Eigen::Matrix3Xd pred = (s * R * gt).colwise() + t;
  // The residual is rounding only: |pose| ~ 3e3 mm, eps ~ 2e-16, SVD of a 3x3 -> < 1e-9 mm.
  EXPECT_LT((procrustes_aligned(pred, gt) - gt).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(procrustes_joint_errors(pred, gt).maxCoeff(), 1e-9);
  // Without alignment the same prediction is far off.
  EXPECT_GT(joint_errors(pred, gt).minCoeff(), 100);
}

TEST(Procrustes, OnlyProperRotationsAndNeverWorseThanCentring) {
  std::mt19937_64 rng(12);
  const Eigen::Matrix3Xd gt = random_pose(rng);
  // A mirror image cannot be aligned by a rotation.
  Eigen::Matrix3Xd mirrored = gt;
  mirrored.row(0) *= -1;
  EXPECT_GT(procrustes_joint_errors(mirrored, gt).mean(), 10);
  // Noise: the optimal similarity is at least as good as mean-centring (s = 1, R = I).
  std::normal_distribution<double> noise(0, 40);
  Eigen::Matrix3Xd noisy = gt;
  for (int i = 0; i < noisy.size(); ++i) noisy(i) += noise(rng);
  MetricOptions mean;
  mean.centering = Centering::kMean;
  const auto errors = sample_errors(noisy, gt, mean);
  EXPECT_LE(errors.procrustes.squaredNorm(), errors.relative.squaredNorm());
  // A prediction with no spread is fitted with scale 0: every joint on the mean of gt.
  const Eigen::Matrix3Xd point = Eigen::Vector3d(5, 6, 7).replicate(1, gt.cols());
  const Eigen::Matrix3Xd aligned = procrustes_aligned(point, gt);
  for (int j = 0; j < gt.cols(); ++j) {
    EXPECT_LT((aligned.col(j) - gt.rowwise().mean()).norm(), 1e-9);
  }
}

// ---------------------------------------------------------------------------------------------

JointErrors<double> errors_of(std::initializer_list<double> rel,
                              std::initializer_list<double> abs) {
  JointErrors<double> e;
  e.relative = Eigen::Map<const JointRow<double>>(rel.begin(), Eigen::Index(rel.size()));
  e.absolute = Eigen::Map<const JointRow<double>>(abs.begin(), Eigen::Index(abs.size()));
  e.procrustes = 0.5 * e.relative;
  return e;
}

TEST(Aggregation, MeansOverAllJointsAndPerJoint) {
  MetricAccumulator acc;
  acc.add(errors_of({0, 100, 200}, {50, 150, 250}));
  acc.add(errors_of({0, 160, 20}, {10, 170, 400}));
  const MetricSummary s = acc.summary();
  EXPECT_EQ(s.num_samples, 2u);
  EXPECT_EQ(s.num_joints, 6u);
  EXPECT_DOUBLE_EQ(s.mpjpe, 480.0 / 6);
  EXPECT_DOUBLE_EQ(s.a_mpjpe, 1030.0 / 6);
  EXPECT_DOUBLE_EQ(s.pa_mpjpe, 240.0 / 6);
  EXPECT_DOUBLE_EQ(s.pck, 400.0 / 6);    // 0, 100, 0, 20
  EXPECT_DOUBLE_EQ(s.a_pck, 300.0 / 6);  // 50, 150, 10
  const std::vector<double> per_joint = acc.per_joint_mpjpe();
  ASSERT_EQ(per_joint.size(), 3u);
  EXPECT_DOUBLE_EQ(per_joint[0], 0);
  EXPECT_DOUBLE_EQ(per_joint[1], 130);
  EXPECT_DOUBLE_EQ(per_joint[2], 110);
  EXPECT_DOUBLE_EQ(acc.per_joint_a_mpjpe()[2], 325);
  // An empty accumulator says so.
  const MetricSummary empty = MetricAccumulator().summary();
  EXPECT_EQ(empty.num_samples, 0u);
  EXPECT_TRUE(std::isnan(empty.mpjpe));
}

TEST(Aggregation, BinsByMpjaInTenDegreeSteps) {
  MpjaBins bins;
  bins.add(55 * kDeg, errors_of({10}, {20}));
  bins.add(59.9 * kDeg, errors_of({30}, {40}));
  bins.add(125 * kDeg, errors_of({200}, {300}));
  bins.add(0.0, errors_of({1}, {2}));
  const auto out = bins.bins();
  ASSERT_EQ(out.size(), 3u);
  EXPECT_DOUBLE_EQ(out[0].lo_deg, 0);
  EXPECT_DOUBLE_EQ(out[0].hi_deg, 10);
  EXPECT_DOUBLE_EQ(out[1].lo_deg, 50);
  EXPECT_DOUBLE_EQ(out[1].hi_deg, 60);
  EXPECT_EQ(out[1].summary.num_samples, 2u);
  EXPECT_DOUBLE_EQ(out[1].summary.mpjpe, 20);
  EXPECT_DOUBLE_EQ(out[1].summary.a_mpjpe, 30);
  EXPECT_DOUBLE_EQ(out[2].lo_deg, 120);
  EXPECT_DOUBLE_EQ(out[2].summary.pck, 0);
  MpjaBins wide(MetricOptions{}, 45);
  wide.add(50 * kDeg, errors_of({1}, {1}));
  EXPECT_DOUBLE_EQ(wide.bins()[0].lo_deg, 45);
  EXPECT_DOUBLE_EQ(wide.bins()[0].hi_deg, 90);
}

// ---------------------------------------------------------------------------------------------

TEST(BadInput, ClearErrors) {
  const Eigen::Matrix3Xd a = Eigen::Matrix3Xd::Zero(3, 4), b = Eigen::Matrix3Xd::Zero(3, 5);
  EXPECT_THROW(joint_errors(a, b), std::invalid_argument);
  EXPECT_THROW(joint_errors(Eigen::Matrix3Xd(3, 0), Eigen::Matrix3Xd(3, 0)), std::invalid_argument);
  Eigen::Matrix3Xd nan = a;
  nan(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(joint_errors(nan, a), std::invalid_argument);
  EXPECT_THROW(procrustes_aligned(a, nan), std::invalid_argument);
  MetricOptions root;
  root.root_joint = 4;
  EXPECT_THROW(relative_joint_errors(a, a, root), std::invalid_argument);
  root.root_joint = -1;
  EXPECT_THROW(relative_joint_errors(a, a, root), std::invalid_argument);
  MetricOptions bad;
  bad.pck_threshold = -1;
  EXPECT_THROW(MetricAccumulator{bad}, std::invalid_argument);
  bad = MetricOptions{};
  bad.auc_step = 0;
  EXPECT_THROW(MetricAccumulator{bad}, std::invalid_argument);
  EXPECT_THROW(auc(JointRow<double>(JointRow<double>::Ones(3)), 150, -5), std::invalid_argument);
  MetricAccumulator acc;
  JointErrors<double> uneven = errors_of({1, 2}, {1});
  EXPECT_THROW(acc.add(uneven), std::invalid_argument);
  EXPECT_THROW(acc.add(errors_of({std::numeric_limits<double>::infinity()}, {1})),
               std::invalid_argument);
  EXPECT_EQ(acc.summary().num_samples, 0u);
  MpjaBins bins;
  EXPECT_THROW(bins.add(std::numeric_limits<double>::quiet_NaN(), errors_of({1}, {1})),
               std::invalid_argument);
  EXPECT_THROW(bins.add(1.0, uneven), std::invalid_argument);
  EXPECT_TRUE(bins.bins().empty());
  EXPECT_THROW(MpjaBins(MetricOptions{}, 0), std::invalid_argument);
}

}  // namespace
}  // namespace fishproj
