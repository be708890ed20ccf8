// Person crops: fused warp, map generation and remap for a 256x256 crop of a person about 1 m
// from a 195 deg double-sphere lens, near the image edge (1920x1200 RGB input), with OpenCV's
// fisheye map + remap and remap alone as peers in the same binary. Single thread.
#include <benchmark/benchmark.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <fishproj/fishproj.hpp>
#include <fishproj/interop/opencv.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "lenses.hpp"
#include "scene.hpp"

namespace {

using fishproj::Projection;

/// The input image, lens and person box, made once.
struct Setup {
  fishproj::DoubleSphere<double> lens;
  Eigen::Vector2i size;
  fishproj::Image<std::uint8_t> image;
  fishproj::Box box;

  explicit Setup(double distance) {
    const auto& l = fishproj::examples::lens("mv_2p4mp_195");
    lens = l.camera();
    size = {l.width, l.height};
    const fishproj::examples::Room room(distance);  // 58 deg right of the axis
    image = fishproj::examples::render<std::uint8_t>(room, lens, Eigen::Matrix3d::Identity(),
                                                     l.width, l.height, 3);
    box = room.person_box(lens);
    cv::setNumThreads(1);
  }
  fishproj::CropCamera<double> crop(Projection p) const {
    return fishproj::make_crop_camera(lens, size, box, p);
  }
};

/// The person 1 m from the lens (the main case: the crop zooms out about 5x), or 3 m (about
/// 1.5x, where sampling is not bound by memory traffic).
const Setup& setup(bool far = false) {
  static const Setup near_person(1.0), far_person(3.0);
  return far ? far_person : near_person;
}

/// KB4 coefficients (OpenCV fisheye) approximating the DS lens's radial profile up to 90 deg,
/// by linear least squares on theta_d(theta) - theta = k1 theta^3 + ... + k4 theta^9.
cv::Vec4d fit_kb4(const fishproj::DoubleSphere<double>& ds) {
  constexpr int n = 90;
  Eigen::Matrix<double, n, 4> A;
  Eigen::Matrix<double, n, 1> b;
  for (int i = 0; i < n; ++i) {
    const double theta = (i + 1) * (M_PI / 2) / n;
    Eigen::Vector2d uv;
    ds.project(Eigen::Vector3d(std::sin(theta), 0, std::cos(theta)), uv);
    const double theta_d = (uv.x() - ds.params()[2]) / ds.params()[0];
    for (int k = 0; k < 4; ++k) A(i, k) = std::pow(theta, 3 + 2 * k);
    b[i] = theta_d - theta;
  }
  const Eigen::Matrix4d AtA = A.transpose().lazyProduct(A);
  const Eigen::Vector4d k = AtA.ldlt().solve(A.transpose().lazyProduct(b));
  return {k[0], k[1], k[2], k[3]};
}

void report(benchmark::State& state) { state.SetItemsProcessed(state.iterations() * 256 * 256); }

void fused(benchmark::State& state, Projection p, fishproj::MapMode mode, bool far) {
  const Setup& s = setup(far);
  const auto crop = s.crop(p);
  fishproj::Image<std::uint8_t> out(256, 256, 3);
  fishproj::WarpOptions options;
  options.map.mode = mode;
  for (auto _ : state) {
    fishproj::warp_crop(s.image.view(), crop, s.lens, out.view(), options);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  report(state);
}

void map_only(benchmark::State& state, bool far) {
  const Setup& s = setup(far);
  const auto crop = s.crop(Projection::kPinhole);
  fishproj::WarpMap map;
  for (auto _ : state) {
    fishproj::fill_warp_map(map, crop, s.lens, s.size);
    benchmark::DoNotOptimize(map.x.data());
    benchmark::ClobberMemory();
  }
  report(state);
}

void remap_only(benchmark::State& state, bool far) {
  const Setup& s = setup(far);
  const fishproj::WarpMap map =
      fishproj::make_warp_map(s.crop(Projection::kPinhole), s.lens, s.size);
  fishproj::Image<std::uint8_t> out(256, 256, 3);
  for (auto _ : state) {
    fishproj::remap(s.image.view(), map, out.view());
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  report(state);
}

/// OpenCV's path for the same crop: fisheye::initUndistortRectifyMap with R = R_crop_cam and
/// P = the pinhole crop's intrinsics (fixed-point CV_16SC2 maps, its fastest), then remap.
void opencv_map_and_remap(benchmark::State& state, bool far) {
  const Setup& s = setup(far);
  const auto crop = s.crop(Projection::kPinhole);
  const auto k = crop.camera.params();
  const auto& d = s.lens.params();
  const cv::Matx33d K(d[0], 0, d[2], 0, d[1], d[3], 0, 0, 1);
  const cv::Matx33d P(k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1);
  cv::Matx33d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = crop.R_crop_cam(r, c);
  const cv::Vec4d D = fit_kb4(s.lens);
  const cv::Mat src = fishproj::interop::to_mat(s.image.view());
  cv::Mat map1, map2, dst;
  for (auto _ : state) {
    cv::fisheye::initUndistortRectifyMap(K, D, R, P, cv::Size(256, 256), CV_16SC2, map1, map2);
    cv::remap(src, dst, map1, map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    benchmark::DoNotOptimize(dst.data);
    benchmark::ClobberMemory();
  }
  report(state);
}

/// cv::remap alone with precomputed fixed-point maps (fishproj's DS -> PH map, exported).
void opencv_remap(benchmark::State& state, bool far) {
  const Setup& s = setup(far);
  const auto maps = fishproj::interop::to_cv_map_16sc2(
      fishproj::make_warp_map(s.crop(Projection::kPinhole), s.lens, s.size));
  const cv::Mat src = fishproj::interop::to_mat(s.image.view());
  cv::Mat dst;
  for (auto _ : state) {
    cv::remap(src, dst, maps.first, maps.second, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
    benchmark::DoNotOptimize(dst.data);
    benchmark::ClobberMemory();
  }
  report(state);
}

/// Microseconds, and a "min" over repetitions (--benchmark_repetitions=N): on a shared machine
/// the fastest repetition is the one least disturbed.
benchmark::internal::Benchmark* configure(benchmark::internal::Benchmark* b) {
  return b->Unit(benchmark::kMicrosecond)
      ->ComputeStatistics("min", [](const std::vector<double>& v) {
        return *std::min_element(v.begin(), v.end());
      });
}

const int registered = [] {
  for (bool far : {false, true}) {
    const std::string tag = far ? "/person_3m" : "";
    for (Projection p : fishproj::kProjections) {
      if (far && p != Projection::kPinhole) continue;
      const std::string name =
          "warp/fused/DS_to_" + std::string(fishproj::short_name(p)) + "/256/u8c3" + tag;
      configure(benchmark::RegisterBenchmark(name.c_str(), fused, p,
                                             fishproj::MapMode::kInterpolated, far));
    }
    configure(benchmark::RegisterBenchmark(("warp/fused_exact/DS_to_PH/256/u8c3" + tag).c_str(),
                                           fused, Projection::kPinhole, fishproj::MapMode::kExact,
                                           far));
    configure(benchmark::RegisterBenchmark(("warp/map/DS_to_PH/256" + tag).c_str(), map_only, far));
    configure(benchmark::RegisterBenchmark(("warp/remap/DS_to_PH/256/u8c3" + tag).c_str(),
                                           remap_only, far));
    configure(benchmark::RegisterBenchmark(("peer/opencv_fisheye_map_and_remap/256" + tag).c_str(),
                                           opencv_map_and_remap, far));
    configure(
        benchmark::RegisterBenchmark(("peer/opencv_remap/256" + tag).c_str(), opencv_remap, far));
  }
  return 0;
}();

}  // namespace
