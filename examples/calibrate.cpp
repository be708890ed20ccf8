// fishproj_calibrate: calibrates a camera from images of a planar target: a chessboard, Kalibr's
// AprilGrid or a ChArUco board (--target FILE, Kalibr's target YAML; --rows/--cols/--square
// for a chessboard). Finds the corners with OpenCV (chessboards: cv::findChessboardCornersSB
// with CALIB_CB_ACCURACY refined by cv::cornerSubPix in a window sized per corner; AprilGrid and
// ChArUco: OpenCV's aruco module, every identified corner, however much of the target is in
// view; the defaults are the most accurate options fishproj_corners measured), checks them
// (corners that cornerSubPix moves far, or that do not fit their grid, reject the detection and
// the next detector is tried; on an AprilGrid or a ChArUco board a second pass looks for tags
// in perspective views of the first fit towards the rim), says for every image without a usable
// target why, checks that every output file can hold the model, fits it with fishproj::calibrate,
// prints per-view and total RMS, the views far above the others (--reject-outliers drops them and
// fits again), the corners per angle off the axis (a warning when the outer 30 % of the lens's
// field holds none), writes basalt JSON, Kalibr YAML and OpenCV YAML, and draws a report picture:
// corner coverage over the image, the angle histogram and magnified residual vectors.
//   fishproj_calibrate --images DIR [--target FILE | --rows R --cols C --square METRES]
//                      --model ds [--out calib.json] [--kalibr calib.yaml] [--opencv cv.yaml]
//                      [--report report.png] [--fix cx,cy] [--loss huber|cauchy|none]
//                      [--loss-scale PX] [--corners DETECTOR] [--subpix HALF_WINDOW]
//                      [--reject-outliers]
//   fishproj_calibrate [--demo-lens NAME] [--demo-views N] ...   (no --images: a demo that
//                      renders target images through an embedded lens into a temporary folder)
// R x C are the inner corners (OpenCV's pattern size is (C, R)).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fishproj/calib/calibrate.hpp>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <string>
#include <vector>
#if __has_include(<yaml-cpp/yaml.h>) && __has_include(<nlohmann/json.hpp>)
#include <fishproj/io/basalt.hpp>
#include <fishproj/io/kalibr.hpp>
#include <fishproj/io/opencv.hpp>
#include <fishproj/io/target.hpp>
#define FISHPROJ_CALIBRATE_HAS_IO 1
#endif

#include "cli.hpp"
#include "lenses.hpp"
#include "render_board.hpp"
#include "targets.hpp"

namespace fs = std::filesystem;
namespace fe = fishproj::examples;

namespace {

/// A one-line progress display on stderr, only when stderr is a terminal.
class ProgressLine {
 public:
  ProgressLine() : tty_(isatty(STDERR_FILENO) != 0) {}
  void bar(const char* what, int done, int total, const std::string& item) {
    if (!tty_) return;
    const int width = 30, filled = total > 0 ? width * done / total : width;
    std::fprintf(stderr, "\r\033[K%s [%s%s] %d/%d %s", what, std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), done, total, item.c_str());
    std::fflush(stderr);
  }
  void text(const std::string& line) {
    if (!tty_) return;
    std::fprintf(stderr, "\r\033[K%s", line.c_str());
    std::fflush(stderr);
  }
  void done() {
    if (tty_) std::fprintf(stderr, "\r\033[K");
  }

 private:
  bool tty_;
};

struct Settings {
  std::string images, model = "ds", out, kalibr, opencv, report, fix, loss = "huber", target;
  std::string corners;  // empty: the target type's default
  int rows = 6, cols = 9;
  int subpix = fe::TargetDetectionOptions::kDefaultWindow;
  int demo_views = 12;
  double square = 0.04, loss_scale = 1.0;
  std::string demo_lens;  // empty: tumvi_512_cam0 for a chessboard, tumvi_1024_cam0 otherwise
  bool keep_demo = false, reject_outliers = false, no_rim_views = false;
};

/// The target: Kalibr's target YAML of --target, or the chessboard of --rows/--cols/--square.
fishproj::CalibrationTarget choose_target(const Settings& s, const CLI::App& app) {
  if (s.target.empty()) return fishproj::CalibrationTarget::checkerboard(s.rows, s.cols, s.square);
  if (app.count("--rows") + app.count("--cols") + app.count("--square") > 0)
    throw std::runtime_error(
        "give either --target FILE or the chessboard's --rows, --cols and --square, not both");
#ifdef FISHPROJ_CALIBRATE_HAS_IO
  return fishproj::io::read_target(s.target);
#else
  throw std::runtime_error("--target: built without yaml-cpp, target files cannot be read");
#endif
}

/// The detection options of the settings for the target. \throws std::runtime_error for a
/// detector the target type does not have, or a dictionary OpenCV does not have.
fe::TargetDetectionOptions detection_options(const Settings& s,
                                             const fishproj::CalibrationTarget& target) {
  fe::TargetDetectionOptions o;
  o.detector = s.corners;
  o.subpix_half_window = s.subpix;
  const auto known = fe::target_detectors(target.type);
  if (!s.corners.empty() && std::find(known.begin(), known.end(), s.corners) == known.end()) {
    std::string list;
    for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
    throw std::runtime_error("--corners " + s.corners + " is not a detector for a " +
                             target.type_name() + " (" + list + ")");
  }
  if (target.type != fishproj::TargetType::kCheckerboard) {
    try {
      (void)fe::target_dictionary(target);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error((s.target.empty() ? std::string("target") : s.target) + ": " +
                               e.what());
    }
  }
  return o;
}

/// A demo lens: one of lenses.hpp's DS lenses or KB4 lenses, by name.
bool is_kb4_lens(const std::string& name) {
  for (const auto& l : fe::kKb4Lenses)
    if (name == l.name) return true;
  return false;
}

/// Renders the demo's target images into `dir` (as the rendered-image tests do): chessboards
/// seen whole, AprilGrids and ChArUco boards half of them in part, near or past the rim.
template <class Camera>
void render_demo(const Settings& s, const fishproj::CalibrationTarget& target, const Camera& camera,
                 int width, int height, double fov_deg, const char* name, const fs::path& dir) {
  fe::PoseSampling sampling;
  sampling.num_views = s.demo_views;
  sampling.max_angle_deg = fov_deg / 2;
  sampling.oblique_share = 0.3;
  sampling.margin_px = 3;
  sampling.seed = 11;
  if (target.identifies_corners()) {
    sampling.min_size_deg = 50;
    sampling.max_size_deg = 90;
    sampling.partial_share = 0.5;
  } else {
    sampling.outline_squares = 2.2;
    sampling.min_size_deg = 70;
    sampling.max_size_deg = 110;
  }
  const auto poses = fe::random_target_poses(camera, width, height, target, sampling);
  ProgressLine progress;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    fe::RenderOptions o;
    o.max_angle_deg = fov_deg / 2;
    o.seed = std::uint32_t(100 + i);
    char file[64];
    std::snprintf(file, sizeof file, "%s_%02zu.png",
                  target.identifies_corners() ? target.type_name() : "board", i);
    progress.bar("rendering", int(i), int(poses.size()), file);
    cv::imwrite((dir / file).string(),
                fe::render_target(camera, width, height, target, poses[i], o));
  }
  progress.done();
  std::printf("demo: rendered %zu %dx%d images of the %s through the %s lens into %s\n",
              poses.size(), width, height, target.type_name(), name, dir.string().c_str());
}

void render_demo(const Settings& s, const fishproj::CalibrationTarget& target,
                 const fs::path& dir) {
  if (is_kb4_lens(s.demo_lens)) {
    const auto& lens = fe::kb4_lens(s.demo_lens);
    render_demo(s, target, lens.camera(), lens.width, lens.height, lens.approx_fov_deg, lens.name,
                dir);
  } else {
    const auto& lens = fe::lens(s.demo_lens);
    render_demo(s, target, lens.camera(), lens.width, lens.height, lens.approx_fov_deg, lens.name,
                dir);
  }
}

std::vector<fs::path> list_images(const std::string& dir) {
  if (!fs::is_directory(dir)) throw std::runtime_error("--images: '" + dir + "' is not a folder");
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    if (entry.is_regular_file() &&
        (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" ||
         ext == ".tiff" || ext == ".pgm"))
      files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw std::runtime_error("--images: no images in '" + dir + "'");
  return files;
}

struct Detections {
  int width = 0, height = 0;
  std::vector<fishproj::CalibrationView> views;
  std::vector<fishproj::TargetObservation> observations;
  std::vector<std::string> names;  // per view
  cv::Mat first;                   // the first image with corners, for the report
  cv::Mat lit;                     // per pixel, the brightest any image was there
};

/// The first problem of one view for calibrate() (too few points, collinear, ...), or "".
std::string view_problem(const fishproj::CalibrationView& view, int width, int height) {
  std::string problem = fishproj::detail::calib::find_view_problem(
      std::vector<fishproj::CalibrationView>{view}, width, height, 1);
  const std::string prefix = fishproj::detail::calib::view_name(0) + ": ";
  if (problem.rfind(prefix, 0) == 0) problem = problem.substr(prefix.size());
  return problem;
}

/// The corners of the target in every image. With `model` (a first calibration) and a target
/// whose corners are identified one by one, they are also searched in perspective views
/// towards the rim (detect_target_with_views, `field_deg` off the axis); `quiet` leaves out
/// the report but for a summary.
Detections detect(const std::vector<fs::path>& files, const Settings& s,
                  const fishproj::CalibrationTarget& target,
                  const fe::TargetDetectionOptions& options,
                  const fishproj::CalibrationResult* model = nullptr, double field_deg = 0) {
  Detections d;
  ProgressLine progress;
  std::vector<std::string> skipped, others;
  int partial = 0;
  std::size_t corners = 0;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const std::string name = files[i].filename().string();
    progress.bar("finding corners", int(i), int(files.size()), name);
    const cv::Mat image = cv::imread(files[i].string(), cv::IMREAD_GRAYSCALE);
    if (image.empty()) throw std::runtime_error(files[i].string() + ": cannot read the image");
    if (d.width == 0) {
      d.width = image.cols;
      d.height = image.rows;
      d.lit = image.clone();
    } else if (image.cols != d.width || image.rows != d.height) {
      throw std::runtime_error(files[i].string() + ": " + std::to_string(image.cols) + "x" +
                               std::to_string(image.rows) + ", the others are " +
                               std::to_string(d.width) + "x" + std::to_string(d.height));
    } else {
      cv::max(d.lit, image, d.lit);
    }
    fe::TargetDetection found =
        model ? fe::detect_target_with_views(image, target, model->camera, field_deg, options)
              : fe::detect_target(image, target, options);
    for (const auto& r : found.rejected)
      if (!found.observation.ids.empty()) others.push_back(name + ": rejected " + r);
    for (const auto& n : found.notes) others.push_back(name + ": " + n);
    if (found.observation.ids.empty()) {
      skipped.push_back(name + ": " + found.failure);
      continue;
    }
    fishproj::CalibrationView view = fishproj::make_view(target, found.observation);
    if (const std::string problem = view_problem(view, d.width, d.height); !problem.empty()) {
      skipped.push_back(name + ": " + problem);
      continue;
    }
    const std::string chosen =
        options.detector.empty() ? fe::target_detectors(target.type).front() : options.detector;
    if (found.detector != chosen) others.push_back(name + ": found by " + found.detector);
    if (d.first.empty()) d.first = image;
    partial += int(found.observation.ids.size()) < target.num_points();
    corners += found.observation.ids.size();
    d.views.push_back(std::move(view));
    d.observations.push_back(std::move(found.observation));
    d.names.push_back(name);
  }
  progress.done();
  if (model) {
    std::printf(
        "rim views (perspective views %.0f deg off the axis, through the first fit; the lens "
        "sees %.0f deg): %zu corners in %zu images\n",
        field_deg - fe::RimViewOptions{}.inset_deg, field_deg, corners, d.views.size());
    if (d.views.empty()) throw std::runtime_error("no views left after the rim views");
    return d;
  }
  std::printf("target: %s\n", target.describe().c_str());
  std::printf("corners: found in %zu of %zu images (%dx%d), %zu corners", d.views.size(),
              files.size(), d.width, d.height, corners);
  if (target.identifies_corners()) std::printf(", %d views of part of the target", partial);
  std::printf("\n");
  const int window = options.subpix_half_window == fe::TargetDetectionOptions::kDefaultWindow
                         ? fe::default_subpix_window(target.type)
                         : options.subpix_half_window;
  std::printf("  detector %s", options.detector.empty()
                                   ? fe::target_detectors(target.type).front().c_str()
                                   : options.detector.c_str());
  if (window > 0) std::printf(", cornerSubPix %dx%d", 2 * window + 1, 2 * window + 1);
  if (window < 0) std::printf(", cornerSubPix with a window per corner");
  if (target.identifies_corners())
    std::printf(
        "; corners that cornerSubPix moves by more than their window are left out, a "
        "detection with a corner off its grid (by more than %g of its pitch) is "
        "rejected and the other detectors are tried\n",
        options.grid_bound);
  else
    std::printf(
        "; a board that cornerSubPix moves more than %d corners of by more than a third "
        "of their window, or with a corner off its grid (by more than %g of its pitch), "
        "is rejected, and where the detector misses the other detectors are tried\n",
        options.max_far_moves, options.grid_bound);
  for (const auto& line : others) std::printf("  %s\n", line.c_str());
  if (!skipped.empty()) std::printf("not used (%zu images):\n", skipped.size());
  for (const auto& line : skipped) std::printf("  %s\n", line.c_str());
  if (d.views.empty())
    throw std::runtime_error("--images " + s.images + ": none of the " +
                             std::to_string(files.size()) + " images holds a usable " +
                             target.type_name() + " (" + target.describe() +
                             "); the reasons are listed above");
  return d;
}

fishproj::CalibrationOptions options_from(const Settings& s) {
  fishproj::CalibrationOptions o;
  for (std::size_t start = 0; start < s.fix.size();) {
    const std::size_t comma = std::min(s.fix.find(',', start), s.fix.size());
    if (comma > start) o.fixed.push_back(s.fix.substr(start, comma - start));
    start = comma + 1;
  }
  o.loss = s.loss == "none"     ? fishproj::RobustLoss::kNone
           : s.loss == "cauchy" ? fishproj::RobustLoss::kCauchy
                                : fishproj::RobustLoss::kHuber;
  o.loss_scale_px = s.loss_scale;
  return o;
}

/// The angle off the optical axis (radians) of a pixel with the fitted camera; NaN where it
/// does not unproject.
double pixel_angle(const fishproj::CalibrationResult& r, const Eigen::Vector2d& uv) {
  Eigen::Vector3d ray;
  if (!r.camera.unproject(uv, ray)) return NAN;
  return std::acos(std::clamp(ray.z(), -1.0, 1.0));
}

/// The largest angle off the optical axis (radians) of any board corner, at the fitted poses.
double widest_angle(const fishproj::CalibrationResult& r, const Detections& d) {
  double widest = 0;
  for (std::size_t v = 0; v < d.views.size(); ++v)
    for (const auto& b : d.views[v].board_points) {
      const Eigen::Vector3d p = (r.T_cam_board[v] * b).normalized();
      widest = std::max(widest, std::acos(std::clamp(p.z(), -1.0, 1.0)));
    }
  return widest;
}

/// The lens's field as these images show it: the largest angle off the axis (radians, with the
/// fitted camera) of a pixel that some image shows brighter than 20 of 255 (the outside of a
/// fisheye's image circle is dark in all of them), every 4th pixel.
double lens_field(const fishproj::CalibrationResult& r, const Detections& d) {
  double field = 0;
  for (int v = 0; v < d.height; v += 4)
    for (int u = 0; u < d.width; u += 4) {
      if (d.lit.at<std::uint8_t>(v, u) <= 20) continue;
      const double a = pixel_angle(r, Eigen::Vector2d(u, v));
      if (std::isfinite(a)) field = std::max(field, a);
    }
  return field;
}

/// Corners per 10 degree band off the axis (the observed corners unprojected with the fitted
/// camera), bands up to the lens's field.
std::vector<int> angle_histogram(const fishproj::CalibrationResult& r, const Detections& d,
                                 double field) {
  std::vector<int> bins(std::size_t(std::max(1.0, std::ceil(field * 180 / M_PI / 10))), 0);
  for (const auto& view : d.views)
    for (const auto& c : view.corners) {
      const double a = pixel_angle(r, c) * 180 / M_PI;
      if (!std::isfinite(a)) continue;
      const std::size_t b = std::min(bins.size() - 1, std::size_t(a / 10));
      ++bins[b];
    }
  return bins;
}

/// The histogram of corners per angle off the axis, and a warning when the outer 30 % of the
/// lens's field (by angle) holds no corner: the model is extrapolated there.
void print_coverage(const fishproj::CalibrationResult& r, const Detections& d) {
  const double field = lens_field(r, d), widest = widest_angle(r, d);
  const std::vector<int> bins = angle_histogram(r, d, field);
  const int most = std::max(1, *std::max_element(bins.begin(), bins.end()));
  std::printf("corners per angle off the axis (the lens's field in these images: %.0f deg):\n",
              field * 180 / M_PI);
  for (std::size_t b = 0; b < bins.size(); ++b)
    std::printf("  %3zu-%3zu deg %6d %s\n", 10 * b, 10 * b + 10, bins[b],
                std::string(std::size_t(40 * bins[b] / most), '#').c_str());
  if (widest < 0.7 * field)
    std::printf(
        "warning: no corner in the outer 30 %% of the lens's field (beyond %.0f deg off the "
        "axis; the corners reach %.0f deg, the lens %.0f deg): the model is extrapolated there. "
        "Add views with the target near the edge of the image%s.\n",
        0.7 * field * 180 / M_PI, widest * 180 / M_PI, field * 180 / M_PI,
        r.model == "radtan" || r.model == "kb4" ? ", or keep to the calibrated part of the image"
                                                : "");
}

/// True when the standard deviation of parameter i exceeds a quarter of the range its value
/// could plausibly take (the focal length itself, the image size, xi about -1 to 1, alpha 0 to
/// 1, a KB4 coefficient about -1 to 1): the views do not determine it.
bool undetermined(const fishproj::CalibrationResult& r, Eigen::Index i, const Detections& d) {
  const std::string& name = r.param_names[std::size_t(i)];
  const double range = name == "fx" || name == "fy" ? std::abs(r.params[i])
                       : name == "cx"               ? double(d.width)
                       : name == "cy"               ? double(d.height)
                       : name == "alpha"            ? 1.0
                                                    : 2.0;
  return r.std_devs && !((*r.std_devs)[i] <= 0.25 * range);
}

/// A plain-language line, with a way out, for views that leave parameters undetermined.
void explain_ill_posed(const fishproj::CalibrationResult& r, const Detections& d,
                       const std::vector<std::string>& loose) {
  auto has = [&](const char* name) {
    return std::find(loose.begin(), loose.end(), name) != loose.end();
  };
  std::string list;
  for (const auto& name : loose) list += (list.empty() ? "" : ", ") + name;
  const double widest = widest_angle(r, d) * 180 / M_PI;
  std::printf(
      "  these views do not determine %s: many values fit them equally well, so the\n"
      "  values above are one choice among them, not a measurement.\n",
      loose.empty() ? "every parameter" : list.c_str());
  if (r.model == "ds" && (has("xi") || has("alpha") || loose.empty())) {
    std::printf(
        "  The corners reach %.0f deg off the axis; over so narrow a view the double\n"
        "  sphere's xi and alpha trade off against each other. Fit --model kb4 (or\n"
        "  --model pinhole for a lens without fisheye distortion), or keep DS with\n"
        "  --fix xi (xi held at 0)%s.\n",
        widest, widest < 80 ? "" : ", or add views nearer the edge of the image");
  } else if (r.model == "kb4" && (has("k3") || has("k4") || has("k2") || loose.empty())) {
    std::printf(
        "  The corners reach %.0f deg off the axis, too little for four distortion\n"
        "  coefficients. Hold the higher ones with --fix k3,k4, fit --model\n"
        "  equidistant, or add views nearer the edge of the image.\n",
        widest);
  } else {
    std::printf(
        "  Add views that tilt the board and reach the corners of the image, or hold the\n"
        "  principal point with --fix cx,cy.\n");
  }
}

void print_result(const fishproj::CalibrationResult& r, const Detections& d) {
  std::printf("\nper view:\n");
  for (std::size_t v = 0; v < d.views.size(); ++v)
    std::printf("  %-28s RMS %.3f px  (%zu corners)\n", d.names[v].c_str(), r.view_rms_px[v],
                d.views[v].corners.size());
  std::printf("total: RMS %.4f px over %zu views; noise estimate %.4f px per coordinate\n",
              r.rms_px, d.views.size(), r.sigma_px);
  std::printf("model %s:\n", r.model.c_str());
  std::vector<std::string> loose;
  for (Eigen::Index i = 0; i < r.params.size(); ++i) {
    const char* name = r.param_names[std::size_t(i)].c_str();
    if (undetermined(r, i, d)) {
      loose.push_back(name);
      std::printf("  %-6s %14.6f  (+- %.3g: not determined by these views)\n", name, r.params[i],
                  (*r.std_devs)[i]);
    } else if (r.std_devs) {
      std::printf("  %-6s %14.6f  +- %.6f\n", name, r.params[i], (*r.std_devs)[i]);
    } else {
      std::printf("  %-6s %14.6f\n", name, r.params[i]);
    }
  }
  if (!r.std_devs) std::printf("  (no standard deviations: these views leave a parameter free)\n");
  if (!r.std_devs || !loose.empty()) explain_ill_posed(r, d, loose);
  if (r.other_minimum && r.other_minimum_delta_chi2 < 4.0) {
    std::printf("  note: another solution fits about as well (delta chi^2 %.2f):",
                r.other_minimum_delta_chi2);
    for (Eigen::Index i = 0; i < r.other_minimum->size(); ++i)
      std::printf(" %s %.4f", r.param_names[std::size_t(i)].c_str(), (*r.other_minimum)[i]);
    std::printf("\n        views nearer the edge of the image would tell them apart\n");
  }
  if (!r.outliers.empty()) {
    std::printf("outliers (residual above %.2f px):\n", r.outlier_threshold_px);
    for (const auto& o : r.outliers)
      std::printf("  %-28s corner %3d  %.2f px\n", d.names[std::size_t(o.view)].c_str(), o.point,
                  o.error_px);
  }
}

/// The views far above the others, worst first ("" when none).
std::string outlier_views_line(const fishproj::CalibrationResult& r, const Detections& d) {
  std::string line;
  for (const int v : r.outlier_views) {
    char s[96];
    std::snprintf(s, sizeof s, "%s%s (RMS %.3f px)", line.empty() ? "" : ", ",
                  d.names[std::size_t(v)].c_str(), r.view_rms_px[std::size_t(v)]);
    line += s;
  }
  return line;
}

/// The report picture: the first image dimmed, the image cells that hold corners shaded, every
/// corner as a dot coloured by view, residual vectors magnified, outliers circled, the circle
/// of the largest angle off the axis that any corner reached and of 70 % of the lens's field
/// (beyond it: the outer 30 %), and the histogram of corners per angle off the axis.
void draw_report(const std::string& path, const fishproj::CalibrationResult& r,
                 const Detections& d) {
  // Drawn at 1000 to 1600 pixels along the longer side, whatever the sensor.
  const int longer = std::max(d.width, d.height);
  const double scale = longer > 1600 ? 1600.0 / longer : longer < 1000 ? 1000.0 / longer : 1.0;
  cv::Mat background;
  cv::resize(d.first, background, cv::Size(), scale, scale,
             scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  cv::Mat canvas;
  cv::cvtColor(background * 0.45, canvas, cv::COLOR_GRAY2BGR);
  auto at = [&](const Eigen::Vector2d& uv) {
    // cv::Point with 4 fractional bits; pixel centres at integers in both images.
    return cv::Point(int(std::lround((uv.x() + 0.5) * scale * 16 - 8)),
                     int(std::lround((uv.y() + 0.5) * scale * 16 - 8)));
  };

  // Coverage: cells of about 1/24 of the longer side that hold a corner.
  const int cell = std::max(8, int(std::max(canvas.cols, canvas.rows) / 24));
  cv::Mat covered =
      cv::Mat::zeros((canvas.rows + cell - 1) / cell, (canvas.cols + cell - 1) / cell, CV_8U);
  for (const auto& v : d.views)
    for (const auto& c : v.corners) {
      const int x = int(c.x() * scale) / cell, y = int(c.y() * scale) / cell;
      if (x >= 0 && y >= 0 && x < covered.cols && y < covered.rows) covered.at<uchar>(y, x) = 1;
    }
  cv::Mat shade = canvas.clone();
  for (int y = 0; y < covered.rows; ++y)
    for (int x = 0; x < covered.cols; ++x)
      if (covered.at<uchar>(y, x))
        cv::rectangle(shade, cv::Rect(x * cell, y * cell, cell, cell), cv::Scalar(40, 110, 40),
                      cv::FILLED);
  cv::addWeighted(canvas, 0.5, shade, 0.5, 0, canvas);

  // Circles of constant angle off the axis: the widest any corner reached (where the
  // calibration is supported by data) and 70 % of the lens's field.
  auto ring = [&](double angle, const cv::Scalar& colour) {
    std::vector<cv::Point> points;
    for (int i = 0; i <= 360; ++i) {
      const double phi = i * M_PI / 180;
      const Eigen::Vector3d ray(std::sin(angle) * std::cos(phi), std::sin(angle) * std::sin(phi),
                                std::cos(angle));
      Eigen::Vector2d uv;
      if (r.camera.project(ray, uv)) points.push_back(at(uv));
    }
    cv::polylines(canvas, points, false, colour, 1, cv::LINE_AA, 4);
  };
  const double widest = widest_angle(r, d), field = lens_field(r, d);
  ring(widest, cv::Scalar(0, 200, 255));
  ring(0.7 * field, cv::Scalar(255, 160, 60));

  // Residuals: the 95th percentile drawn at 3 % of the image diagonal, rounded to 1, 2 or 5 x 10^k.
  std::vector<double> lengths;
  for (const auto& view : r.residuals)
    for (const auto& e : view) lengths.push_back(e.norm());
  std::nth_element(lengths.begin(), lengths.begin() + lengths.size() * 95 / 100, lengths.end());
  const double p95 = std::max(lengths[lengths.size() * 95 / 100], 1e-3);
  const double want = 0.03 * std::hypot(d.width, d.height) / p95;
  double gain = std::pow(10.0, std::floor(std::log10(want)));
  for (double step : {2.0, 5.0, 10.0})
    if (gain * step <= want) gain = std::pow(10.0, std::floor(std::log10(want))) * step;
  for (std::size_t v = 0; v < d.views.size(); ++v) {
    cv::Mat hue(1, 1, CV_8UC3, cv::Scalar(int(180 * v / d.views.size()), 200, 255));
    cv::cvtColor(hue, hue, cv::COLOR_HSV2BGR);
    const cv::Scalar colour(hue.at<cv::Vec3b>(0)[0], hue.at<cv::Vec3b>(0)[1],
                            hue.at<cv::Vec3b>(0)[2]);
    for (std::size_t i = 0; i < d.views[v].corners.size(); ++i) {
      const Eigen::Vector2d& c = d.views[v].corners[i];
      cv::line(canvas, at(c), at(c + gain * r.residuals[v][i]), cv::Scalar(60, 60, 255), 1,
               cv::LINE_AA, 4);
      cv::circle(canvas, at(c), 2 * 16, colour, cv::FILLED, cv::LINE_AA, 4);
    }
  }
  for (const auto& o : r.outliers)
    cv::circle(canvas, at(d.views[std::size_t(o.view)].corners[std::size_t(o.point)]), 9 * 16,
               cv::Scalar(0, 0, 255), 2, cv::LINE_AA, 4);

  const double font = canvas.cols / 1600.0;
  // The histogram of corners per 10 degrees off the axis, bottom left.
  const std::vector<int> bins = angle_histogram(r, d, field);
  const int most = std::max(1, *std::max_element(bins.begin(), bins.end()));
  const int bar = std::max(10, int(18 * font * 1.6)), plot_h = int(150 * font * 1.6);
  const int x0 = 10, y0 = canvas.rows - 30 - int(20 * font);
  cv::rectangle(canvas,
                cv::Rect(x0 - 5, y0 - plot_h - int(40 * font) - 5, int(bins.size()) * bar + 10,
                         plot_h + int(40 * font) + 10 + int(30 * font)),
                cv::Scalar(0, 0, 0), cv::FILLED);
  for (std::size_t b = 0; b < bins.size(); ++b) {
    const int h = plot_h * bins[b] / most;
    const bool outer = 10.0 * double(b) >= 0.7 * field * 180 / M_PI;
    cv::rectangle(canvas, cv::Rect(x0 + int(b) * bar, y0 - h, bar - 2, std::max(h, 1)),
                  outer ? cv::Scalar(255, 160, 60) : cv::Scalar(40, 180, 40), cv::FILLED);
    if (b % 3 == 0)
      cv::putText(canvas, std::to_string(10 * b), cv::Point(x0 + int(b) * bar, y0 + int(18 * font)),
                  cv::FONT_HERSHEY_SIMPLEX, 0.6 * font, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  cv::putText(canvas, "corners per 10 deg off the axis (max " + std::to_string(most) + ")",
              cv::Point(x0, y0 - plot_h - int(15 * font)), cv::FONT_HERSHEY_SIMPLEX, 0.7 * font,
              cv::Scalar(255, 255, 255), 1, cv::LINE_AA);

  char line1[160], line2[160], line3[160], line4[160];
  std::snprintf(line1, sizeof line1, "%s, %zu views, RMS %.3f px", r.model.c_str(), d.views.size(),
                r.rms_px);
  std::snprintf(line2, sizeof line2, "red: residuals x%g; green: cells with corners (%d of %d)",
                gain, cv::countNonZero(covered), int(covered.total()));
  std::snprintf(line3, sizeof line3, "orange: %.0f deg off the axis, the widest any corner reached",
                widest * 180 / M_PI);
  std::snprintf(line4, sizeof line4,
                "blue: %.0f deg, where the outer 30 %% of the lens's field begins",
                0.7 * field * 180 / M_PI);
  int y = 10;
  for (const char* line : {line1, line2, line3, line4}) {
    y += int(30 * font) + 4;
    cv::putText(canvas, line, cv::Point(10, y), cv::FONT_HERSHEY_SIMPLEX, font,
                line == line3   ? cv::Scalar(0, 200, 255)
                : line == line4 ? cv::Scalar(255, 160, 60)
                                : cv::Scalar(255, 255, 255),
                1, cv::LINE_AA);
  }
  if (!cv::imwrite(path, canvas)) throw std::runtime_error(path + ": cannot write the report");
  std::printf("report: %s\n", path.c_str());
}

#ifdef FISHPROJ_CALIBRATE_HAS_IO
/// The output files of the settings, each with its flag and format.
struct Output {
  const char* flag;
  const char* format;
  std::string path;
};
std::vector<Output> outputs(const Settings& s) {
  return {{"--out", "basalt JSON", s.out},
          {"--kalibr", "Kalibr camchain", s.kalibr},
          {"--opencv", "OpenCV FileStorage YAML", s.opencv}};
}

/// Writes the calibration to one output file. \throws fishproj::io::FileError.
void write_output(const Output& o, const fishproj::io::CameraCalibration& c) {
  namespace fio = fishproj::io;
  if (std::string(o.flag) == "--out") fio::write_basalt(o.path, {c});
  if (std::string(o.flag) == "--kalibr") fio::write_kalibr(o.path, {c});
  if (std::string(o.flag) == "--opencv") fio::write_opencv(o.path, c);
}

/// The text an output would hold (the writer's checks, nothing written). \throws FileError.
std::string format_output(const Output& o, const fishproj::io::CameraCalibration& c) {
  namespace fio = fishproj::io;
  if (std::string(o.flag) == "--out") return fio::format_basalt({c}, o.path);
  if (std::string(o.flag) == "--kalibr") return fio::format_kalibr({c}, {}, nullptr, o.path);
  return fio::format_opencv(c, o.path);
}

/// A camera of the model as the fit could end: its starting parameters with every parameter
/// that is not held (--fix) moved off its start, so that a value a format cannot hold (a
/// radtan k3 for Kalibr) shows before the fit.
template <template <class> class ModelT>
fishproj::io::CameraCalibration probe_camera(const std::vector<std::string>& fixed) {
  using Traits = fishproj::CalibrationModelTraits<ModelT>;
  Eigen::VectorXd k = Traits::start(300.0, 319.5, 239.5);
  const auto names = Traits::names();
  for (Eigen::Index i = 4; i < k.size(); ++i)
    if (std::find(fixed.begin(), fixed.end(), names[std::size_t(i)]) == fixed.end()) k[i] += 0.01;
  fishproj::io::CameraCalibration c;
  c.camera = fishproj::AnyCamera<double>(ModelT<double>(typename ModelT<double>::Params(k)));
  c.width = 640;
  c.height = 480;
  return c;
}

fishproj::io::CameraCalibration probe_camera(const std::string& model,
                                             const std::vector<std::string>& fixed) {
  using namespace fishproj;
  if (model == "ds") return probe_camera<DoubleSphere>(fixed);
  if (model == "kb4") return probe_camera<KannalaBrandt4>(fixed);
  if (model == "equidistant" || model == "ef") return probe_camera<Equidistant>(fixed);
  if (model == "ucm") return probe_camera<UnifiedCamera>(fixed);
  if (model == "eucm") return probe_camera<ExtendedUnifiedCamera>(fixed);
  if (model == "fov") return probe_camera<FieldOfView>(fixed);
  if (model == "radtan") return probe_camera<PinholeRadTan>(fixed);
  if (model == "omni") return probe_camera<Omnidirectional>(fixed);
  return probe_camera<Pinhole>(fixed);
}
#endif

/// Before anything is detected or fitted: every output file asked for can hold the model (with
/// the parameters --fix holds). \throws std::runtime_error naming the files that can.
void check_outputs(const Settings& s, const fishproj::CalibrationOptions& o) {
#ifdef FISHPROJ_CALIBRATE_HAS_IO
  const fishproj::io::CameraCalibration probe = probe_camera(s.model, o.fixed);
  std::string problems, can;
  for (Output out : outputs(s)) {
    const bool asked = !out.path.empty();
    if (!asked) out.path = std::string("<") + out.flag + ">";
    try {
      format_output(out, probe);
      can += std::string(can.empty() ? "" : ", ") + out.flag + " (" + out.format + ")";
    } catch (const fishproj::io::FileError& e) {
      // The probe's own values ("k3 = 0.01") mean nothing to the user: left out.
      const std::string why = std::regex_replace(e.what(), std::regex(" = [-+0-9.e]+ "), " ");
      if (asked) problems += std::string(problems.empty() ? "" : "\n") + out.flag + " " + why;
    }
  }
  if (!problems.empty())
    throw std::runtime_error(problems + "\nthe " + s.model + " model can be written with " +
                             (can.empty() ? std::string("none of them") : can) +
                             (s.model == "radtan" ? "; Kalibr takes it with --fix k3" : ""));
#else
  (void)o;
  if (!s.out.empty() || !s.kalibr.empty() || !s.opencv.empty())
    throw std::runtime_error("built without yaml-cpp / nlohmann-json: no calibration files");
#endif
}

/// Writes the calibration files; returns false when one could not be written.
bool write_files(const Settings& s, const fishproj::CalibrationResult& r, const Detections& d) {
#ifdef FISHPROJ_CALIBRATE_HAS_IO
  fishproj::io::CameraCalibration c;
  c.camera = r.camera;
  c.width = d.width;
  c.height = d.height;
  bool ok = true;
  for (const Output& o : outputs(s)) {
    if (o.path.empty()) continue;
    try {
      write_output(o, c);
      std::printf("wrote %s (%s)\n", o.path.c_str(), o.format);
    } catch (const fishproj::io::FileError& e) {  // e.g. alpha = 1, which Kalibr cannot take
      std::fprintf(stderr, "fishproj_calibrate: not written: %s\n", e.what());
      ok = false;
    }
  }
  return ok;
#else
  (void)s, (void)r, (void)d;
  return true;
#endif
}

/// The demo lens's truth, when the fitted model is the lens's own.
void print_demo_truth(const Settings& s, const fishproj::CalibrationResult& r) {
  if (is_kb4_lens(s.demo_lens) ? r.model != "kb4" : r.model != "ds") return;
  std::printf("demo truth (%s):", s.demo_lens.c_str());
  if (is_kb4_lens(s.demo_lens)) {
    for (double k : fe::kb4_lens(s.demo_lens).kb4) std::printf(" %.4f", k);
  } else {
    for (double k : fe::lens(s.demo_lens).ds) std::printf(" %.4f", k);
  }
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Calibrate a camera from images of a chessboard, an AprilGrid or a ChArUco board"};
  Settings s;
  app.add_option("--images", s.images, "folder of target images; without it, a rendered demo");
  app.add_option("--target", s.target,
                 "Kalibr target YAML (checkerboard, aprilgrid) or a charuco description (see the "
                 "README); without it, the chessboard of --rows, --cols, --square");
  app.add_option("--rows", s.rows, "chessboard: inner corners per column (>= 3)")
      ->check(CLI::Range(3, 1000))
      ->capture_default_str();
  app.add_option("--cols", s.cols, "chessboard: inner corners per row (>= 3)")
      ->check(CLI::Range(3, 1000))
      ->capture_default_str();
  app.add_option("--square", s.square, "chessboard: square size in metres")
      ->check(fe::finite_positive())
      ->capture_default_str();
  app.add_option("--model", s.model,
                 "ds, kb4, equidistant, pinhole, ucm, eucm, fov, radtan (OpenCV's k1 k2 p1 p2 "
                 "k3) or omni (Mei: xi, k1 k2 p1 p2)")
      ->check(CLI::IsMember(
          {"ds", "kb4", "equidistant", "ef", "pinhole", "ucm", "eucm", "fov", "radtan", "omni"}))
      ->capture_default_str();
  app.add_option("--out", s.out, "basalt calibration JSON to write");
  app.add_option("--kalibr", s.kalibr, "Kalibr camchain YAML to write");
  app.add_option("--opencv", s.opencv,
                 "OpenCV FileStorage YAML to write (radtan: cv::calibrateCamera's, kb4: "
                 "cv::fisheye's, omni: cv::omnidir's)");
  app.add_option("--report", s.report, "report picture (PNG) to write");
  app.add_option("--fix", s.fix, "parameters held at their start, e.g. cx,cy");
  app.add_option("--loss", s.loss, "robust loss")
      ->check(CLI::IsMember({"huber", "cauchy", "none"}))
      ->capture_default_str();
  app.add_option("--loss-scale", s.loss_scale, "residual (px) where the robust loss sets in")
      ->check(fe::finite_positive())
      ->capture_default_str();
  std::vector<std::string> detectors;
  for (const auto type : {fishproj::TargetType::kCheckerboard, fishproj::TargetType::kAprilGrid,
                          fishproj::TargetType::kCharuco})
    for (const auto& d : fe::target_detectors(type)) detectors.push_back(d);
  app.add_option("--corners", s.corners,
                 "corner detector (see the README's corner tables); default: the target's best")
      ->check(CLI::IsMember(detectors));
  app.add_option("--subpix", s.subpix,
                 "cornerSubPix half window (px) after detection; 0: none; -1: per corner, up to "
                 "5 px within the target's clean part; default: the target's best")
      ->check(CLI::Range(-1, 50));
  app.add_flag("--reject-outliers", s.reject_outliers,
               "drop the views whose RMS is far above the others' and fit again");
  app.add_flag("--no-rim-views", s.no_rim_views,
               "AprilGrid, ChArUco: no second pass through perspective views towards the rim");
  app.add_option("--demo-lens", s.demo_lens,
                 "demo: embedded lens to render through (default: tumvi_512_cam0 for a "
                 "chessboard, tumvi_1024_cam0 for an AprilGrid or a ChArUco board)");
  app.add_option("--demo-views", s.demo_views, "demo: number of target images")
      ->check(CLI::Range(3, 200))
      ->capture_default_str();
  app.add_flag("--keep-demo", s.keep_demo, "demo: keep the rendered images");
  FISHPROJ_CLI_PARSE(app, argc, argv);

  fs::path demo_dir;
  try {
    const fishproj::CalibrationTarget target = choose_target(s, app);
    const fe::TargetDetectionOptions detection = detection_options(s, target);
    fishproj::CalibrationOptions options = options_from(s);
    check_outputs(s, options);
    if (s.images.empty()) {
      if (s.demo_lens.empty())
        s.demo_lens = target.identifies_corners() ? "tumvi_1024_cam0" : "tumvi_512_cam0";
      if (!is_kb4_lens(s.demo_lens)) (void)fe::lens(s.demo_lens);  // unknown: an error
      demo_dir =
          fs::temp_directory_path() / ("fishproj_calibrate_demo_" + std::to_string(getpid()));
      fs::create_directories(demo_dir);
      render_demo(s, target, demo_dir);
      s.images = demo_dir.string();
    }
    const std::vector<fs::path> files = list_images(s.images);
    Detections d = detect(files, s, target, detection);
    ProgressLine progress;
    options.progress = [&](int iteration, double cost) {
      char line[96];
      std::snprintf(line, sizeof line, "solving: iteration %d, cost %.6g", iteration, cost);
      progress.text(line);
    };
    fishproj::CalibrationResult r =
        fishproj::calibrate(s.model, d.width, d.height, d.views, options);
    progress.done();
    if (target.identifies_corners() && !s.no_rim_views) {
      // The second pass: the markers the lens bends too much for the detector, found in
      // perspective views of the first fit and refined in the image, then the fit again.
      std::printf(
          "first fit: RMS %.4f px over %zu views, %zu corners\n", r.rms_px, d.views.size(),
          std::accumulate(d.views.begin(), d.views.end(), std::size_t(0),
                          [](std::size_t n, const auto& v) { return n + v.corners.size(); }));
      Detections again = detect(files, s, target, detection, &r, lens_field(r, d) * 180 / M_PI);
      again.first = d.first;
      again.lit = d.lit;
      d = std::move(again);
      r = fishproj::calibrate(s.model, d.width, d.height, d.views, options);
      progress.done();
    }
    if (!r.outlier_views.empty()) {
      std::printf("views far above the others (RMS above %.3f px, %g x the median): %s\n",
                  r.outlier_view_threshold_px, options.outlier_view_ratio,
                  outlier_views_line(r, d).c_str());
      if (s.reject_outliers) {
        std::vector<int> drop = r.outlier_views;
        std::sort(drop.rbegin(), drop.rend());
        for (const int v : drop) {
          d.views.erase(d.views.begin() + v);
          d.observations.erase(d.observations.begin() + v);
          d.names.erase(d.names.begin() + v);
        }
        std::printf("--reject-outliers: fitting again without those %zu views\n", drop.size());
        r = fishproj::calibrate(s.model, d.width, d.height, d.views, options);
        progress.done();
        if (!r.outlier_views.empty())
          std::printf("after the refit, views far above the others: %s\n",
                      outlier_views_line(r, d).c_str());
      } else {
        std::printf("  (--reject-outliers drops them and fits again)\n");
      }
    }
    print_result(r, d);
    print_coverage(r, d);
    if (!demo_dir.empty()) print_demo_truth(s, r);
    const bool written = write_files(s, r, d);
    if (!s.report.empty()) draw_report(s.report, r, d);
    if (!demo_dir.empty() && !s.keep_demo) fs::remove_all(demo_dir);
    return written ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fishproj_calibrate: %s\n", e.what());
    if (!demo_dir.empty() && !s.keep_demo) fs::remove_all(demo_dir);
    return 1;
  }
}
