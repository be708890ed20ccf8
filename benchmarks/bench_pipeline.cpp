// The per-person pipeline by stage, on the sample's full-view person (opencv-doc's photo rotated
// into the mv_2p4mp_195 lens, examples/common/sample.hpp), single-threaded: the crop camera and
// warp (the default anti-aliasing, and the DS crop's also supersampled and without), the network
// (BlazePose full through OpenCV DNN), the solve; and the network alone for lite, full and
// heavy. The geometry (crop camera + warp + solve) is to stay under 5 % of the
// network's time. Needs models/ (scripts/setup_models.sh) and opencv-doc's photo.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <fishproj/interop/opencv.hpp>
#include <fishproj/pose/pipeline.hpp>
#include <map>
#include <memory>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "crop_network.hpp"
#include "sample.hpp"

namespace {

namespace sample = fishproj::examples::sample;

struct Fixture {
  cv::Mat photo;
  fishproj::Image<std::uint8_t> fish;
  fishproj::Box box;
  std::map<std::string, std::unique_ptr<fishproj::examples::BlazePoseNetwork>> nets;
  std::string error;

  Fixture() {
    cv::setNumThreads(1);
    const cv::Mat bgr = cv::imread(sample::kPhotoPath, cv::IMREAD_COLOR);
    if (bgr.empty()) {
      error = std::string("cannot read ") + sample::kPhotoPath;
      return;
    }
    cv::cvtColor(bgr, photo, cv::COLOR_BGR2RGB);
    fish = sample::render_fisheye(fishproj::interop::view<const std::uint8_t>(photo),
                                  sample::sample_rotation());
    box = sample::fisheye_box(sample::full_view_box(), sample::sample_rotation());
  }
  fishproj::examples::BlazePoseNetwork* net(const std::string& variant) {
    auto& n = nets[variant];
    if (!n) {
      try {
        n = std::make_unique<fishproj::examples::BlazePoseNetwork>(FISHPROJ_MODEL_DIR, variant);
      } catch (const std::exception& e) {
        error = e.what();
        return nullptr;
      }
    }
    return n.get();
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void BM_PipelinePerson(benchmark::State& state, fishproj::Projection projection, int stage,
                       fishproj::AntiAlias anti_alias = fishproj::PersonOptions().warp.anti_alias) {
  Fixture& f = fixture();
  auto* net = f.error.empty() ? f.net("full") : nullptr;
  if (!net) {
    state.SkipWithError(f.error.c_str());
    return;
  }
  const fishproj::DoubleSphere<double> lens = sample::fisheye_camera();
  fishproj::PersonOptions options;
  options.projection = projection;
  options.warp.anti_alias = anti_alias;
  const fishproj::PersonEstimate e =
      fishproj::estimate_person(*net, lens, std::as_const(f.fish).view(), f.box, options);
  for (auto _ : state) {
    if (stage == 0) {  // crop camera + warp
      const auto crop = fishproj::make_crop_camera(lens, Eigen::Vector2i(1920, 1200), f.box,
                                                   projection, net->crop_options());
      auto img = fishproj::warp_crop(std::as_const(f.fish).view(), crop, lens, options.warp);
      benchmark::DoNotOptimize(img.data());
    } else if (stage == 1) {  // network
      auto p = net->predict(std::as_const(e.crop_rgb).view());
      benchmark::DoNotOptimize(p.uv_crop.data());
    } else {  // solve + 2D joints into the image
      auto pose = fishproj::solve_absolute_pose(e.crop, e.prediction.uv_crop,
                                                e.prediction.offsets_mm, options.pose);
      Eigen::Vector2d uv;
      for (Eigen::Index j = 0; j < e.prediction.uv_crop.cols(); ++j) {
        benchmark::DoNotOptimize(fishproj::crop_to_input(
            e.crop, lens, Eigen::Vector2d(e.prediction.uv_crop.col(j)), uv));
      }
      benchmark::DoNotOptimize(pose.joints.data());
    }
  }
}

void BM_Network(benchmark::State& state, const char* variant) {
  Fixture& f = fixture();
  auto* net = f.error.empty() ? f.net(variant) : nullptr;
  if (!net) {
    state.SkipWithError(f.error.c_str());
    return;
  }
  cv::Mat crop;
  cv::resize(f.photo(cv::Rect(0, 0, 480, 480)), crop, cv::Size(256, 256), 0, 0, cv::INTER_AREA);
  const auto view = fishproj::interop::view<const std::uint8_t>(crop);
  for (auto _ : state) {
    auto p = net->predict(view);
    benchmark::DoNotOptimize(p.uv_crop.data());
  }
}

using fishproj::Projection;
BENCHMARK_CAPTURE(BM_PipelinePerson, DS_warp, Projection::kDoubleSphere, 0)
    ->Name("pipeline/person/DS/warp")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PipelinePerson, DS_warp_supersample, Projection::kDoubleSphere, 0,
                  fishproj::AntiAlias::kSupersample)
    ->Name("pipeline/person/DS/warp_supersample")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PipelinePerson, DS_warp_none, Projection::kDoubleSphere, 0,
                  fishproj::AntiAlias::kNone)
    ->Name("pipeline/person/DS/warp_none")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PipelinePerson, DS_network, Projection::kDoubleSphere, 1)
    ->Name("pipeline/person/DS/network")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PipelinePerson, DS_solve, Projection::kDoubleSphere, 2)
    ->Name("pipeline/person/DS/solve")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PipelinePerson, PH_warp, Projection::kPinhole, 0)
    ->Name("pipeline/person/PH/warp")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PipelinePerson, PH_network, Projection::kPinhole, 1)
    ->Name("pipeline/person/PH/network")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_PipelinePerson, PH_solve, Projection::kPinhole, 2)
    ->Name("pipeline/person/PH/solve")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Network, lite, "lite")
    ->Name("pipeline/network/lite")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Network, full, "full")
    ->Name("pipeline/network/full")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Network, heavy, "heavy")
    ->Name("pipeline/network/heavy")
    ->Unit(benchmark::kMillisecond);

}  // namespace
