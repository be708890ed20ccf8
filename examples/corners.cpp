// fishproj_corners: measures how accurately each chessboard corner detection option finds the
// corners of boards rendered through known double-sphere lenses, where every true corner is
// known: at several resolutions (512x512 to 2448x2048), over the field of view (corners
// binned by their angle off the optical axis, to past 90 degrees) and at several blur / noise
// levels. Prints a Markdown table of the errors (the README's corner table) and writes it, and
// a picture of each option's error distribution, when asked.
//   fishproj_corners [--views N] [--table corners.md] [--plot corners.png]
// With --targets it measures the AprilGrid's and the ChArUco board's corner options instead:
// every identified corner, on views of which half are partial, near or past the lens's rim,
// through a DS and a KB4 lens (the README's second corner table).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "lenses.hpp"
#include "render_board.hpp"
#include "targets.hpp"

namespace fe = fishproj::examples;

namespace {

/// A detector and the cornerSubPix half windows measured after it (0: none). A window refines
/// from wherever the detector put the corner, so each detector runs once per image.
struct Option {
  std::string label;
  std::string detector;
  int window;
};

std::vector<Option> measured_options() {
  std::vector<Option> options;
  for (const char* detector : {"sb-accuracy", "sb", "sb-exhaustive", "classic"})
    for (int window : {0, 2, 5, fe::CornerOptions::kAutoWindow}) {
      if (std::string(detector) == "sb-exhaustive" && window != 0) continue;
      std::string label = detector;
      if (window == fe::CornerOptions::kAutoWindow)
        label += " + cornerSubPix per-corner window";
      else if (window > 0)
        label += " + cornerSubPix " + std::to_string(2 * window + 1) + "x" +
                 std::to_string(2 * window + 1);
      options.push_back({label, detector, window});
    }
  return options;
}

struct Level {
  const char* label;
  double blur, noise;
};
constexpr Level kLevels[] = {{"sharp (blur 0.5 px, noise 0.5)", 0.5, 0.5},
                             {"soft (blur 1 px, noise 2)", 1.0, 2.0},
                             {"blurred (blur 1.5 px, noise 5)", 1.5, 5.0}};
constexpr const char* kLensNames[] = {"tumvi_512_cam0", "dscamera_640", "mv_2p4mp_195",
                                      "mv_5p1mp_185"};
// Degrees off the axis. Rendered boards stay inside 90 degrees: the outer squares and the
// white margin must be inside the lens's image circle too.
constexpr double kAngleBins[] = {0, 30, 60, 80, 180};
constexpr int kNumBins = 4;

/// The errors one option made: per corner its distance to the truth, with the case it came from.
struct Errors {
  std::vector<double> all;
  std::vector<double> radial;     // signed: > 0 away from the principal point
  std::vector<double> per_image;  // mean error per image, NaN where not found
  std::vector<std::vector<double>> by_lens, by_level, by_angle;
  int found = 0, boards = 0;
  double seconds = 0;
  Errors() : by_lens(std::size(kLensNames)), by_level(std::size(kLevels)), by_angle(kNumBins) {}
};

double mean(const std::vector<double>& v) {
  if (v.empty()) return NAN;
  double s = 0;
  for (double x : v) s += x;
  return s / double(v.size());
}
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  const std::size_t k = std::min(v.size() - 1, std::size_t(q * double(v.size())));
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  return v[k];
}
std::string cell(double x, int digits = 3) {
  if (!std::isfinite(x)) return "-";
  char s[32];
  std::snprintf(s, sizeof s, "%.*f", digits, x);
  return s;
}

template <class Options, class ErrorList>
void draw_plot(const std::string& path, const Options& options, const ErrorList& errors) {
  // Cumulative distributions of the corner error, 0 to 0.5 px.
  const int w = 1000, h = 640, left = 70, right = 330, top = 30, bottom = 60;
  cv::Mat canvas(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  const double max_px = 0.5;
  auto at = [&](double e, double share) {
    return cv::Point(int(left + e / max_px * (w - left - right)),
                     int(h - bottom - share * (h - top - bottom)));
  };
  for (int i = 0; i <= 5; ++i) {
    cv::line(canvas, at(i * 0.1, 0), at(i * 0.1, 1), cv::Scalar(220, 220, 220));
    cv::line(canvas, at(0, i * 0.2), at(max_px, i * 0.2), cv::Scalar(220, 220, 220));
    cv::putText(canvas, cell(i * 0.1, 1), at(i * 0.1, 0) + cv::Point(-12, 22),
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    cv::putText(canvas, std::to_string(i * 20) + "%", at(0, i * 0.2) + cv::Point(-45, 5),
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  cv::putText(canvas, "corner error (px): share of corners within", cv::Point(left, h - 12),
              cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  for (std::size_t k = 0; k < options.size(); ++k) {
    cv::Mat hue(1, 1, CV_8UC3, cv::Scalar(int(170 * k / options.size()), 230, 200));
    cv::cvtColor(hue, hue, cv::COLOR_HSV2BGR);
    const cv::Scalar colour(hue.at<cv::Vec3b>(0)[0], hue.at<cv::Vec3b>(0)[1],
                            hue.at<cv::Vec3b>(0)[2]);
    std::vector<double> e = errors[k].all;
    std::sort(e.begin(), e.end());
    std::vector<cv::Point> curve;
    for (std::size_t i = 0; i < e.size(); i += std::max<std::size_t>(1, e.size() / 400))
      curve.push_back(at(std::min(e[i], max_px), double(i + 1) / double(e.size())));
    cv::polylines(canvas, curve, false, colour, 2, cv::LINE_AA);
    const cv::Point key(w - right + 20, top + 20 + int(k) * 24);
    cv::line(canvas, key, key + cv::Point(25, 0), colour, 3, cv::LINE_AA);
    cv::putText(canvas, options[k].label, key + cv::Point(32, 5), cv::FONT_HERSHEY_SIMPLEX, 0.42,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  if (!cv::imwrite(path, canvas)) throw std::runtime_error(path + ": cannot write the plot");
  std::printf("plot: %s\n", path.c_str());
}

// ---------------------------------------------------------------------------------------------
// AprilGrid and ChArUco targets (--targets): every identified corner against its truth.

/// A detector of targets_detectors() with a cornerSubPix window after it (0: none, kAutoWindow:
/// per corner with the given share of the clean radius).
struct TargetOption {
  std::string label;
  std::string detector;
  int window;
  double fraction;
  bool rim_views = false;  ///< also in perspective views towards the rim, through the true lens
};

std::vector<TargetOption> target_options(fishproj::TargetType type) {
  std::vector<TargetOption> options;
  for (const auto& detector : fe::target_detectors(type))
    for (const auto& [window, fraction] :
         std::vector<std::pair<int, double>>{{0, 0.0}, {2, 0.0}, {5, 0.0}, {-1, 0.25}, {-1, 0.5}}) {
      std::string label = detector;
      if (window > 0)
        label += " + cornerSubPix " + std::to_string(2 * window + 1) + "x" +
                 std::to_string(2 * window + 1);
      else if (window < 0)
        label += fraction < 0.3 ? " + cornerSubPix per-corner window (1/4)"
                                : " + cornerSubPix per-corner window (1/2)";
      options.push_back({label, detector, window, fraction});
    }
  // The second pass of fishproj_calibrate (detect_target_with_views), here through the true
  // lens, for the refinements that measured best.
  for (const auto& detector : fe::fallback_detectors(type))
    for (const auto& [window, fraction] :
         std::vector<std::pair<int, double>>{{0, 0.0}, {5, 0.0}, {-1, 0.5}})
      if (window != 0 || type == fishproj::TargetType::kCharuco)
        options.push_back({detector + " + rim views" +
                               (window > 0    ? std::string(" + cornerSubPix 11x11")
                                : window == 0 ? std::string()
                                              : " + cornerSubPix per-corner window (1/2)"),
                           detector, window, fraction, true});
  return options;
}

/// The rendered cases of the target measurement: each lens's whole image circle or more, 195
/// degree lenses through both models.
struct TargetLens {
  const char* name;
  bool kb4;
};
constexpr TargetLens kTargetLenses[] = {
    {"tumvi_1024_cam0", false}, {"tumvi_1024_kb4", true}, {"mv_2p4mp_195", false}};

struct TargetErrors {
  std::vector<double> all, radial;
  std::vector<std::vector<double>> by_lens, by_level, by_angle;
  int found = 0, truth = 0, foreign = 0, images = 0, misplaced = 0;
  double seconds = 0;
  // The grid check on the option's corners: the largest ratio of a corner within 0.3 px of its
  // truth, the smallest of one more than 1 px off, and the misplaced corners it could not check.
  double correct_max_ratio = 0, misplaced_min_ratio = 1e30;
  int misplaced_unchecked = 0, correct_checked = 0, misplaced_checked = 0;
  // Views the grid check rejects at kGridCheckBound (of those with a detection), those with a
  // misplaced corner among them, and the misplaced corners of the views it keeps.
  int detections = 0, rejected = 0, rejected_misplaced = 0, kept_misplaced = 0;
  double label_seconds = 0;
  TargetErrors()
      : by_lens(std::size(kTargetLenses)), by_level(std::size(kLevels)), by_angle(kNumBins) {}
};

template <class Camera>
void measure_target_lens(const Camera& camera, int width, int height, double fov_deg,
                         std::size_t lens_index, const fishproj::CalibrationTarget& target,
                         const std::vector<TargetOption>& options, int views, std::uint32_t seed,
                         std::vector<TargetErrors>& errors, int& image_count) {
  fe::PoseSampling sampling;
  sampling.num_views = views;
  sampling.max_angle_deg = fov_deg / 2;
  sampling.oblique_share = 0.3;
  sampling.margin_px = 3;
  sampling.min_size_deg = 50;
  sampling.max_size_deg = 90;
  sampling.partial_share = 0.5;  // half the views near or past the rim, partly outside
  sampling.seed = seed;
  const auto poses = fe::random_target_poses(camera, width, height, target, sampling);
  const Eigen::Vector2d centre = camera.params().template segment<2>(2);
  for (std::size_t v = 0; v < poses.size(); ++v) {
    const fishproj::TargetObservation truth =
        fe::project_target(camera, width, height, target, poses[v], fov_deg / 2);
    std::vector<int> where(std::size_t(target.num_points()), -1);
    for (std::size_t i = 0; i < truth.ids.size(); ++i) where[std::size_t(truth.ids[i])] = int(i);
    for (std::size_t b = 0; b < std::size(kLevels); ++b) {
      fe::RenderOptions ro;
      ro.max_angle_deg = fov_deg / 2;
      ro.blur_sigma = kLevels[b].blur;
      ro.noise_sigma = kLevels[b].noise;
      ro.seed = std::uint32_t(1000 * lens_index + 10 * v + b);
      const cv::Mat image = fe::render_target(camera, width, height, target, poses[v], ro);
      ++image_count;
      std::fprintf(stderr, "%s %dx%d view %zu (%zu corners), %s:", kTargetLenses[lens_index].name,
                   width, height, v, truth.ids.size(), kLevels[b].label);
      for (std::size_t k = 0; k < options.size(); ++k) {
        fe::TargetDetectionOptions o;
        o.detector = options[k].detector;
        o.subpix_half_window = options[k].window;
        o.window_fraction = options[k].fraction > 0 ? options[k].fraction : 0.25;
        o.fallback = false;
        o.check = false;
        const auto t0 = std::chrono::steady_clock::now();
        const fe::TargetDetection found =
            options[k].rim_views
                ? fe::detect_target_with_views(image, target, camera, fov_deg / 2, o)
                : fe::detect_target(image, target, o);
        TargetErrors& e = errors[k];
        e.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        ++e.images;
        e.truth += int(truth.ids.size());
        const fishproj::GridCheck check = fishproj::check_grid(target, found.observation);
        const bool kept = check.ok();
        e.detections += !found.observation.ids.empty();
        e.rejected += !found.observation.ids.empty() && !kept;
        int misplaced_here = 0;
        double sum = 0;
        int n = 0;
        for (std::size_t i = 0; i < found.observation.ids.size(); ++i) {
          const int t = where[std::size_t(found.observation.ids[i])];
          if (t < 0) {
            ++e.foreign;
            continue;
          }
          const Eigen::Vector2d& true_uv = truth.corners[std::size_t(t)];
          const Eigen::Vector2d d = found.observation.corners[i] - true_uv;
          const double err = d.norm();
          Eigen::Vector3d ray;
          camera.unproject(true_uv, ray);
          const double angle = std::acos(std::clamp(ray.z(), -1.0, 1.0)) * 180 / M_PI;
          int bin = 0;
          while (bin + 1 < kNumBins && angle >= kAngleBins[bin + 1]) ++bin;
          const Eigen::Vector2d out = true_uv - centre;
          e.all.push_back(err);
          e.radial.push_back(out.norm() > 1 ? d.dot(out.normalized()) : 0.0);
          e.by_lens[lens_index].push_back(err);
          e.by_level[b].push_back(err);
          e.by_angle[std::size_t(bin)].push_back(err);
          ++e.found;
          const double ratio = check.ratios[i];
          if (err > 1.0) {
            ++e.misplaced;
            ++misplaced_here;
            e.kept_misplaced += kept;
            if (std::isfinite(ratio)) {
              ++e.misplaced_checked;
              e.misplaced_min_ratio = std::min(e.misplaced_min_ratio, ratio);
            } else {
              ++e.misplaced_unchecked;
            }
          } else if (err < 0.3 && std::isfinite(ratio)) {
            ++e.correct_checked;
            e.correct_max_ratio = std::max(e.correct_max_ratio, ratio);
          }
          sum += err;
          ++n;
        }
        e.rejected_misplaced += !kept && misplaced_here > 0;
        std::fprintf(stderr, " %d:%.3f", n, n ? sum / n : NAN);
      }
      std::fprintf(stderr, "\n");
    }
  }
}

std::string target_table(const fishproj::CalibrationTarget& target,
                         const std::vector<TargetOption>& options,
                         const std::vector<TargetErrors>& errors, int images, int views) {
  std::ostringstream t;
  t << "Corner error (px, distance to the true corner) of every identified corner of the "
    << target.describe() << " over " << images << " rendered images: " << std::size(kTargetLenses)
    << " lenses x " << views << " poses (half of them partial, near or past the lens's rim) x "
    << std::size(kLevels) << " blur / noise levels.\n\n";
  t << "| option | corners found | mean | median | 95 % | > 1 px | radial bias | DS 1024 | "
       "KB4 1024 | DS 1920x1200 | < 30 deg | 30-60 | 60-80 | > 80 deg | sharp | soft | "
       "blurred | ms / image |\n";
  t << "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
       "---:|\n";
  for (std::size_t k = 0; k < options.size(); ++k) {
    const TargetErrors& e = errors[k];
    t << "| " << options[k].label << " | " << e.found << "/" << e.truth << " | "
      << cell(mean(e.all)) << " | " << cell(quantile(e.all, 0.5)) << " | "
      << cell(quantile(e.all, 0.95)) << " | " << e.misplaced << " | " << cell(mean(e.radial), 4)
      << " |";
    for (const auto& v : e.by_lens) t << " " << cell(mean(v)) << " |";
    for (const auto& v : e.by_angle) t << " " << cell(mean(v)) << " |";
    for (const auto& v : e.by_level) t << " " << cell(mean(v)) << " |";
    t << " " << cell(1000 * e.seconds / std::max(1, e.images), 0) << " |\n";
  }
  t << "\nCorners found: identified corners that are in the image and inside the lens's field of "
       "view, of all such corners (a corner whose tag or square is cut by the image border or "
       "the rim cannot be found). > 1 px: corners more than a pixel from the truth. Radial bias: "
       "the mean error along the direction away from the principal point.\n\n";
  t << "The grid check (fishproj::check_grid, bound " << fishproj::kGridCheckBound
    << " of the pitch) on the same corners: the largest ratio of a corner within 0.3 px of the "
       "truth, the smallest of a corner more than 1 px off, the corners more than 1 px off that "
       "it could not check (too few identified neighbours), and the views it rejects.\n\n";
  t << "| option | correct corners checked | largest ratio | misplaced checked | smallest ratio "
       "| misplaced not checked | views rejected | of them with a misplaced corner | misplaced "
       "corners in the views kept |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (std::size_t k = 0; k < options.size(); ++k) {
    const TargetErrors& e = errors[k];
    t << "| " << options[k].label << " | " << e.correct_checked << " | "
      << cell(e.correct_max_ratio) << " | " << e.misplaced_checked << " | "
      << (e.misplaced_checked ? cell(e.misplaced_min_ratio) : std::string("-")) << " | "
      << e.misplaced_unchecked << " | " << e.rejected << "/" << e.detections << " | "
      << e.rejected_misplaced << " | " << e.kept_misplaced << " |\n";
  }
  return t.str();
}

/// The AprilGrid and ChArUco measurement: one table each.
std::string measure_targets(int views, std::vector<TargetOption>& all_options,
                            std::vector<TargetErrors>& all_errors) {
  const std::vector<fishproj::CalibrationTarget> targets = {
      fishproj::CalibrationTarget::aprilgrid(6, 6, 0.04, 0.3),
      fishproj::CalibrationTarget::charuco(6, 8, 0.04, 0.03, "DICT_5X5_100")};
  std::string tables;
  for (std::size_t t = 0; t < targets.size(); ++t) {
    const auto options = target_options(targets[t].type);
    std::vector<TargetErrors> errors(options.size());
    int images = 0;
    for (std::size_t l = 0; l < std::size(kTargetLenses); ++l) {
      const std::uint32_t seed = std::uint32_t(31 + 10 * t + l);
      if (kTargetLenses[l].kb4) {
        const fe::Kb4Lens& lens = fe::kb4_lens(kTargetLenses[l].name);
        measure_target_lens(lens.camera(), lens.width, lens.height, lens.approx_fov_deg, l,
                            targets[t], options, views, seed, errors, images);
      } else {
        const fe::Lens& lens = fe::lens(kTargetLenses[l].name);
        measure_target_lens(lens.camera(), lens.width, lens.height, lens.approx_fov_deg, l,
                            targets[t], options, views, seed, errors, images);
      }
    }
    tables += target_table(targets[t], options, errors, images, views) + "\n";
    for (std::size_t k = 0; k < options.size(); ++k) {
      all_options.push_back(options[k]);
      all_options.back().label = std::string(targets[t].type_name()) + ": " + options[k].label;
      all_errors.push_back(errors[k]);
    }
  }
  return tables;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Chessboard corner detection options against rendered boards of known truth"};
  int views = 4;
  std::string table_path, plot_path;
  app.add_option("--views", views, "board images per lens and blur level")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app.add_option("--table", table_path, "Markdown file to write the table to");
  app.add_option("--plot", plot_path, "PNG to draw the error distributions in");
  bool targets = false;
  app.add_flag("--targets", targets,
               "measure AprilGrid and ChArUco corners (every identified corner, partial views "
               "near the rim) instead of the chessboard's");
  FISHPROJ_CLI_PARSE(app, argc, argv);

  try {
    if (targets) {
      std::vector<TargetOption> options;
      std::vector<TargetErrors> errors;
      const std::string tables = measure_targets(views, options, errors);
      std::printf("%s", tables.c_str());
      if (!table_path.empty()) {
        std::ofstream f(table_path);
        f << tables;
        if (!f) throw std::runtime_error(table_path + ": cannot write the table");
      }
      if (!plot_path.empty()) draw_plot(plot_path, options, errors);
      return 0;
    }
    const fe::Board board{6, 9, 0.04};
    const std::vector<Option> options = measured_options();
    std::vector<Errors> errors(options.size());
    int image_count = 0;
    for (std::size_t l = 0; l < std::size(kLensNames); ++l) {
      const fe::Lens& lens = fe::lens(kLensNames[l]);
      const auto camera = lens.camera();
      fe::PoseSampling sampling;  // as the calibration demo and tests draw them
      // Fewer of the large images, which take seconds each to render and search.
      sampling.num_views = lens.width > 1000 ? std::max(1, views / 2) : views;
      sampling.max_angle_deg = lens.approx_fov_deg / 2;
      sampling.oblique_share = 0.5;  // many corners far off the axis
      sampling.outline_squares = 2.2;
      sampling.margin_px = 3;
      sampling.min_size_deg = 70;
      sampling.max_size_deg = 110;
      sampling.seed = std::uint32_t(21 + l);
      const auto poses = fe::random_board_poses(camera, lens.width, lens.height, board, sampling);
      std::mt19937 rng(0);
      for (std::size_t v = 0; v < poses.size(); ++v) {
        const auto truth = fe::project_corners(camera, board, poses[v], 0.0, rng);
        for (std::size_t b = 0; b < std::size(kLevels); ++b) {
          fe::RenderOptions ro;
          ro.max_angle_deg = lens.approx_fov_deg / 2;
          ro.blur_sigma = kLevels[b].blur;
          ro.noise_sigma = kLevels[b].noise;
          ro.seed = std::uint32_t(1000 * l + 10 * v + b);
          const cv::Mat image =
              fe::render_board(camera, lens.width, lens.height, board, poses[v], ro);
          ++image_count;
          std::fprintf(stderr, "%s %dx%d view %zu, %s:", lens.name, lens.width, lens.height, v,
                       kLevels[b].label);
          std::string last_detector;
          std::vector<cv::Point2f> detected;
          bool detected_ok = false;
          double detect_seconds = 0;
          for (std::size_t k = 0; k < options.size(); ++k) {
            if (options[k].detector != last_detector) {
              last_detector = options[k].detector;
              const auto t0 = std::chrono::steady_clock::now();
              detected_ok = fe::detail::run_corner_detector(image, board, last_detector, detected);
              detect_seconds =
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            }
            std::vector<cv::Point2f> refined = detected;
            const auto t0 = std::chrono::steady_clock::now();
            if (detected_ok && options[k].window != 0)
              fe::refine_corners(image, board, options[k].window, refined);
            errors[k].seconds +=
                detect_seconds +
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            ++errors[k].boards;
            std::vector<Eigen::Vector2d> found;
            if (detected_ok)
              for (const auto& p : refined) found.emplace_back(p.x, p.y);
            errors[k].per_image.push_back(NAN);
            if (found.size() != truth.size()) {
              std::fprintf(stderr, " -");
              continue;
            }
            ++errors[k].found;
            // The detector's order or its 180 degree turn, whichever fits.
            double forward = 0, backward = 0;
            for (std::size_t i = 0; i < found.size(); ++i) {
              forward += (found[i] - truth[i]).norm();
              backward += (found[i] - truth[truth.size() - 1 - i]).norm();
            }
            const bool turned = backward < forward;
            double sum = 0;
            for (std::size_t i = 0; i < found.size(); ++i) {
              const Eigen::Vector2d& t = truth[turned ? truth.size() - 1 - i : i];
              const Eigen::Vector2d d = found[i] - t;
              const double e = d.norm();
              Eigen::Vector3d ray;
              camera.unproject(t, ray);
              const double angle = std::acos(std::clamp(ray.z(), -1.0, 1.0)) * 180 / M_PI;
              int bin = 0;
              while (bin + 1 < kNumBins && angle >= kAngleBins[bin + 1]) ++bin;
              const Eigen::Vector2d out = t - Eigen::Vector2d(lens.ds[2], lens.ds[3]);
              errors[k].all.push_back(e);
              errors[k].radial.push_back(out.norm() > 1 ? d.dot(out.normalized()) : 0.0);
              errors[k].by_lens[l].push_back(e);
              errors[k].by_level[b].push_back(e);
              errors[k].by_angle[std::size_t(bin)].push_back(e);
              sum += e;
            }
            errors[k].per_image.back() = sum / double(found.size());
            std::fprintf(stderr, " %.3f", sum / double(found.size()));
          }
          std::fprintf(stderr, "\n");
        }
      }
    }

    std::ostringstream t;
    t << "Corner error (px, distance to the true corner) over " << image_count << " rendered "
      << board.rows << "x" << board.cols << " board images: " << std::size(kLensNames)
      << " lenses x " << views << " poses (half as many at 1920x1200 and 2448x2048) x "
      << std::size(kLevels) << " blur / noise levels.\n\n";
    // The images where every option found the board: the options compared on equal terms.
    std::vector<double> common;
    for (std::size_t i = 0; i < errors[0].per_image.size(); ++i) {
      bool all = true;
      for (const auto& e : errors) all = all && std::isfinite(e.per_image[i]);
      common.push_back(all ? 1.0 : 0.0);
    }
    t << "| option | boards found | mean | median | 95 % | radial bias | mean, common boards | "
         "512x512 | 640x480 | 1920x1200 | 2448x2048 | < 30 deg | 30-60 | 60-80 | > 80 deg | "
         "sharp | soft | blurred | ms / image |\n";
    t << "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
         "---:|---:|\n";
    for (std::size_t k = 0; k < options.size(); ++k) {
      const Errors& e = errors[k];
      t << "| " << options[k].label << " | " << e.found << "/" << e.boards << " | "
        << cell(mean(e.all)) << " | " << cell(quantile(e.all, 0.5)) << " | "
        << cell(quantile(e.all, 0.95)) << " | " << cell(mean(e.radial), 4) << " |";
      std::vector<double> on_common;
      for (std::size_t i = 0; i < e.per_image.size(); ++i)
        if (common[i] > 0) on_common.push_back(e.per_image[i]);
      t << " " << cell(mean(on_common)) << " |";
      for (const auto& v : e.by_lens) t << " " << cell(mean(v)) << " |";
      for (const auto& v : e.by_angle) t << " " << cell(mean(v)) << " |";
      for (const auto& v : e.by_level) t << " " << cell(mean(v)) << " |";
      t << " " << cell(1000 * e.seconds / std::max(1, e.boards), 0) << " |\n";
    }
    t << "\nColumns after the 95th percentile: mean error. Radial bias: the mean error along the "
         "direction away from the principal point (negative: towards the centre). Common "
         "boards: the images in which every option found the board.\n";
    std::printf("%s", t.str().c_str());
    if (!table_path.empty()) {
      std::ofstream f(table_path);
      f << t.str();
      if (!f) throw std::runtime_error(table_path + ": cannot write the table");
    }
    if (!plot_path.empty()) draw_plot(plot_path, options, errors);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fishproj_corners: %s\n", e.what());
    return 1;
  }
}
