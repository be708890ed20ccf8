// fishproj_pose: absolute 3D human poses from person boxes in a fisheye image, with a real crop
// network (BlazePose through OpenCV DNN, or a MeTRAbs-style ONNX model of the user's).
//
//   fishproj_pose --image FILE --camera FILE --boxes FILE --out poses.json
//                 [--projection ph|ef|ds|cc|ec|hybrid] [--threshold DEG]
//                 [--network lite|full|heavy] [--model FILE --joint-names FILE]
//                 [--overlay overlay.png] [--crops DIR] [--verbose]
//
// Per box: the projection (the hybrid rule on the box's MBBA by default), the crop camera, the
// warp, the network, the 2D joints unprojected through the crop camera, the absolute-pose solve,
// the pose rotated into the input camera's frame. See fishproj/pose/pipeline.hpp and
// examples/common/crop_network.hpp for the conventions.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fishproj/fishproj.hpp>
#include <fishproj/interop/opencv.hpp>
#include <fishproj/io/formats.hpp>
#include <fishproj/pose/pipeline.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <variant>
#include <vector>

#include "cli.hpp"
#include "crop_network.hpp"
#include "pose_output.hpp"

#ifndef FISHPROJ_MODEL_DIR
#define FISHPROJ_MODEL_DIR "models"
#endif

int main(int argc, char** argv) {
  CLI::App app{"Absolute 3D human poses from person boxes in a fisheye image"};
  // An option given twice takes its last value (a wrapper script's defaults, then the user's).
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  std::string image_path, camera_path, boxes_path, out_path, projection_name = "hybrid";
  std::string network_name = "full", model_path, joint_names_path, overlay_path, crops_dir;
  std::string model_dir = FISHPROJ_MODEL_DIR;
  double threshold_deg = 110.0, model_margin = 0.1;
  int camera_index = 0, model_size = 256;
  bool verbose = false;
  app.add_option("--image", image_path, "input fisheye image")->required();
  app.add_option("--camera", camera_path, "calibration file (basalt JSON, Kalibr or OpenCV YAML)")
      ->required();
  app.add_option("--camera-index", camera_index, "camera of a multi-camera file")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--boxes", boxes_path, "JSON list of [x, y, w, h] person boxes")->required();
  app.add_option("--out", out_path, "poses JSON to write")->required();
  app.add_option("--projection", projection_name, "ph, ef, ds, cc, ec or hybrid")
      ->capture_default_str();
  app.add_option("--threshold", threshold_deg, "hybrid threshold (MBBA, degrees)")
      ->check(fishproj::examples::finite_positive())
      ->capture_default_str();
  app.add_option("--network", network_name, "BlazePose variant: lite, full, heavy")
      ->capture_default_str();
  app.add_option("--model-dir", model_dir, "folder of the BlazePose ONNX models")
      ->capture_default_str();
  auto* model_opt = app.add_option("--model", model_path, "a MeTRAbs-style ONNX model instead");
  app.add_option("--joint-names", joint_names_path, "--model's joint names, one a line")
      ->needs(model_opt);
  app.add_option("--model-size", model_size, "--model's square input size")
      ->needs(model_opt)
      ->capture_default_str();
  app.add_option("--model-margin", model_margin, "--model's crop margin around the box")
      ->needs(model_opt)
      ->check(fishproj::examples::finite_non_negative())
      ->capture_default_str();
  app.add_option("--overlay", overlay_path, "overlay PNG to write");
  app.add_option("--crops", crops_dir, "folder to write each person's crop to");
  fishproj::AntiAlias anti_alias = fishproj::PersonOptions().warp.anti_alias;
  app.add_option("--anti-alias", anti_alias, "the crops' anti-aliasing: none, supersample, pyramid")
      ->transform(CLI::CheckedTransformer(fishproj::examples::anti_alias_names(), CLI::ignore_case))
      ->capture_default_str();
  app.add_flag("--verbose", verbose, "print the time of each stage per person");
  CLI11_PARSE(app, argc, argv);

  try {
    cv::setNumThreads(1);
    // Camera.
    const auto calibrations = fishproj::io::read_calibration(camera_path);
    if (camera_index >= int(calibrations.size())) {
      throw std::invalid_argument(camera_path + " has " + std::to_string(calibrations.size()) +
                                  " camera(s); no --camera-index " + std::to_string(camera_index));
    }
    const fishproj::io::CameraCalibration& calib = calibrations[std::size_t(camera_index)];
    const fishproj::AnyCamera<double>& camera = calib.camera;
    // Image.
    const cv::Mat bgr = cv::imread(image_path, cv::IMREAD_COLOR);
    if (bgr.empty()) throw std::invalid_argument("cannot read image '" + image_path + "'");
    if (bgr.cols != calib.width || bgr.rows != calib.height) {
      throw std::invalid_argument("the image is " + std::to_string(bgr.cols) + "x" +
                                  std::to_string(bgr.rows) + ", the camera " +
                                  std::to_string(calib.width) + "x" + std::to_string(calib.height));
    }
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    // Boxes and options.
    const std::vector<fishproj::Box> boxes = fishproj::examples::read_boxes(boxes_path);
    fishproj::PersonOptions options;
    options.rule = fishproj::HybridRule::degrees(threshold_deg);
    options.warp.anti_alias = anti_alias;
    std::string upper = projection_name;
    std::transform(upper.begin(), upper.end(), upper.begin(),
                   [](unsigned char c) { return char(std::toupper(c)); });
    if (upper != "HYBRID") options.projection = fishproj::parse_projection(upper);
    // Network.
    using Network =
        std::variant<fishproj::examples::BlazePoseNetwork, fishproj::examples::OnnxPoseNetwork>;
    Network network = model_path.empty()
                          ? Network(fishproj::examples::BlazePoseNetwork(model_dir, network_name))
                          : Network(fishproj::examples::OnnxPoseNetwork(
                                model_path, joint_names_path, model_size, model_margin));
    if (!model_path.empty() && joint_names_path.empty()) {
      throw std::invalid_argument("--model needs --joint-names");
    }
    const auto view = fishproj::interop::view<const std::uint8_t>(rgb);
    std::vector<fishproj::PersonEstimate> people;
    std::string network_label;
    std::vector<std::string> names;
    std::visit(
        [&](auto& net) {
          network_label = net.name();
          names = net.joint_names();
          for (std::size_t i = 0; i < boxes.size(); ++i) {
            try {
              people.push_back(fishproj::estimate_person(net, camera, view, boxes[i], options));
            } catch (const std::invalid_argument& e) {
              throw std::invalid_argument("box " + std::to_string(i) + " " +
                                          fishproj::examples::box_text(boxes[i]) + ": " + e.what());
            }
            const auto& p = people.back();
            if (verbose) {
              std::printf(
                  "person %zu: %s, MBBA %.1f deg, crop camera %.3f ms, warp %.3f ms, network "
                  "%.3f ms, solve %.3f ms\n",
                  i, std::string(fishproj::short_name(p.projection)).c_str(),
                  p.mbba_rad * 180 / double(EIGEN_PI), p.times.crop_camera_ms, p.times.warp_ms,
                  p.times.network_ms, p.times.solve_ms);
            }
          }
        },
        network);

    const nlohmann::json doc =
        fishproj::examples::poses_json(image_path, calib, network_label, names, people);
    std::ofstream out(out_path);
    out << doc.dump(1) << "\n";
    if (!out) throw std::runtime_error("cannot write '" + out_path + "'");
    if (!crops_dir.empty()) {
      std::filesystem::create_directories(crops_dir);
      for (std::size_t i = 0; i < people.size(); ++i) {
        const std::string path = crops_dir + "/person_" + std::to_string(i) + ".png";
        cv::Mat crop_bgr;
        cv::cvtColor(fishproj::interop::to_mat(people[i].crop_rgb.view()), crop_bgr,
                     cv::COLOR_RGB2BGR);
        if (!cv::imwrite(path, crop_bgr)) throw std::runtime_error("cannot write '" + path + "'");
      }
    }
    if (!overlay_path.empty()) {
      const cv::Mat overlay = fishproj::examples::draw_overlay(rgb, camera, people);
      cv::Mat overlay_bgr;
      cv::cvtColor(overlay, overlay_bgr, cv::COLOR_RGB2BGR);
      if (!cv::imwrite(overlay_path, overlay_bgr)) {
        throw std::runtime_error("cannot write '" + overlay_path + "'");
      }
    }
    for (std::size_t i = 0; i < people.size(); ++i) {
      const auto& p = people[i];
      std::printf("person %zu: %s crop, MBBA %.1f deg, presence %.2f, root at %.2f m\n", i,
                  std::string(fishproj::short_name(p.projection)).c_str(),
                  p.mbba_rad * 180 / double(EIGEN_PI), p.prediction.presence,
                  p.root_mm().norm() / 1000);
    }
    std::printf("%zu people -> %s%s%s\n", people.size(), out_path.c_str(),
                overlay_path.empty() ? "" : ", ", overlay_path.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fishproj_pose: %s\n", e.what());
    return 1;
  }
  return 0;
}
