// fishproj_convert: converts a calibration file (Kalibr camchain YAML, basalt JSON or an OpenCV
// fisheye FileStorage YAML, recognised by content) to another camera model and writes it as
// basalt JSON (.json) or Kalibr YAML (.yaml), printing the fit error over the field of view.
//   fishproj_convert --from FILE --to-model ds --out FILE [--max-angle DEG] [--camera N]
//                    [--width W --height H] [--samples N] [--fix-principal-point]
//                    [--allow-unsupported]
#include <CLI/CLI.hpp>
#include <cstdio>
#include <fishproj/calib/convert.hpp>
#include <fishproj/io/formats.hpp>
#include <optional>
#include <string>
#include <vector>

namespace fio = fishproj::io;

namespace {

void print_params(const char* indent, const fishproj::AnyCamera<double>& camera) {
  const std::vector<std::string> names = fio::param_names(camera.name());
  const Eigen::VectorXd p = camera.params();
  std::printf("%s%-11s", indent, std::string(camera.name()).c_str());
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    std::printf(" %s %.10g", names[std::size_t(i)].c_str(), p[i]);
  }
  std::printf("\n");
}

void print_fit(const fishproj::ConversionResult& r) {
  std::printf("  fit over %.1f deg (%d rays; %d pixels not fitted): RMS %.4f px, max %.4f px%s\n",
              r.fov_deg, r.samples, r.samples_dropped, r.rms_px, r.max_px,
              r.converged ? "" : "  [solver did not report convergence]");
  std::printf("    off axis (deg)   rays   RMS (px)   max (px)\n");
  for (const auto& b : r.bands) {
    if (b.samples == 0) continue;
    std::printf("    %5.0f - %-5.0f  %6d   %8.4f   %8.4f\n", b.angle_min_deg, b.angle_max_deg,
                b.samples, b.rms_px, b.max_px);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Convert a camera calibration to another model (fit over the source's image) and write "
      "it as basalt JSON (.json) or Kalibr YAML (.yaml)"};
  std::string from, out, to_model = "ds";
  int camera_index = -1, width = 0, height = 0;
  fishproj::ConversionOptions options;
  bool allow_unsupported = false;
  app.add_option("--from", from, "Kalibr camchain .yaml, basalt .json or OpenCV fisheye .yaml")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--to-model", to_model, "target model: ds, kb4, equidistant, pinhole, cc, ec")
      ->capture_default_str();
  app.add_option("--out", out, "output file: .json (basalt) or .yaml (Kalibr)")->required();
  app.add_option("--camera", camera_index, "convert only this camera (0, 1, ...); default all");
  app.add_option("--max-angle", options.max_angle_deg,
                 "fit rays up to this angle off the axis (deg): half the lens's field of view")
      ->capture_default_str();
  app.add_option("--samples", options.samples, "grid samples along the longer image side")
      ->capture_default_str();
  app.add_option("--width", width, "image width, for OpenCV files without image_width");
  app.add_option("--height", height, "image height, for OpenCV files without image_height");
  app.add_flag("--fix-principal-point", options.fix_principal_point,
               "keep cx, cy at the source's principal point");
  app.add_flag("--allow-unsupported", allow_unsupported,
               "write values Kalibr cannot take (alpha = 1) with a warning instead of failing");
  CLI11_PARSE(app, argc, argv);

  try {
    std::optional<fio::ImageSize> size;
    if (width > 0 || height > 0) size = fio::ImageSize{width, height};
    fio::Format format{};
    std::vector<fio::CameraCalibration> cameras = fio::read_calibration(from, size, &format);
    std::printf("%s: %s, %zu camera(s)\n", from.c_str(),
                std::string(fio::format_name(format)).c_str(), cameras.size());
    if (camera_index >= int(cameras.size())) {
      std::fprintf(stderr, "fishproj_convert: --camera %d, but %s has %zu camera(s)\n",
                   camera_index, from.c_str(), cameras.size());
      return 1;
    }
    if (camera_index >= 0) cameras = {cameras[std::size_t(camera_index)]};

    fio::output_format(out);  // fail on a bad extension before the work
    for (fio::CameraCalibration& c : cameras) {
      std::printf("%s (%d x %d):\n", c.label.c_str(), c.width, c.height);
      print_params("  from ", c.camera);
      const fishproj::ConversionResult r =
          fishproj::convert_camera(c.camera, c.width, c.height, to_model, options);
      print_params("  to   ", r.camera);
      print_fit(r);
      c.camera = r.camera;
    }
    for (const std::string& w : fio::write_calibration(out, cameras, {allow_unsupported})) {
      std::fprintf(stderr, "warning: %s\n", w.c_str());
    }
    std::printf("wrote %s (%s)\n", out.c_str(),
                std::string(fio::format_name(fio::output_format(out))).c_str());
  } catch (const fio::FileError& e) {
    const bool kalibr_limit = e.problem().find("cannot be used by Kalibr") != std::string::npos;
    std::fprintf(stderr, "fishproj_convert: %s%s\n", e.what(),
                 kalibr_limit ? " (--allow-unsupported writes it anyway, or write .json)" : "");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fishproj_convert: %s\n", e.what());
    return 1;
  }
  return 0;
}
