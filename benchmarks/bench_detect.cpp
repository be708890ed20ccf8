// fishproj — wide-angle camera geometry. BSD-3-Clause.
// Person detection on the 1920x1200 sample fisheye image (examples/common/sample.hpp: the
// photo rotated into the mv_2p4mp_195 lens): detect_fisheye() whole, i.e. the views rendered
// by the library's warp, the detector in each, the boxes mapped back and merged (the views'
// layout made once, outside the loop, as fishproj_pose does), per detector (OpenCV's HOG,
// BlazePose's person detector through OpenCV DNN), view set (the raw image resized to the
// views' resolution, the panorama, the pinhole views of 90 and 120 deg) and orientation (up
// known: the level camera's; not known: the view set at the detector's search_rolls(), 12 for
// HOG, 1 for BlazePose's), at 300 px per radian as in tests/test_detect.cpp. One thread
// (cv::setNumThreads(1)).
#include <benchmark/benchmark.h>

#include <memory>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <tuple>

#include "blazepose_detector.hpp"
#include "detector.hpp"
#include "sample.hpp"

namespace {

namespace sample = fishproj::examples::sample;
using fishproj::examples::DetectViews;

struct DetectFixture {
  cv::Mat fisheye;  // RGB
  std::unique_ptr<fishproj::examples::HogDetector> hog;
  std::unique_ptr<fishproj::examples::BlazePoseDetector> blazepose;
  std::string error, blazepose_error;

  DetectFixture() {
    cv::setNumThreads(1);
    const cv::Mat bgr = cv::imread(sample::kPhotoPath, cv::IMREAD_COLOR);
    if (bgr.empty()) {
      error = std::string("cannot read ") + sample::kPhotoPath;
      return;
    }
    cv::Mat photo;
    cv::cvtColor(bgr, photo, cv::COLOR_BGR2RGB);
    const auto fish = sample::render_fisheye(fishproj::interop::view<const std::uint8_t>(photo),
                                             sample::sample_rotation());
    fisheye = fishproj::interop::to_mat(fish.view()).clone();
    hog = std::make_unique<fishproj::examples::HogDetector>();
    try {
      blazepose = std::make_unique<fishproj::examples::BlazePoseDetector>(
          std::string(FISHPROJ_MODEL_DIR) + "/blazepose_detector.onnx");
    } catch (const std::exception& e) {
      blazepose_error = e.what();
    }
  }
};

DetectFixture& detect_fixture() {
  static DetectFixture f;
  return f;
}

void BM_Detect(benchmark::State& state, bool blazepose, DetectViews views, double fov,
               bool up_known) {
  DetectFixture& f = detect_fixture();
  if (!f.error.empty() || (blazepose && !f.blazepose)) {
    state.SkipWithError((f.error.empty() ? f.blazepose_error : f.error).c_str());
    return;
  }
  const fishproj::examples::Detector& detector =
      blazepose ? static_cast<const fishproj::examples::Detector&>(*f.blazepose) : *f.hog;
  fishproj::examples::DetectOptions options;
  options.views = views;
  options.view.pixels_per_radian = 300;
  options.view.pinhole_fov_deg = fov;
  if (up_known) {
    options.view.up = Eigen::Vector3d(0, -1, 0);
  } else {
    options.view.rolls_deg = fishproj::examples::search_rolls(detector);
  }
  const auto camera = sample::fisheye_camera();
  const auto views_of = fishproj::examples::detection_views(
      camera, Eigen::Vector2i(f.fisheye.cols, f.fisheye.rows), options);
  std::size_t found = 0;
  for (auto _ : state) {
    const auto people =
        fishproj::examples::detect_fisheye(detector, f.fisheye, camera, views_of, options);
    found = people.size();
    benchmark::DoNotOptimize(people.data());
  }
  state.counters["people"] = double(found);
  state.counters["views"] = double(views_of.size());
}

const bool registered = [] {
  for (const bool blazepose : {false, true}) {
    for (const auto& [name, views, fov] :
         {std::tuple{"raw", DetectViews::kRaw, 90.0},
          std::tuple{"panorama", DetectViews::kPanorama, 90.0},
          std::tuple{"pinhole90", DetectViews::kPinhole, 90.0},
          std::tuple{"pinhole120", DetectViews::kPinhole, 120.0}}) {
      for (const bool up_known : {true, false}) {
        if (views == DetectViews::kRaw && !up_known) continue;  // the raw image has no rolls
        const std::string label = std::string("detect/") + (blazepose ? "blazepose/" : "hog/") +
                                  name + (up_known ? "/up" : "/no_up") + "/1920x1200";
        benchmark::RegisterBenchmark(label.c_str(), BM_Detect, blazepose, views, fov, up_known)
            ->Unit(benchmark::kMillisecond)
            ->MeasureProcessCPUTime()
            ->UseRealTime();
      }
    }
  }
  return true;
}();

}  // namespace
