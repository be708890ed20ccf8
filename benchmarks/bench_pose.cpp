// The absolute-pose solve for one person (17 joints) and MBBA per box, each next to a peer:
// the same least squares solved the textbook way (OpenCV's QR on the stacked 3N x 3 ray
// system; its SVD on the stacked 2N x 3 pinhole system, as MeTRAbs's lstsq does), and MBBA
// with atan2 on every pair of box points.
#include <benchmark/benchmark.h>

#include <array>
#include <fishproj/pose/absolute_pose.hpp>
#include <fishproj/pose/extent.hpp>
#include <opencv2/core.hpp>
#include <random>
#include <vector>

#include "lenses.hpp"
#include "skeleton.hpp"

namespace {

using fishproj::examples::h36m::kNumJoints;
using Pixels = Eigen::Matrix<double, 2, kNumJoints>;
using Joints = Eigen::Matrix<double, 3, kNumJoints>;

/// Crop predictions for a set of people: a DS crop of each, exact 2D + 1 px noise, exact 3D.
struct People {
  std::vector<fishproj::CropCamera<double>> crops;
  std::vector<Pixels> uv;
  std::vector<Joints> offsets;
  std::vector<fishproj::Box> boxes;
};

const People& people() {
  static const People p = [] {
    People out;
    const auto& lens = fishproj::examples::lens("mv_2p4mp_195");
    const Eigen::Vector2i size(lens.width, lens.height);
    std::mt19937_64 rng(17);
    std::normal_distribution<double> noise(0, 1);
    while (out.crops.size() < 64) {
      const auto scene = fishproj::examples::random_scene(lens.camera(), size, rng);
      const fishproj::Box box = fishproj::examples::person_box(scene.uv, 0.15, size);
      const auto crop =
          fishproj::make_crop_camera(lens.camera(), size, box, fishproj::Projection::kDoubleSphere);
      const Joints in_crop = crop.R_crop_cam * scene.joints_cam;
      Pixels uv;
      bool ok = true;
      for (int j = 0; j < kNumJoints; ++j) {
        Eigen::Vector2d q;
        ok = crop.camera.project(in_crop.col(j), q) && ok;
        uv.col(j) = q + Eigen::Vector2d(noise(rng), noise(rng));
      }
      Eigen::Vector3d ray;
      for (int j = 0; j < kNumJoints && ok; ++j)
        ok = crop.camera.unproject(uv.col(j), ray) && ray.z() > 0;
      if (!ok) continue;
      out.crops.push_back(crop);
      out.uv.push_back(uv);
      out.offsets.push_back(in_crop.colwise() - in_crop.col(0));
      out.boxes.push_back(box);
    }
    return out;
  }();
  return p;
}

void solve(benchmark::State& state, fishproj::PoseFormulation formulation) {
  const People& p = people();
  fishproj::PoseOptions options;
  options.formulation = formulation;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::size_t i = 0;
  for (auto _ : state) {
    const auto result = fishproj::solve_absolute_pose(p.crops[i], p.uv[i], p.offsets[i], options);
    sum += result.joints.col(3);
    i = (i + 1) % p.crops.size();
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(state.iterations());
}

/// The ray form stacked as 3N x 3 ([d_j]x t = -[d_j]x P_j) and solved by cv::solve's QR, with
/// the same unprojection: what a direct implementation would write.
void BM_SolveRayOpenCvQr(benchmark::State& state) {
  const People& p = people();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::size_t i = 0;
  cv::Mat A(3 * kNumJoints, 3, CV_64F), b(3 * kNumJoints, 1, CV_64F), t;
  for (auto _ : state) {
    const auto& camera = std::get<fishproj::DoubleSphere<double>>(p.crops[i].camera.variant());
    for (int j = 0; j < kNumJoints; ++j) {
      Eigen::Vector3d d;
      camera.unproject(p.uv[i].col(j), d);
      Eigen::Matrix<double, 3, 3, Eigen::RowMajor> cross;
      cross << 0, -d.z(), d.y(), d.z(), 0, -d.x(), -d.y(), d.x(), 0;
      Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(A.ptr<double>(3 * j)) = cross;
      Eigen::Map<Eigen::Vector3d>(b.ptr<double>(3 * j)) = -cross * p.offsets[i].col(j);
    }
    cv::solve(A, b, t, cv::DECOMP_QR);
    sum += Eigen::Vector3d(t.at<double>(0), t.at<double>(1), t.at<double>(2));
    i = (i + 1) % p.crops.size();
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(state.iterations());
}

/// The pinhole form stacked as 2N x 3 and solved by cv::solve(DECOMP_SVD), like MeTRAbs's
/// tf.linalg.lstsq, with the same unprojection.
void BM_SolvePinholeOpenCvSvd(benchmark::State& state) {
  const People& p = people();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::size_t i = 0;
  cv::Mat A(2 * kNumJoints, 3, CV_64F), b(2 * kNumJoints, 1, CV_64F), t;
  for (auto _ : state) {
    const auto& camera = std::get<fishproj::DoubleSphere<double>>(p.crops[i].camera.variant());
    for (int j = 0; j < kNumJoints; ++j) {
      Eigen::Vector3d d;
      camera.unproject(p.uv[i].col(j), d);
      const double x = d.x() / d.z(), y = d.y() / d.z();
      const Eigen::Vector3d P = p.offsets[i].col(j);
      double* a0 = A.ptr<double>(2 * j);
      double* a1 = A.ptr<double>(2 * j + 1);
      a0[0] = 1, a0[1] = 0, a0[2] = -x;
      a1[0] = 0, a1[1] = 1, a1[2] = -y;
      b.at<double>(2 * j) = x * P.z() - P.x();
      b.at<double>(2 * j + 1) = y * P.z() - P.y();
    }
    cv::solve(A, b, t, cv::DECOMP_SVD);
    sum += Eigen::Vector3d(t.at<double>(0), t.at<double>(1), t.at<double>(2));
    i = (i + 1) % p.crops.size();
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(state.iterations());
}

void BM_Mbba(benchmark::State& state) {
  const People& p = people();
  const auto lens = fishproj::examples::lens("mv_2p4mp_195").camera();
  double sum = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    sum += fishproj::mbba(lens, p.boxes[i]);
    i = (i + 1) % p.boxes.size();
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(state.iterations());
}

/// MBBA with atan2 on all 28 pairs of the eight box rays.
void BM_MbbaAllPairsAtan2(benchmark::State& state) {
  const People& p = people();
  const auto lens = fishproj::examples::lens("mv_2p4mp_195").camera();
  double sum = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    const fishproj::Box& box = p.boxes[i];
    std::array<Eigen::Vector3d, 8> rays;
    const auto corners = box.corners(), sides = box.side_midpoints();
    for (int k = 0; k < 8; ++k) lens.unproject(k < 4 ? corners[k] : sides[k - 4], rays[k]);
    double best = 0;
    for (int a = 0; a < 8; ++a) {
      for (int c = a + 1; c < 8; ++c)
        best = std::max(best, fishproj::angle_between(rays[a], rays[c]));
    }
    sum += best;
    i = (i + 1) % p.boxes.size();
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(state.iterations());
}

BENCHMARK_CAPTURE(solve, ray, fishproj::PoseFormulation::kRay)->Name("pose/solve/ray/17");
BENCHMARK_CAPTURE(solve, pinhole, fishproj::PoseFormulation::kPinhole)
    ->Name("pose/solve/pinhole/17");
BENCHMARK(BM_SolveRayOpenCvQr)->Name("pose/solve/ray_opencv_qr_peer/17");
BENCHMARK(BM_SolvePinholeOpenCvSvd)->Name("pose/solve/pinhole_opencv_svd_peer/17");
BENCHMARK(BM_Mbba)->Name("pose/mbba");
BENCHMARK(BM_MbbaAllPairsAtan2)->Name("pose/mbba/all_pairs_atan2_peer");

}  // namespace
