// fishproj_calibrate: calibrates a camera from chessboard images. Finds the corners with
// OpenCV (by default cv::findChessboardCornersSB with CALIB_CB_ACCURACY, refined by
// cv::cornerSubPix in a window sized per corner: the most accurate option fishproj_corners
// measured; --corners and --subpix pick others),
// says for every image without a board why, fits the model with
// fishproj::calibrate, prints per-view and total RMS, writes basalt JSON (and Kalibr YAML) and
// draws a report picture: corner coverage over the image and magnified residual vectors.
//   fishproj_calibrate --images DIR --rows R --cols C --square METRES --model ds
//                      --out calib.json [--kalibr calib.yaml] [--report report.png]
//                      [--fix cx,cy] [--loss huber|cauchy|none] [--loss-scale PX]
//                      [--corners sb-accuracy|sb|sb-exhaustive|classic] [--subpix HALF_WINDOW]
//   fishproj_calibrate [--demo-lens NAME] [--demo-views N] ...   (no --images: a demo that
//                      renders board images through an embedded lens into a temporary folder)
// R x C are the inner corners (OpenCV's pattern size is (C, R)).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fishproj/calib/calibrate.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>
#if __has_include(<yaml-cpp/yaml.h>) && __has_include(<nlohmann/json.hpp>)
#include <fishproj/io/basalt.hpp>
#include <fishproj/io/kalibr.hpp>
#define FISHPROJ_CALIBRATE_HAS_IO 1
#endif

#include "cli.hpp"
#include "lenses.hpp"
#include "render_board.hpp"

namespace fs = std::filesystem;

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
  std::string images, model = "ds", out, kalibr, report, fix, loss = "huber";
  std::string corners = fishproj::examples::CornerOptions{}.detector;
  int rows = 6, cols = 9, subpix = fishproj::examples::CornerOptions{}.subpix_half_window;
  int demo_views = 12;
  double square = 0.04, loss_scale = 1.0;
  std::string demo_lens = "tumvi_512_cam0";
  bool keep_demo = false;
};

/// Renders the demo's board images into `dir` (as the rendered-image test does).
void render_demo(const Settings& s, const fs::path& dir) {
  const auto& lens = fishproj::examples::lens(s.demo_lens);
  const fishproj::examples::Board board{s.rows, s.cols, s.square};
  fishproj::examples::PoseSampling sampling;
  sampling.num_views = s.demo_views;
  sampling.max_angle_deg = lens.approx_fov_deg / 2;
  sampling.oblique_share = 0.3;
  sampling.outline_squares = 2.2;
  sampling.margin_px = 3;
  sampling.min_size_deg = 70;
  sampling.max_size_deg = 110;
  sampling.seed = 11;
  const auto camera = lens.camera();
  const auto poses =
      fishproj::examples::random_board_poses(camera, lens.width, lens.height, board, sampling);
  ProgressLine progress;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    fishproj::examples::RenderOptions o;
    o.max_angle_deg = lens.approx_fov_deg / 2;
    o.seed = std::uint32_t(100 + i);
    char name[32];
    std::snprintf(name, sizeof name, "board_%02zu.png", i);
    progress.bar("rendering", int(i), int(poses.size()), name);
    cv::imwrite((dir / name).string(), fishproj::examples::render_board(
                                           camera, lens.width, lens.height, board, poses[i], o));
  }
  progress.done();
  std::printf("demo: rendered %zu %dx%d board images through the %s lens into %s\n", poses.size(),
              lens.width, lens.height, lens.name, dir.string().c_str());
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
  std::vector<std::string> names;  // per view
  cv::Mat first;                   // the first image with corners, for the report
};

Detections detect(const std::vector<fs::path>& files, const Settings& s) {
  const fishproj::examples::Board board{s.rows, s.cols, s.square};
  Detections d;
  fishproj::examples::CornerOptions corner_options;
  corner_options.detector = s.corners;
  corner_options.subpix_half_window = s.subpix;
  ProgressLine progress;
  std::vector<std::string> skipped, others;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const std::string name = files[i].filename().string();
    progress.bar("finding corners", int(i), int(files.size()), name);
    const cv::Mat image = cv::imread(files[i].string(), cv::IMREAD_GRAYSCALE);
    if (image.empty()) throw std::runtime_error(files[i].string() + ": cannot read the image");
    if (d.width == 0) {
      d.width = image.cols;
      d.height = image.rows;
    } else if (image.cols != d.width || image.rows != d.height) {
      throw std::runtime_error(files[i].string() + ": " + std::to_string(image.cols) + "x" +
                               std::to_string(image.rows) + ", the others are " +
                               std::to_string(d.width) + "x" + std::to_string(d.height));
    }
    auto found = fishproj::examples::find_corners(image, board, corner_options);
    if (found.corners.empty()) {
      skipped.push_back(name + ": " + found.failure);
      continue;
    }
    if (found.detector != s.corners) others.push_back(name + ": found by " + found.detector);
    if (d.first.empty()) d.first = image;
    d.views.push_back({board.points(), std::move(found.corners)});
    d.names.push_back(name);
  }
  progress.done();
  std::printf("corners: %dx%d board found in %zu of %zu images (%dx%d)\n", s.rows, s.cols,
              d.views.size(), files.size(), d.width, d.height);
  std::printf("  detector %s", s.corners.c_str());
  if (s.subpix > 0) std::printf(", cornerSubPix %dx%d", 2 * s.subpix + 1, 2 * s.subpix + 1);
  if (s.subpix < 0) std::printf(", cornerSubPix with a window per corner");
  std::printf("; where it misses, the other detectors are tried\n");
  for (const auto& line : others) std::printf("  %s\n", line.c_str());
  if (!skipped.empty()) std::printf("not used (%zu images):\n", skipped.size());
  for (const auto& line : skipped) std::printf("  %s\n", line.c_str());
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
    std::printf("  %-28s RMS %.3f px\n", d.names[v].c_str(), r.view_rms_px[v]);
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

/// The report picture: the first image dimmed, the image cells that hold corners shaded, every
/// corner as a dot coloured by view, residual vectors magnified, outliers circled, and the
/// circle of the largest angle off the axis that any corner reached.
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

  // The circle of the widest angle seen: where the calibration is supported by data.
  const double widest = widest_angle(r, d);
  std::vector<cv::Point> ring;
  for (int i = 0; i <= 360; ++i) {
    const double phi = i * M_PI / 180;
    const Eigen::Vector3d ray(std::sin(widest) * std::cos(phi), std::sin(widest) * std::sin(phi),
                              std::cos(widest));
    Eigen::Vector2d uv;
    if (r.camera.project(ray, uv)) ring.push_back(at(uv));
  }
  cv::polylines(canvas, ring, false, cv::Scalar(0, 200, 255), 1, cv::LINE_AA, 4);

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

  char line1[160], line2[160], line3[160];
  std::snprintf(line1, sizeof line1, "%s, %zu views, RMS %.3f px", r.model.c_str(), d.views.size(),
                r.rms_px);
  std::snprintf(line2, sizeof line2, "red: residuals x%g; green: cells with corners (%d of %d)",
                gain, cv::countNonZero(covered), int(covered.total()));
  std::snprintf(line3, sizeof line3, "orange: %.0f deg off the axis, the widest any corner reached",
                widest * 180 / M_PI);
  const double font = canvas.cols / 1600.0;
  int y = 10;
  for (const char* line : {line1, line2, line3}) {
    y += int(30 * font) + 4;
    cv::putText(canvas, line, cv::Point(10, y), cv::FONT_HERSHEY_SIMPLEX, font,
                line == line3 ? cv::Scalar(0, 200, 255) : cv::Scalar(255, 255, 255), 1,
                cv::LINE_AA);
  }
  if (!cv::imwrite(path, canvas)) throw std::runtime_error(path + ": cannot write the report");
  std::printf("report: %s\n", path.c_str());
}

/// Writes the calibration files; returns false when one could not be written.
bool write_files(const Settings& s, const fishproj::CalibrationResult& r, const Detections& d) {
#ifdef FISHPROJ_CALIBRATE_HAS_IO
  namespace fio = fishproj::io;
  fio::CameraCalibration c;
  c.camera = r.camera;
  c.width = d.width;
  c.height = d.height;
  bool ok = true;
  try {
    if (!s.out.empty()) {
      fio::write_basalt(s.out, {c});
      std::printf("wrote %s (basalt JSON)\n", s.out.c_str());
    }
  } catch (const fio::FileError& e) {
    std::fprintf(stderr, "fishproj_calibrate: %s\n", e.what());
    ok = false;
  }
  try {
    if (!s.kalibr.empty()) {
      fio::write_kalibr(s.kalibr, {c});
      std::printf("wrote %s (Kalibr camchain)\n", s.kalibr.c_str());
    }
  } catch (const fio::FileError& e) {  // e.g. alpha = 1, which Kalibr cannot take
    std::fprintf(stderr, "fishproj_calibrate: not written: %s\n", e.what());
    ok = false;
  }
  return ok;
#else
  (void)r, (void)d;
  if (!s.out.empty() || !s.kalibr.empty())
    std::fprintf(stderr, "fishproj_calibrate: built without yaml-cpp / nlohmann-json: no files\n");
  return s.out.empty() && s.kalibr.empty();
#endif
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Calibrate a camera (DS, KB4, equidistant or pinhole) from chessboard images"};
  Settings s;
  app.add_option("--images", s.images, "folder of board images; without it, a rendered demo");
  app.add_option("--rows", s.rows, "inner corners per column of the board (>= 3)")
      ->check(CLI::Range(3, 1000))
      ->capture_default_str();
  app.add_option("--cols", s.cols, "inner corners per row of the board (>= 3)")
      ->check(CLI::Range(3, 1000))
      ->capture_default_str();
  app.add_option("--square", s.square, "square size in metres")
      ->check(fishproj::examples::finite_positive())
      ->capture_default_str();
  app.add_option("--model", s.model,
                 "ds, kb4, equidistant, pinhole, ucm, eucm, fov, radtan (OpenCV's k1 k2 p1 p2 "
                 "k3) or omni (Mei: xi, k1 k2 p1 p2)")
      ->check(CLI::IsMember(
          {"ds", "kb4", "equidistant", "ef", "pinhole", "ucm", "eucm", "fov", "radtan", "omni"}))
      ->capture_default_str();
  app.add_option("--out", s.out, "basalt calibration JSON to write");
  app.add_option("--kalibr", s.kalibr, "Kalibr camchain YAML to write");
  app.add_option("--report", s.report, "report picture (PNG) to write");
  app.add_option("--fix", s.fix, "parameters held at their start, e.g. cx,cy");
  app.add_option("--loss", s.loss, "robust loss")
      ->check(CLI::IsMember({"huber", "cauchy", "none"}))
      ->capture_default_str();
  app.add_option("--loss-scale", s.loss_scale, "residual (px) where the robust loss sets in")
      ->check(fishproj::examples::finite_positive())
      ->capture_default_str();
  app.add_option("--corners", s.corners, "corner detector (see the README's corner table)")
      ->check(CLI::IsMember(fishproj::examples::corner_detectors()))
      ->capture_default_str();
  app.add_option("--subpix", s.subpix,
                 "cornerSubPix half window (px) after detection; 0: none; -1: per corner, up to "
                 "5 px and a quarter of the square")
      ->check(CLI::Range(-1, 50))
      ->capture_default_str();
  app.add_option("--demo-lens", s.demo_lens, "demo: embedded lens to render through")
      ->capture_default_str();
  app.add_option("--demo-views", s.demo_views, "demo: number of board images")
      ->check(CLI::Range(3, 200))
      ->capture_default_str();
  app.add_flag("--keep-demo", s.keep_demo, "demo: keep the rendered images");
  FISHPROJ_CLI_PARSE(app, argc, argv);

  fs::path demo_dir;
  try {
    if (s.images.empty()) {
      demo_dir =
          fs::temp_directory_path() / ("fishproj_calibrate_demo_" + std::to_string(getpid()));
      fs::create_directories(demo_dir);
      render_demo(s, demo_dir);
      s.images = demo_dir.string();
    }
    const Detections d = detect(list_images(s.images), s);
    fishproj::CalibrationOptions options = options_from(s);
    ProgressLine progress;
    options.progress = [&](int iteration, double cost) {
      char line[96];
      std::snprintf(line, sizeof line, "solving: iteration %d, cost %.6g", iteration, cost);
      progress.text(line);
    };
    const fishproj::CalibrationResult r =
        fishproj::calibrate(s.model, d.width, d.height, d.views, options);
    progress.done();
    print_result(r, d);
    if (!demo_dir.empty() && r.model == "ds") {
      const auto& lens = fishproj::examples::lens(s.demo_lens);
      std::printf("demo truth (%s):", lens.name);
      for (double k : lens.ds) std::printf(" %.4f", k);
      std::printf("\n");
    }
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
