// fishproj_make_sample: the sample fisheye image of fishproj_pose, made from opencv-doc's
// basketball1.png (a pinhole photo of 60 degrees horizontal field of view, see
// examples/common/sample.hpp) rotated about the camera centre into the mv_2p4mp_195 lens, with
// its camera file and person boxes; and, with --experiment, the consistency experiment's table
// (Markdown) and the picture of the five crops at the widest angle.
//
//   fishproj_make_sample --out data/sample            # basketball_ds.png, camera.json, boxes.json
//   fishproj_make_sample --experiment --table t.md --picture crops.png [--network full]
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <fishproj/interop/opencv.hpp>
#include <fishproj/io/formats.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "cli.hpp"
#include "consistency.hpp"
#include "crop_network.hpp"
#include "sample.hpp"

#ifndef FISHPROJ_MODEL_DIR
#define FISHPROJ_MODEL_DIR "models"
#endif

namespace {

namespace sample = fishproj::examples::sample;

cv::Mat read_photo(const std::string& path) {
  const cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);  // grey -> 3 equal channels
  if (bgr.empty()) {
    throw std::invalid_argument("cannot read the photo '" + path +
                                "' (Debian's opencv-doc package; bash scripts/setup.sh)");
  }
  if (bgr.cols != sample::kPhotoWidth || bgr.rows != sample::kPhotoHeight) {
    throw std::invalid_argument("the photo must be 640x480");
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

void write_png(const std::string& path, const cv::Mat& rgb) {
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  if (!cv::imwrite(path, bgr)) throw std::runtime_error("cannot write '" + path + "'");
}

void make_sample(const cv::Mat& rgb, const std::string& dir) {
  std::filesystem::create_directories(dir);
  const Eigen::Matrix3d R = sample::sample_rotation();
  const auto fish = sample::render_fisheye(fishproj::interop::view<const std::uint8_t>(rgb), R);
  write_png(dir + "/basketball_ds.png", fishproj::interop::to_mat(fish.view()));
  fishproj::io::CameraCalibration calib;
  calib.camera = sample::fisheye_camera();
  calib.width = sample::fisheye_size().x();
  calib.height = sample::fisheye_size().y();
  fishproj::io::write_calibration(dir + "/camera.json", {calib});
  nlohmann::json boxes = nlohmann::json::array();
  for (const fishproj::Box& photo_box : {sample::full_view_box(), sample::close_up_box()}) {
    const fishproj::Box b = sample::fisheye_box(photo_box, R);
    const auto r = [](double v) { return std::round(v * 10) / 10; };
    boxes.push_back({r(b.x), r(b.y), r(b.width), r(b.height)});
  }
  std::ofstream(dir + "/boxes.json") << boxes.dump() << "\n";
  std::printf("%s/basketball_ds.png, camera.json, boxes.json %s\n", dir.c_str(),
              boxes.dump().c_str());
}

void experiment(const cv::Mat& rgb, const std::string& model_dir, const std::string& variant,
                fishproj::AntiAlias anti_alias, const std::string& table_path,
                const std::string& picture_path) {
  namespace consistency = fishproj::examples::consistency;
  fishproj::examples::BlazePoseNetwork net(model_dir, variant);
  const auto photo = fishproj::interop::view<const std::uint8_t>(rgb);
  const fishproj::PersonEstimate ref = consistency::reference(net, photo);
  const double widest = sample::widest_angle_deg();
  std::fprintf(stderr, "widest angle %.1f deg\n", widest);
  std::printf("the reference's own 2D joints lie up to %.1f photo px outside the box\n",
              consistency::outside_by(ref.uv_input, sample::full_view_box()));
  std::string table =
      "| angle | MBBA | method | MPJPE (mm) | A-MPJPE (mm) | 2D (photo px) | outside box (px) |\n"
      "|---|---|---|---|---|---|---|\n";
  std::vector<consistency::Row> last;
  for (const double angle : {0.0, 30.0, 60.0, widest, 75.0}) {
    std::fprintf(stderr, "angle %.1f deg\n", angle);
    fishproj::PersonOptions options;
    options.warp.anti_alias = anti_alias;
    const auto rows = consistency::run_angle(net, photo, ref, angle, options);
    for (const auto& row : rows) {
      char line[256];
      std::snprintf(line, sizeof line, "| %.1f°%s | %.1f° | %s | %.1f | %.1f | %.1f | %.1f |\n",
                    row.angle_deg, row.cut ? " (cut)" : "", row.mbba_deg, row.method.c_str(),
                    row.mpjpe, row.a_mpjpe, row.error_2d, row.outside_px);
      table += line;
    }
    if (angle == widest) last = rows;
  }
  std::printf("%s", table.c_str());
  if (!table_path.empty()) std::ofstream(table_path) << table;
  if (!picture_path.empty()) {
    // The five crops at the widest angle, with the network's 2D joints.
    const int tile = 256, gap = 4, band = 30;
    cv::Mat canvas(tile + band, 5 * (tile + gap) - gap, CV_8UC3, cv::Scalar(30, 30, 30));
    for (int i = 0; i < 5; ++i) {
      const auto& e = last[std::size_t(i)].estimate;
      cv::Mat crop = fishproj::interop::to_mat(e.crop_rgb.view()).clone();
      for (Eigen::Index j = 0; j < e.prediction.uv_crop.cols(); ++j) {
        cv::circle(crop, cv::Point2d(e.prediction.uv_crop(0, j), e.prediction.uv_crop(1, j)), 3,
                   cv::Scalar(255, 80, 60), cv::FILLED, cv::LINE_AA);
      }
      crop.copyTo(canvas(cv::Rect(i * (tile + gap), band, tile, tile)));
      char label[64];
      std::snprintf(label, sizeof label, "%s  %.0f mm", last[std::size_t(i)].method.c_str(),
                    last[std::size_t(i)].mpjpe);
      cv::putText(canvas, label, cv::Point(i * (tile + gap) + 6, 21), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                  cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    }
    write_png(picture_path, canvas);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The sample fisheye image of fishproj_pose and its consistency experiment"};
  std::string photo_path = sample::kPhotoPath, out_dir = "data/sample", table, picture;
  std::string model_dir = FISHPROJ_MODEL_DIR, network = "full";
  bool run_experiment = false;
  app.add_option("--photo", photo_path, "the photo")->capture_default_str();
  app.add_option("--out", out_dir, "folder of the sample")->capture_default_str();
  app.add_flag("--experiment", run_experiment, "run the consistency experiment instead");
  app.add_option("--table", table, "experiment: Markdown table to write");
  app.add_option("--picture", picture, "experiment: PNG of the crops at the widest angle");
  app.add_option("--model-dir", model_dir, "folder of the BlazePose models")->capture_default_str();
  app.add_option("--network", network, "lite, full or heavy")->capture_default_str();
  fishproj::AntiAlias anti_alias = fishproj::PersonOptions().warp.anti_alias;
  app.add_option("--anti-alias", anti_alias,
                 "experiment: the fisheye crops' anti-aliasing "
                 "(none, supersample, pyramid; the reference is supersampled)")
      ->transform(CLI::CheckedTransformer(fishproj::examples::anti_alias_names(), CLI::ignore_case))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    cv::setNumThreads(1);
    const cv::Mat rgb = read_photo(photo_path);
    if (run_experiment) {
      experiment(rgb, model_dir, network, anti_alias, table, picture);
    } else {
      make_sample(rgb, out_dir);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fishproj_make_sample: %s\n", e.what());
    return 1;
  }
  return 0;
}
