// Target calibration: fishproj's DS fit and OpenCV's cv::fisheye::calibrate (KB4) and
// cv::omnidir::calibrate (Mei's unified model) on the same synthetic views, 20 board poses
// with 0.2 px corner noise (the test set of test_calibrate.cpp). Each benchmark reports the
// final RMS reprojection error (sqrt of the mean squared residual length, in pixels, over the
// views it used) as a counter; items are corners.
//   - 20views: mv_2p4mp_195, a 195 degree lens on a 1920x1200 sensor that cuts the image
//     circle, so every corner is less than 90 degrees off the axis, where OpenCV's KB4 works;
//   - 20views_past90: tumvi_512_cam0, the whole 195 degree circle in 512x512: corners up to
//     about 95 degrees off the axis.
#include <benchmark/benchmark.h>

#include <cmath>
#include <fishproj/calib/calibrate.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <vector>
#if __has_include(<opencv2/ccalib/omnidir.hpp>)
#include <opencv2/ccalib/omnidir.hpp>
#define FISHPROJ_BENCH_OMNIDIR 1
#endif

#include "lenses.hpp"
#include "render_board.hpp"

namespace {

using namespace fishproj;

struct Views {
  int width = 0, height = 0;
  std::vector<CalibrationView> views;
  std::vector<cv::Mat> object, image;  // OpenCV's layout: 1 x N CV_64FC3 / CV_64FC2 per view
  int corners = 0;
};

const Views& synthetic(const char* lens_name) {
  static std::vector<std::pair<std::string, Views>> cache;
  for (const auto& [name, v] : cache)
    if (name == lens_name) return v;
  const auto& lens = examples::lens(lens_name);
  const examples::Board board{6, 9, 0.04};
  examples::PoseSampling sampling;
  sampling.num_views = 20;
  sampling.max_angle_deg = lens.approx_fov_deg / 2;
  sampling.seed = 3;
  const auto camera = lens.camera();
  std::mt19937 rng(103);
  Views v;
  v.width = lens.width;
  v.height = lens.height;
  for (const auto& T :
       examples::random_board_poses(camera, lens.width, lens.height, board, sampling)) {
    CalibrationView view{board.points(), examples::project_corners(camera, board, T, 0.2, rng)};
    cv::Mat object(1, int(view.corners.size()), CV_64FC3);
    cv::Mat image(1, int(view.corners.size()), CV_64FC2);
    for (int i = 0; i < object.cols; ++i) {
      const auto& b = view.board_points[std::size_t(i)];
      const auto& c = view.corners[std::size_t(i)];
      object.at<cv::Vec3d>(0, i) = cv::Vec3d(b.x(), b.y(), b.z());
      image.at<cv::Vec2d>(0, i) = cv::Vec2d(c.x(), c.y());
    }
    v.corners += object.cols;
    v.views.push_back(std::move(view));
    v.object.push_back(object);
    v.image.push_back(image);
  }
  cache.emplace_back(lens_name, std::move(v));
  return cache.back().second;
}

/// sqrt(mean |projected - observed|^2) over the listed views.
double rms(const std::vector<cv::Mat>& projected, const Views& v, const std::vector<int>& used) {
  double sum = 0;
  int n = 0;
  for (std::size_t j = 0; j < used.size(); ++j) {
    const cv::Mat& observed = v.image[std::size_t(used[j])];
    for (int i = 0; i < observed.cols; ++i, ++n) {
      const cv::Vec2d d = projected[j].at<cv::Vec2d>(0, i) - observed.at<cv::Vec2d>(0, i);
      sum += d.dot(d);
    }
  }
  return std::sqrt(sum / n);
}

void BM_FishprojDs(benchmark::State& state, const char* lens) {
  const Views& v = synthetic(lens);
  CalibrationResult r;
  for (auto _ : state) {
    r = calibrate<DoubleSphere>(v.width, v.height, v.views);
    benchmark::DoNotOptimize(r.params.data());
  }
  state.counters["rms_px"] = r.rms_px;
  state.counters["fx"] = r.params[0];
  state.SetItemsProcessed(state.iterations() * v.corners);
}

void BM_OpenCvFisheye(benchmark::State& state, const char* lens) {
  const Views& v = synthetic(lens);
  cv::Matx33d K;
  cv::Vec4d D;
  std::vector<cv::Vec3d> rvecs, tvecs;
  for (auto _ : state) {
    K = cv::Matx33d::zeros();
    D = cv::Vec4d::all(0);
    try {
      const double returned = cv::fisheye::calibrate(
          v.object, v.image, cv::Size(v.width, v.height), K, D, rvecs, tvecs,
          cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_FIX_SKEW,
          cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-10));
      benchmark::DoNotOptimize(returned);
    } catch (const cv::Exception& e) {  // its initialisation divides by x/z
      state.SkipWithError(("cv::fisheye::calibrate threw: " + e.msg).c_str());
      return;
    }
  }
  std::vector<cv::Mat> projected(v.object.size());
  std::vector<int> used;
  for (std::size_t i = 0; i < v.object.size(); ++i) {
    cv::fisheye::projectPoints(v.object[i], projected[i], rvecs[i], tvecs[i], K, D);
    used.push_back(int(i));
  }
  state.counters["rms_px"] = rms(projected, v, used);
  state.counters["fx"] = K(0, 0);
  state.SetItemsProcessed(state.iterations() * v.corners);
}

#ifdef FISHPROJ_BENCH_OMNIDIR
void BM_OpenCvOmnidir(benchmark::State& state, const char* lens) {
  const Views& v = synthetic(lens);
  cv::Mat K, D, xi, idx;
  std::vector<cv::Mat> rvecs, tvecs;
  for (auto _ : state) {
    K.release(), D.release(), xi.release(), idx.release();
    try {
      const double returned = cv::omnidir::calibrate(
          v.object, v.image, cv::Size(v.width, v.height), K, xi, D, rvecs, tvecs,
          cv::omnidir::CALIB_FIX_SKEW,
          cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-8), idx);
      benchmark::DoNotOptimize(returned);
    } catch (const cv::Exception& e) {
      state.SkipWithError(("cv::omnidir::calibrate threw: " + e.msg).c_str());
      return;
    }
  }
  // omnidir drops the views its initialisation cannot use; idx lists the ones it kept.
  std::vector<int> used(idx.begin<int>(), idx.end<int>());
  std::vector<cv::Mat> projected(used.size());
  for (std::size_t j = 0; j < used.size(); ++j)
    cv::omnidir::projectPoints(v.object[std::size_t(used[j])], projected[j], rvecs[j], tvecs[j], K,
                               xi.at<double>(0), D);
  state.counters["rms_px"] = rms(projected, v, used);
  state.counters["views_used"] = double(used.size());
  state.SetItemsProcessed(state.iterations() * v.corners);
}
#endif

// Seconds per omnidir run: one iteration is enough there.
[[maybe_unused]] const bool registered = [] {
  for (const auto& [set, lens] :
       {std::pair{"20views", "mv_2p4mp_195"}, std::pair{"20views_past90", "tumvi_512_cam0"}}) {
    const std::string suffix = std::string("/") + set;
    benchmark::RegisterBenchmark(("calib/ds" + suffix).c_str(), BM_FishprojDs, lens)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("calib/opencv_fisheye" + suffix).c_str(), BM_OpenCvFisheye, lens)
        ->Unit(benchmark::kMillisecond);
#ifdef FISHPROJ_BENCH_OMNIDIR
    benchmark::RegisterBenchmark(("calib/opencv_omnidir" + suffix).c_str(), BM_OpenCvOmnidir, lens)
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
#endif
  }
  return true;
}();

}  // namespace
