// fishproj_crops: the crop of one person box in each of the five projections, side by side in
// one PNG (with the input image, the box and the model names), to choose a projection by eye.
//
//   fishproj_crops                               # embedded scene through the mv_2p4mp_195 lens
//   fishproj_crops --image IMG --camera CALIB --box X,Y,W,H [--out crops.png]
//
// Without --image, a synthetic fisheye image is rendered by the library from an analytic room
// with a person 1 m from the lens near the image edge, and the person's box is found from the
// scene. --camera reads a Kalibr YAML, basalt JSON or OpenCV fisheye YAML file (first camera);
// --lens picks an embedded lens instead.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <fishproj/fishproj.hpp>
#include <fishproj/interop/opencv.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "lenses.hpp"
#include "scene.hpp"

#if __has_include(<yaml-cpp/yaml.h>) && __has_include(<nlohmann/json.hpp>)
#include <fishproj/io/formats.hpp>
#define FISHPROJ_CROPS_HAVE_IO 1
#else
#define FISHPROJ_CROPS_HAVE_IO 0
#endif

namespace {

fishproj::Box parse_box(const std::string& text) {
  std::stringstream ss(text);
  fishproj::Box b;
  char c1 = 0, c2 = 0, c3 = 0;
  if (!(ss >> b.x >> c1 >> b.y >> c2 >> b.width >> c3 >> b.height) || c1 != ',' || c2 != ',' ||
      c3 != ',') {
    throw std::invalid_argument("--box takes X,Y,W,H in input pixels, got '" + text + "'");
  }
  return b;
}

void label(cv::Mat& canvas, const std::string& text, cv::Point at, double scale = 0.7) {
  cv::putText(canvas, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(255, 255, 255), 2,
              cv::LINE_AA);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Crops of one box in the five projections (PH, EF, DS, CC, EC), side by side"};
  std::string image_path, camera_path, box_text, out_path = "crops.png", lens_name = "mv_2p4mp_195";
  std::string aa = "supersample";
  int size = 256;
  double margin = 0.0;
  app.add_option("--image", image_path, "input image (default: the embedded synthetic scene)");
  app.add_option("--camera", camera_path, "calibration file of the input camera");
  app.add_option("--lens", lens_name, "embedded lens, when no --camera")->capture_default_str();
  app.add_option("--box", box_text, "person box X,Y,W,H (default: the scene's person)");
  app.add_option("--out", out_path, "output PNG")->capture_default_str();
  app.add_option("--size", size, "crop side in pixels")
      ->check(CLI::Range(16, 4096))
      ->capture_default_str();
  app.add_option("--margin", margin, "extra room around the box (0: the paper's tight rule)")
      ->capture_default_str();
  app.add_option("--aa", aa, "anti-aliasing: none, supersample, pyramid")->capture_default_str();
  FISHPROJ_CLI_PARSE(app, argc, argv);

  try {
    // The input camera.
    const auto& lens = fishproj::examples::lens(lens_name);
    fishproj::AnyCamera<double> camera = lens.camera();
    Eigen::Vector2i image_size(lens.width, lens.height);
    if (!camera_path.empty()) {
#if FISHPROJ_CROPS_HAVE_IO
      const auto calibrations = fishproj::io::read_calibration(camera_path);
      if (calibrations.empty()) throw std::invalid_argument(camera_path + ": no camera");
      camera = calibrations.front().camera;
      image_size = {calibrations.front().width, calibrations.front().height};
#else
      throw std::invalid_argument("--camera needs fishproj's io layer (yaml-cpp, nlohmann-json)");
#endif
    }
    // The input image (RGB) and the box.
    cv::Mat rgb;
    fishproj::Box box;
    if (image_path.empty()) {
      const fishproj::examples::Room room;
      const auto rendered = fishproj::examples::render<std::uint8_t>(
          room, camera, Eigen::Matrix3d::Identity(), image_size.x(), image_size.y(), 3, 2);
      rgb = fishproj::interop::to_mat(rendered.view()).clone();
      box = room.person_box(camera);
    } else {
      const cv::Mat bgr = cv::imread(image_path, cv::IMREAD_COLOR);
      if (bgr.empty()) throw std::invalid_argument("cannot read image '" + image_path + "'");
      cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
      if (bgr.cols != image_size.x() || bgr.rows != image_size.y()) {
        throw std::invalid_argument("the image is " + std::to_string(bgr.cols) + "x" +
                                    std::to_string(bgr.rows) + ", the camera " +
                                    std::to_string(image_size.x()) + "x" +
                                    std::to_string(image_size.y()));
      }
      if (box_text.empty()) throw std::invalid_argument("--box is needed with --image");
    }
    if (!box_text.empty()) box = parse_box(box_text);

    fishproj::WarpOptions options;
    options.anti_alias = aa == "none"      ? fishproj::AntiAlias::kNone
                         : aa == "pyramid" ? fishproj::AntiAlias::kPyramid
                                           : fishproj::AntiAlias::kSupersample;
    fishproj::CropOptions crop_options;
    crop_options.width = crop_options.height = size;
    crop_options.margin = margin;
    const auto src = fishproj::interop::view<const std::uint8_t>(rgb);

    // Panel: the input image scaled to the crops' height, with the box; then the five crops.
    const int band = 34;
    const double scale = double(size) / rgb.rows;
    cv::Mat thumb;
    cv::resize(rgb, thumb, cv::Size(int(rgb.cols * scale + 0.5), size), 0, 0, cv::INTER_AREA);
    cv::rectangle(thumb,
                  cv::Rect(int(box.x * scale), int(box.y * scale), int(box.width * scale),
                           int(box.height * scale)),
                  cv::Scalar(40, 255, 40), 2);
    cv::Mat canvas(size + band, thumb.cols + 5 * (size + 4), CV_8UC3, cv::Scalar(30, 30, 30));
    thumb.copyTo(canvas(cv::Rect(0, band, thumb.cols, size)));
    label(canvas, "input " + std::string(camera.name()), {6, 24});
    int x = thumb.cols + 4;
    for (fishproj::Projection p : fishproj::kProjections) {
      const auto crop = fishproj::make_crop_camera(camera, image_size, box, p, crop_options);
      const auto out = fishproj::warp_crop(src, crop, camera, options);
      fishproj::interop::to_mat(out.view()).copyTo(canvas(cv::Rect(x, band, size, size)));
      label(canvas, std::string(fishproj::short_name(p)), {x + 6, 24});
      x += size + 4;
    }
    cv::Mat bgr_out;
    cv::cvtColor(canvas, bgr_out, cv::COLOR_RGB2BGR);
    if (!cv::imwrite(out_path, bgr_out, {cv::IMWRITE_PNG_COMPRESSION, 9})) {
      throw std::runtime_error("cannot write '" + out_path + "'");
    }
    std::printf("box %.1f %.1f %.1f %.1f -> %s (%dx%d)\n", box.x, box.y, box.width, box.height,
                out_path.c_str(), canvas.cols, canvas.rows);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fishproj_crops: %s\n", e.what());
    return 1;
  }
  return 0;
}
