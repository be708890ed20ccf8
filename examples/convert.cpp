// fishproj_convert: converts a calibration file (Kalibr camchain YAML, basalt JSON or an OpenCV
// fisheye FileStorage YAML, recognised by content) to another camera model and writes it as
// basalt JSON (.json) or Kalibr YAML (.yaml), printing the fit error over the field of view.
//   fishproj_convert --from FILE --to-model ds|...|best --out FILE [--max-angle DEG]
//                    [--camera N] [--width W --height H] [--samples N] [--fix-principal-point]
//                    [--allow-unsupported] [--report FILE.json]
// A fit worse than 0.2 px RMS, or a polynomial source (KB4, radtan) followed beyond any real
// lens's shape, is reported as a warning on the terminal and in the report.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <fishproj/calib/convert.hpp>
#include <fishproj/io/formats.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cli.hpp"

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

void print_best(const fishproj::BestConversion& best) {
  std::printf("  every model with a closed-form unprojection:\n");
  std::printf("    model        rays   RMS (px)   max (px)\n");
  for (std::size_t i = 0; i < best.fits.size(); ++i) {
    const fishproj::ModelFit& f = best.fits[i];
    if (f.result) {
      std::printf("    %-11s %5d   %8.4f   %8.4f%s\n", f.model.c_str(), f.result->samples,
                  f.result->rms_px, f.result->max_px, i == best.best ? "   <- best" : "");
    } else {
      std::printf("    %-11s     -          -          -   (%s)\n", f.model.c_str(),
                  f.error.c_str());
    }
  }
}

/// The models of `best` that fit with a lower RMS than `rms_px` over as many rays, best first.
std::string better_models(const fishproj::BestConversion& best, int samples, double rms_px) {
  std::vector<const fishproj::ModelFit*> better;
  for (const auto& f : best.fits) {
    if (f.result && f.result->samples >= samples && f.result->rms_px < rms_px) {
      better.push_back(&f);
    }
  }
  std::sort(better.begin(), better.end(),
            [](const auto* a, const auto* b) { return a->result->rms_px < b->result->rms_px; });
  std::string text;
  for (const auto* f : better) {
    char item[96];
    std::snprintf(item, sizeof item, "%s%s (RMS %.3f px)", text.empty() ? "" : ", ",
                  f->model.c_str(), f->result->rms_px);
    text += item;
  }
  return text;
}

nlohmann::json fit_json(const fishproj::ConversionResult& r) {
  nlohmann::json bands = nlohmann::json::array();
  for (const auto& b : r.bands) {
    if (b.samples == 0) continue;
    bands.push_back({{"angle_min_deg", b.angle_min_deg},
                     {"angle_max_deg", b.angle_max_deg},
                     {"rays", b.samples},
                     {"rms_px", b.rms_px},
                     {"max_px", b.max_px}});
  }
  const Eigen::VectorXd p = r.camera.params();
  return {{"model", std::string(r.camera.name())},
          {"params", std::vector<double>(p.data(), p.data() + p.size())},
          {"fov_deg", r.fov_deg},
          {"rays", r.samples},
          {"rays_not_fitted", r.samples_dropped},
          {"rms_px", r.rms_px},
          {"max_px", r.max_px},
          {"converged", r.converged},
          {"bands", bands},
          {"warnings", r.warnings}};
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
  app.add_option("--to-model", to_model,
                 "target model: ds, eucm, ucm, fov, kb4, radtan, omni, equidistant, pinhole, cc, "
                 "ec, or best (fits every model with a closed-form unprojection and keeps the one "
                 "with the lowest error, printing them all)")
      ->capture_default_str();
  std::string report;
  app.add_option("--report", report, "write the fit (errors by angle, warnings) as JSON here");
  app.add_option("--out", out, "output file: .json (basalt) or .yaml (Kalibr)")->required();
  app.add_option("--camera", camera_index, "convert only this camera (0, 1, ...); default all");
  app.add_option("--max-angle", options.max_angle_deg,
                 "fit rays up to this angle off the axis (deg): half the lens's field of view. "
                 "A polynomial model (kb4, radtan) is only valid where it was calibrated; "
                 "beyond the lens its radius follows the polynomial, not the lens")
      ->capture_default_str();
  app.add_option("--samples", options.samples, "grid samples along the longer image side")
      ->capture_default_str();
  app.add_option("--width", width, "image width, for OpenCV files without image_width");
  app.add_option("--height", height, "image height, for OpenCV files without image_height");
  app.add_flag("--fix-principal-point", options.fix_principal_point,
               "keep cx, cy at the source's principal point");
  app.add_flag("--allow-unsupported", allow_unsupported,
               "write values Kalibr cannot take (alpha = 1) with a warning instead of failing");
  FISHPROJ_CLI_PARSE(app, argc, argv);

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
    nlohmann::json report_json = {{"source", from}, {"cameras", nlohmann::json::array()}};
    int warned = 0;
    for (fio::CameraCalibration& c : cameras) {
      std::printf("%s (%d x %d):\n", c.label.c_str(), c.width, c.height);
      print_params("  from ", c.camera);
      std::optional<fishproj::BestConversion> best;
      fishproj::ConversionResult r;
      if (to_model == "best") {
        best = fishproj::convert_best(c.camera, c.width, c.height, options);
        print_best(*best);
        r = *best->fits[best->best].result;
      } else {
        r = fishproj::convert_camera(c.camera, c.width, c.height, to_model, options);
      }
      print_params("  to   ", r.camera);
      print_fit(r);
      std::vector<std::string> warnings = r.warnings;
      if (r.rms_px > fishproj::kConversionWarnRmsPx) {
        if (!best) best = fishproj::convert_best(c.camera, c.width, c.height, options);
        const std::string better = better_models(*best, r.samples, r.rms_px);
        warnings.push_back(better.empty() ? "no model with a closed-form unprojection fits better"
                                          : "models that fit better over these rays: " + better);
      }
      for (const std::string& w : warnings) {
        std::fprintf(stderr, "warning: %s: %s\n", c.label.c_str(), w.c_str());
      }
      warned += !warnings.empty();
      nlohmann::json entry = {{"label", c.label}, {"fit", fit_json(r)}};
      entry["fit"]["warnings"] = warnings;
      if (best) {
        nlohmann::json all = nlohmann::json::array();
        for (const auto& f : best->fits) {
          all.push_back(f.result ? fit_json(*f.result)
                                 : nlohmann::json{{"model", f.model}, {"error", f.error}});
        }
        entry["models"] = all;
      }
      report_json["cameras"].push_back(entry);
      c.camera = r.camera;
    }
    if (!report.empty()) {
      std::ofstream f(report);
      if (!(f << report_json.dump(2) << "\n")) {
        std::fprintf(stderr, "fishproj_convert: cannot write %s\n", report.c_str());
        return 1;
      }
      std::printf("wrote %s\n", report.c_str());
    }
    if (warned > 0 && options.max_angle_deg >= 180) {
      std::fprintf(stderr,
                   "hint: --max-angle set to half the lens's field of view fits only the rays "
                   "the lens sees\n");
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
