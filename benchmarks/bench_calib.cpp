// Target calibration: fishproj's DS fit and OpenCV's cv::fisheye::calibrate (KB4) and
// cv::omnidir::calibrate (Mei's unified model) on the same synthetic views, 20 board poses
// with 0.2 px corner noise (the test set of test_calibrate.cpp). Each benchmark reports the
// final RMS reprojection error (sqrt of the mean squared residual length, in pixels, over the
// views it used) as a counter; items are corners.
//   - 20views: mv_2p4mp_195, a 195 degree lens on a 1920x1200 sensor that cuts the image
//     circle, so every corner is less than 90 degrees off the axis, where OpenCV's KB4 works;
//   - 20views_past90: tumvi_512_cam0, the whole 195 degree circle in 512x512: corners up to
//     about 95 degrees off the axis;
//   - photos13: the 13 chessboard photos of a real camera in Debian's opencv-doc
//     (left01.jpg ... left14.jpg, 640x480, a 9x6 board), corners found once by
//     fishproj_calibrate's default detection; fishproj's KB4 and DS fits against
//     cv::fisheye::calibrate (KB4) and cv::calibrateCamera (5 coefficients).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <filesystem>
#include <fishproj/calib/calibrate.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>
#if __has_include(<opencv2/ccalib/omnidir.hpp>)
#include <opencv2/ccalib/omnidir.hpp>
#define FISHPROJ_BENCH_OMNIDIR 1
#endif

#include "lenses.hpp"
#include "render_board.hpp"

#ifndef FISHPROJ_OPENCV_SAMPLES_DIR
#define FISHPROJ_OPENCV_SAMPLES_DIR "/usr/share/doc/opencv-doc/examples/data"
#endif

namespace {

using namespace fishproj;

struct Views {
  int width = 0, height = 0;
  std::vector<CalibrationView> views;
  std::vector<cv::Mat> object, image;  // OpenCV's layout: 1 x N CV_64FC3 / CV_64FC2 per view
  int corners = 0;
};

void add_view(Views& v, CalibrationView view) {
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

/// The opencv-doc photos' corners; no views when the photos are missing or a board is not found.
Views photos() {
  namespace fs = std::filesystem;
  Views v;
  std::vector<fs::path> files;
  if (fs::is_directory(FISHPROJ_OPENCV_SAMPLES_DIR))
    for (const auto& entry : fs::directory_iterator(FISHPROJ_OPENCV_SAMPLES_DIR)) {
      const std::string name = entry.path().filename().string();
      if (name.size() == 10 && name.rfind("left", 0) == 0 && name.substr(6) == ".jpg")
        files.push_back(entry.path());
    }
  std::sort(files.begin(), files.end());
  const examples::Board board{6, 9, 0.025};
  for (const auto& file : files) {
    const cv::Mat gray = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
    if (gray.empty()) return {};
    const auto found = examples::find_corners(gray, board);
    if (found.corners.empty()) return {};
    v.width = gray.cols;
    v.height = gray.rows;
    add_view(v, {board.points(), found.corners});
  }
  return v;
}

const Views& synthetic(const char* lens_name) {
  static std::vector<std::pair<std::string, Views>> cache;
  for (const auto& [name, v] : cache)
    if (name == lens_name) return v;
  if (std::string(lens_name) == "photos") {
    cache.emplace_back(lens_name, photos());
    return cache.back().second;
  }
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
       examples::random_board_poses(camera, lens.width, lens.height, board, sampling))
    add_view(v, {board.points(), examples::project_corners(camera, board, T, 0.2, rng)});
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

/// True when there are views; otherwise the benchmark is skipped with the reason.
bool have_views(benchmark::State& state, const Views& v) {
  if (!v.views.empty()) return true;
  state.SkipWithError("no views: the opencv-doc photos (" FISHPROJ_OPENCV_SAMPLES_DIR
                      "/left*.jpg) are missing or a board was not found");
  return false;
}

void BM_Fishproj(benchmark::State& state, const char* lens, const char* model) {
  const Views& v = synthetic(lens);
  if (!have_views(state, v)) return;
  CalibrationResult r;
  for (auto _ : state) {
    r = calibrate(model, v.width, v.height, v.views);
    benchmark::DoNotOptimize(r.params.data());
  }
  state.counters["rms_px"] = r.rms_px;
  state.counters["fx"] = r.params[0];
  state.SetItemsProcessed(state.iterations() * v.corners);
}

void BM_OpenCvFisheye(benchmark::State& state, const char* lens) {
  const Views& v = synthetic(lens);
  if (!have_views(state, v)) return;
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

void BM_OpenCvCalibrateCamera(benchmark::State& state, const char* lens) {
  const Views& v = synthetic(lens);
  if (!have_views(state, v)) return;
  cv::Mat K, D;
  std::vector<cv::Mat> rvecs, tvecs;
  std::vector<cv::Mat> object(v.object.size()), image(v.image.size());
  for (std::size_t i = 0; i < object.size(); ++i) {  // calibrateCamera takes float points
    v.object[i].convertTo(object[i], CV_32FC3);
    v.image[i].convertTo(image[i], CV_32FC2);
  }
  for (auto _ : state) {
    K.release(), D.release();
    const double returned = cv::calibrateCamera(
        object, image, cv::Size(v.width, v.height), K, D, rvecs, tvecs, 0,
        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, DBL_EPSILON));
    benchmark::DoNotOptimize(returned);
  }
  std::vector<cv::Mat> projected(v.object.size());
  std::vector<int> used;
  for (std::size_t i = 0; i < v.object.size(); ++i) {
    cv::projectPoints(v.object[i], rvecs[i], tvecs[i], K, D, projected[i]);
    projected[i] = projected[i].reshape(2, 1);  // it returns N x 1
    used.push_back(int(i));
  }
  state.counters["rms_px"] = rms(projected, v, used);
  state.counters["fx"] = K.at<double>(0, 0);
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
    benchmark::RegisterBenchmark(("calib/ds" + suffix).c_str(), BM_Fishproj, lens, "ds")
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("calib/opencv_fisheye" + suffix).c_str(), BM_OpenCvFisheye, lens)
        ->Unit(benchmark::kMillisecond);
#ifdef FISHPROJ_BENCH_OMNIDIR
    benchmark::RegisterBenchmark(("calib/opencv_omnidir" + suffix).c_str(), BM_OpenCvOmnidir, lens)
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
#endif
  }
  benchmark::RegisterBenchmark("calib/ds/photos13", BM_Fishproj, "photos", "ds")
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("calib/kb4/photos13", BM_Fishproj, "photos", "kb4")
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("calib/opencv_fisheye/photos13", BM_OpenCvFisheye, "photos")
      ->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("calib/opencv_calibrate_camera/photos13", BM_OpenCvCalibrateCamera,
                               "photos")
      ->Unit(benchmark::kMillisecond);
  return true;
}();

}  // namespace
