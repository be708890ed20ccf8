// fishproj_study: the paper's comparison of crop projections, on synthetic people.
//
// Procedural H36M skeletons are placed around an embedded fisheye lens in the paper's camera
// set-ups (skeleton.hpp); each person's box is the tight box of its projected joints plus a
// margin. For every projection (PH, EF, DS, CC, EC) the crop camera of the box is built, and an
// oracle stands in for the crop network: it reports each joint's exact crop pixel and the exact
// pelvis-relative 3D pose, plus Gaussian noise in crop pixels (--noise-px) and in mm
// (--noise-mm), the same draws for every projection. The absolute pose is solved with the ray
// formulation, and the hybrid H(alpha_t) picks the PH or DS result by the box's MBBA. No image
// is warped: the oracle needs only the crop geometry.
//
//   fishproj_study [--scenes N] [--seed S] [--lens NAME] [--noise-px P] [--noise-mm M]
//                  [--json out.json] [--plots DIR]
// Defaults: 10000 scenes, seed 1, lens mv_2p4mp_195, 5 px and 50 mm of noise (roughly what a
// good crop network gets wrong), so that the projections' geometric differences show.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fishproj/fishproj.hpp>
#include <fishproj/pose/absolute_pose.hpp>
#include <fishproj/pose/extent.hpp>
#include <fishproj/pose/hybrid.hpp>
#include <fishproj/pose/metrics.hpp>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "cli.hpp"
#include "lenses.hpp"
#include "skeleton.hpp"

namespace {

using fishproj::Box;
using fishproj::Projection;
using fishproj::examples::h36m::kNumJoints;
using Joints = Eigen::Matrix<double, 3, kNumJoints>;
using Pixels = Eigen::Matrix<double, 2, kNumJoints>;
constexpr double kDeg = EIGEN_PI / 180.0;
constexpr double kWideDeg = 120.0;  ///< where the paper sees PH fall behind

struct Config {
  int scenes = 10000;
  std::uint64_t seed = 1;
  std::string lens = "mv_2p4mp_195";
  double noise_px = 5.0, noise_mm = 50.0, box_margin = 0.15;
  int crop_size = 256;
  int min_bin = 20;
  std::string json, plots;
};

/// One compared method: a projection, or a hybrid rule over the PH and DS results.
struct Method {
  explicit Method(std::string method_name) : name(std::move(method_name)) {}
  std::string name;
  fishproj::MetricAccumulator all;
  fishproj::MpjaBins bins;
  fishproj::MetricAccumulator wide;  ///< the scenes with MPJA >= kWideDeg
  int failed = 0;                    ///< scenes where the solver reported no pose (not scored)
  int reduced = 0;  ///< scenes whose box had to shrink for this model to see its side midpoints
};

/// What the study records of each scene besides the errors (for the figures).
struct SceneStats {
  double mpja_deg, comd_mm, mbba_deg;
};

/// A one-line progress bar on stderr when it is a terminal.
class Progress {
 public:
  explicit Progress(int total) : total_(total), tty_(isatty(STDERR_FILENO) != 0) {}
  void update(int done) {
    const int percent = total_ > 0 ? 100 * done / total_ : 100;
    if (!tty_ || percent == last_) return;
    last_ = percent;
    const int width = 40, filled = width * percent / 100;
    std::fprintf(stderr, "\r[%s%s] %3d%%  %d / %d scenes", std::string(filled, '#').c_str(),
                 std::string(width - filled, '.').c_str(), percent, done, total_);
    if (done == total_) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }

 private:
  int total_, last_ = -1;
  bool tty_;
};

/// The position of a projection in fishproj::kProjections (and in the study's methods).
std::size_t index_of(Projection p) {
  for (std::size_t i = 0; i < fishproj::kProjections.size(); ++i) {
    if (fishproj::kProjections[i] == p) return i;
  }
  throw std::logic_error("unknown projection");
}

/// The box scaled about its centre.
Box scaled(const Box& box, double s) {
  const Eigen::Vector2d c = box.center();
  return Box{c.x() - s * box.width / 2, c.y() - s * box.height / 2, s * box.width, s * box.height};
}

/// The box, shrunk about its centre until the lens can unproject all eight points that MBBA
/// uses (lenses whose image corners lie outside the model's domain). False if it never can.
template <class Camera>
bool fit_to_lens(const Camera& lens, Box& box) {
  for (int k = 0; k < 60; ++k, box = scaled(box, 0.95)) {
    bool ok = true;
    Eigen::Vector3d ray;
    for (const auto& uv : box.corners()) ok = ok && lens.unproject(uv, ray);
    for (const auto& uv : box.side_midpoints()) ok = ok && lens.unproject(uv, ray);
    if (ok) return true;
  }
  return false;
}

/// One projection on one scene: crop camera, oracle predictions, absolute pose, errors.
/// A box too wide for the model (a pinhole crop cannot see 180 degrees) is shrunk about its
/// centre until the model sees its side midpoints; joints the model cannot image then get
/// weight 0, as a network would have nothing to say about them.
struct Outcome {
  bool ok = false, reduced = false;
  fishproj::JointErrors<double> errors;
};
template <class Camera>
Outcome run(const Config& cfg, const Camera& lens, const Eigen::Vector2i& size, Box box,
            Projection projection, const Joints& gt, const Pixels& noise_px,
            const Joints& noise_mm) {
  Outcome out;
  fishproj::CropOptions options;
  options.width = options.height = cfg.crop_size;
  fishproj::CropCamera<double> crop;
  for (int k = 0;; ++k, box = scaled(box, 0.9)) {
    try {
      crop = fishproj::make_crop_camera(lens, size, box, projection, options);
      break;
    } catch (const std::invalid_argument&) {
      if (k == 40) return out;
      out.reduced = true;
    }
  }
  const Joints in_crop = crop.R_crop_cam * gt;
  Pixels uv;
  Eigen::Matrix<double, 1, kNumJoints> weights;
  for (int j = 0; j < kNumJoints; ++j) {
    Eigen::Vector2d q;
    const bool seen = crop.camera.project(in_crop.col(j), q) && q.allFinite();
    uv.col(j) = seen ? Eigen::Vector2d(q + cfg.noise_px * noise_px.col(j))
                     : Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
    weights(j) = seen ? 1.0 : 0.0;
  }
  const Joints offsets = (in_crop.colwise() - in_crop.col(0)) + cfg.noise_mm * noise_mm;
  const auto result = fishproj::solve_absolute_pose(crop, uv, offsets, weights);
  if (!result.ok()) return out;
  out.ok = true;
  out.errors = fishproj::sample_errors(result.joints, gt);
  return out;
}

// --- figures: PNG drawn with OpenCV at twice the size, then downsampled for smooth edges -----

struct Series {
  std::string name;
  cv::Scalar color;
  std::vector<double> x, y;
};

struct Figure {
  std::string title, subtitle, xlabel, ylabel;
  double x0, x1, y0, y1;
};

/// A "nice" tick step (1, 2 or 5 times a power of ten) for about `count` ticks over `range`.
double nice_step(double range, int count) {
  const double raw = range / count, p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0}) {
    if (m * p >= raw) return m * p;
  }
  return 10 * p;
}

class Canvas {
 public:
  static constexpr int kScale = 2, kW = 900 * kScale, kH = 540 * kScale;
  explicit Canvas(const Figure& f) : f_(f), img_(kH, kW, CV_8UC3, cv::Scalar(255, 255, 255)) {
    const double sx = nice_step(f.x1 - f.x0, 9), sy = nice_step(f.y1 - f.y0, 6);
    for (double x = std::ceil(f.x0 / sx) * sx; x <= f.x1 + 1e-9; x += sx) {
      cv::line(img_, to_px(x, f.y0), to_px(x, f.y1), cv::Scalar(232, 232, 232), kScale);
      text(number(x), to_px(x, f.y0) + cv::Point(0, 26 * kScale), 0.45, true);
    }
    for (double y = std::ceil(f.y0 / sy) * sy; y <= f.y1 + 1e-9; y += sy) {
      cv::line(img_, to_px(f.x0, y), to_px(f.x1, y), cv::Scalar(232, 232, 232), kScale);
      text(number(y), to_px(f.x0, y) + cv::Point(-10 * kScale, 6 * kScale), 0.45, false, true);
    }
    cv::rectangle(img_, to_px(f.x0, f.y1), to_px(f.x1, f.y0), cv::Scalar(60, 60, 60), kScale);
    const int centre = (kLeft + kW - kRight) / 2;
    text(f.title, cv::Point(centre, 30 * kScale), 0.65, true);
    text(f.subtitle, cv::Point(centre, 54 * kScale), 0.42, true, false, cv::Scalar(110, 110, 110));
    text(f.xlabel, cv::Point(centre, kH - 12 * kScale), 0.5, true);
    // The y label, written horizontally above the axis (OpenCV cannot rotate text).
    text(f.ylabel, cv::Point(kLeft - 60 * kScale, kTop - 12 * kScale), 0.5);
  }

  cv::Point to_px(double x, double y) const {
    const double u = kLeft + (x - f_.x0) / (f_.x1 - f_.x0) * (kW - kLeft - kRight);
    const double v = kH - kBottom - (y - f_.y0) / (f_.y1 - f_.y0) * (kH - kTop - kBottom);
    return cv::Point(int(std::lround(u)), int(std::lround(v)));
  }

  void lines(const std::vector<Series>& series) {
    for (std::size_t s = 0; s < series.size(); ++s) {
      const Series& d = series[s];
      for (std::size_t i = 0; i + 1 < d.x.size(); ++i) {
        cv::line(img_, to_px(d.x[i], d.y[i]), to_px(d.x[i + 1], d.y[i + 1]), d.color, 3 * kScale,
                 cv::LINE_AA);
      }
      for (std::size_t i = 0; i < d.x.size(); ++i) marker(to_px(d.x[i], d.y[i]), s, d.color);
    }
    legend(series);
  }

  void dots(const std::vector<double>& x, const std::vector<double>& y, cv::Scalar color) {
    for (std::size_t i = 0; i < x.size(); ++i) {
      cv::circle(img_, to_px(x[i], y[i]), 2 * kScale, color, cv::FILLED, cv::LINE_AA);
    }
  }

  void bars(const std::vector<double>& lo, const std::vector<double>& count, cv::Scalar color,
            double width) {
    for (std::size_t i = 0; i < lo.size(); ++i) {
      cv::rectangle(img_, to_px(lo[i] + 0.08 * width, count[i]), to_px(lo[i] + 0.92 * width, f_.y0),
                    color, cv::FILLED);
    }
  }

  void legend(const std::vector<Series>& series) {
    int text_width = 0;
    for (const Series& d : series) {
      int baseline = 0;
      text_width = std::max(
          text_width,
          cv::getTextSize(d.name, cv::FONT_HERSHEY_SIMPLEX, 0.5 * kScale, kScale, &baseline).width);
    }
    const int row = 26 * kScale, width = text_width + 74 * kScale;
    const int height = row * int(series.size()) + 12 * kScale, gap = 10 * kScale;
    // The corner of the plot whose box covers the fewest data points.
    cv::Rect box;
    std::size_t fewest = std::numeric_limits<std::size_t>::max();
    for (const cv::Point corner :
         {cv::Point(kW - kRight - gap - width, kTop + gap),
          cv::Point(kW - kRight - gap - width, kH - kBottom - gap - height),
          cv::Point(kLeft + gap, kTop + gap),
          cv::Point(kLeft + gap, kH - kBottom - gap - height)}) {
      const cv::Rect candidate(corner, cv::Size(width, height));
      std::size_t covered = 0;
      for (const Series& d : series) {
        for (std::size_t i = 0; i < d.x.size(); ++i)
          covered += candidate.contains(to_px(d.x[i], d.y[i]));
      }
      if (covered < fewest) fewest = covered, box = candidate;
    }
    cv::rectangle(img_, box, cv::Scalar(255, 255, 255), cv::FILLED);
    cv::rectangle(img_, box, cv::Scalar(200, 200, 200), kScale);
    const int x = box.x + 10 * kScale;
    int y = box.y + 19 * kScale;
    for (std::size_t s = 0; s < series.size(); ++s, y += row) {
      cv::line(img_, cv::Point(x, y), cv::Point(x + 34 * kScale, y), series[s].color, 3 * kScale,
               cv::LINE_AA);
      marker(cv::Point(x + 17 * kScale, y), s, series[s].color);
      text(series[s].name, cv::Point(x + 44 * kScale, y + 6 * kScale), 0.5);
    }
  }

  void save(const std::string& path) const {
    cv::Mat small;
    cv::resize(img_, small, cv::Size(kW / kScale, kH / kScale), 0, 0, cv::INTER_AREA);
    if (!cv::imwrite(path, small, {cv::IMWRITE_PNG_COMPRESSION, 9})) {
      throw std::runtime_error("cannot write " + path);
    }
  }

 private:
  static constexpr int kLeft = 80 * kScale, kRight = 24 * kScale, kTop = 92 * kScale,
                       kBottom = 62 * kScale;

  static std::string number(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", std::abs(v) < 1e-9 ? 0.0 : v);
    return buf;
  }

  void text(const std::string& s, cv::Point at, double size, bool centred = false,
            bool right = false, cv::Scalar color = cv::Scalar(30, 30, 30)) {
    const double scale = size * kScale;
    const int thickness = kScale;
    int baseline = 0;
    const cv::Size extent =
        cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &baseline);
    if (centred) at.x -= extent.width / 2;
    if (right) at.x -= extent.width;
    cv::putText(img_, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, color, thickness, cv::LINE_AA);
  }

  /// Marker shape by series index, so that series stay apart in grey scale too.
  void marker(cv::Point p, std::size_t index, cv::Scalar color) {
    const int r = 6 * kScale;
    switch (index % 5) {
      case 0:
        cv::circle(img_, p, r, color, cv::FILLED, cv::LINE_AA);
        break;
      case 1:
        cv::rectangle(img_, p - cv::Point(r, r), p + cv::Point(r, r), color, cv::FILLED);
        break;
      case 2: {
        const std::vector<cv::Point> tri{p + cv::Point(0, -r), p + cv::Point(r, r),
                                         p + cv::Point(-r, r)};
        cv::fillConvexPoly(img_, tri, color, cv::LINE_AA);
        break;
      }
      case 4:
        cv::circle(img_, p, r, cv::Scalar(255, 255, 255), cv::FILLED, cv::LINE_AA);
        cv::circle(img_, p, r, color, 2 * kScale, cv::LINE_AA);
        break;
      default: {
        const std::vector<cv::Point> diamond{p + cv::Point(0, -r), p + cv::Point(r, 0),
                                             p + cv::Point(0, r), p + cv::Point(-r, 0)};
        cv::fillConvexPoly(img_, diamond, color, cv::LINE_AA);
      }
    }
  }

  Figure f_;
  cv::Mat img_;
};

/// Colours (BGR) of the methods, in the order of the study's methods.
const std::vector<cv::Scalar> kColors{{180, 119, 31}, {14, 127, 255},  {44, 160, 44},
                                      {40, 39, 214},  {189, 103, 148}, {30, 30, 30},
                                      {140, 140, 140}};

double metric_of(const fishproj::MetricSummary& s, const std::string& metric) {
  if (metric == "mpjpe") return s.mpjpe;
  if (metric == "a_mpjpe") return s.a_mpjpe;
  if (metric == "pck150") return s.pck;
  return s.a_pck;
}

void write_figures(const Config& cfg, const std::vector<Method>& methods,
                   const std::vector<SceneStats>& scenes) {
  std::filesystem::create_directories(cfg.plots);
  char note[256];
  std::snprintf(note, sizeof note,
                "%zu synthetic scenes, lens %s, noise %g px / %g mm, seed %llu; bins of 10 deg "
                "with >= %d scenes",
                scenes.size(), cfg.lens.c_str(), cfg.noise_px, cfg.noise_mm,
                static_cast<unsigned long long>(cfg.seed), cfg.min_bin);
  struct Panel {
    std::string metric, label, file;
    std::vector<std::size_t> methods;
  };
  const std::vector<Panel> panels{
      {"mpjpe", "MPJPE [mm]", "mpjpe_vs_mpja", {0, 1, 2, 3, 4}},
      {"a_mpjpe", "A-MPJPE [mm]", "a_mpjpe_vs_mpja", {0, 1, 2, 3, 4}},
      {"pck150", "PCK150 [%]", "pck150_vs_mpja", {0, 1, 2, 3, 4}},
      {"a_pck150", "A-PCK150 [%]", "a_pck150_vs_mpja", {0, 1, 2, 3, 4}},
      {"mpjpe", "MPJPE [mm]", "mpjpe_hybrid_vs_mpja", {0, 2, 5, 6}},
  };
  for (const Panel& panel : panels) {
    std::vector<Series> series;
    double lo = 1e300, hi = -1e300, xmax = 0;
    for (std::size_t m : panel.methods) {
      Series s{methods[m].name, kColors[m], {}, {}};
      for (const auto& bin : methods[m].bins.bins()) {
        if (int(bin.summary.num_samples) < cfg.min_bin) continue;
        s.x.push_back((bin.lo_deg + bin.hi_deg) / 2);
        s.y.push_back(metric_of(bin.summary, panel.metric));
        lo = std::min(lo, s.y.back());
        hi = std::max(hi, s.y.back());
        xmax = std::max(xmax, bin.hi_deg);
      }
      series.push_back(s);
    }
    if (lo > hi) continue;
    const double pad = 0.08 * (hi - lo) + 1e-6;
    Canvas c({panel.label + " vs MPJA", note, "MPJA [deg]", panel.label, 0, std::max(xmax, 10.0),
              std::max(0.0, lo - pad), hi + pad});
    c.lines(series);
    c.save(cfg.plots + "/" + panel.file + ".png");
  }
  // CoMD against MPJA: every scene, and the mean per 10-degree bin.
  std::vector<double> x, y;
  std::map<int, std::pair<double, int>> mean;
  double ymax = 0, xmax = 0;
  for (const SceneStats& s : scenes) {
    x.push_back(s.mpja_deg);
    y.push_back(s.comd_mm);
    ymax = std::max(ymax, s.comd_mm);
    xmax = std::max(xmax, s.mpja_deg);
    auto& [sum, n] = mean[int(s.mpja_deg / 10)];
    sum += s.comd_mm;
    ++n;
  }
  Series m{"mean per 10 deg bin", cv::Scalar(40, 39, 214), {}, {}};
  for (const auto& [bin, value] : mean) {
    m.x.push_back(10 * bin + 5);
    m.y.push_back(value.first / value.second);
  }
  Canvas comd({"CoMD vs MPJA", note, "MPJA [deg]", "CoMD [mm]", 0, 10 * std::ceil(xmax / 10), 0,
               ymax * 1.05});
  comd.dots(x, y, cv::Scalar(220, 190, 150));
  comd.lines({m});
  comd.save(cfg.plots + "/comd_vs_mpja.png");
  // MPJA histogram.
  std::vector<double> lo, count;
  double cmax = 0;
  for (const auto& [bin, value] : mean) {
    lo.push_back(10.0 * bin);
    count.push_back(value.second);
    cmax = std::max(cmax, double(value.second));
  }
  Canvas hist({"MPJA histogram", note, "MPJA [deg]", "scenes", 0, 10 * std::ceil(xmax / 10), 0,
               cmax * 1.08});
  hist.bars(lo, count, cv::Scalar(180, 119, 31), 10);
  hist.save(cfg.plots + "/mpja_histogram.png");
}

nlohmann::json summary_json(const fishproj::MetricSummary& s) {
  return {{"n", s.num_samples}, {"mpjpe", s.mpjpe},    {"a_mpjpe", s.a_mpjpe},
          {"pck150", s.pck},    {"a_pck150", s.a_pck}, {"pa_mpjpe", s.pa_mpjpe},
          {"auc", s.auc},       {"a_auc", s.a_auc}};
}

}  // namespace

int main(int argc, char** argv) {
  Config cfg;
  CLI::App app{"Compare the crop projections (PH, EF, DS, CC, EC, hybrid) on synthetic people"};
  app.add_option("--scenes", cfg.scenes, "number of scenes")
      ->check(CLI::Range(1, 100000000))
      ->capture_default_str();
  app.add_option("--seed", cfg.seed, "random seed")->capture_default_str();
  app.add_option("--lens", cfg.lens, "embedded lens")->capture_default_str();
  app.add_option("--noise-px", cfg.noise_px, "2D noise sigma in crop pixels")
      ->check(fishproj::examples::finite_non_negative())
      ->capture_default_str();
  app.add_option("--noise-mm", cfg.noise_mm, "3D noise sigma in mm per axis")
      ->check(fishproj::examples::finite_non_negative())
      ->capture_default_str();
  app.add_option("--box-margin", cfg.box_margin, "box margin, share of the tight box per side")
      ->check(CLI::Range(0.0, 2.0))
      ->capture_default_str();
  app.add_option("--crop-size", cfg.crop_size, "crop side in pixels")
      ->check(CLI::Range(16, 4096))
      ->capture_default_str();
  app.add_option("--json", cfg.json, "write the results as JSON");
  app.add_option("--plots", cfg.plots, "write the figures (PNG) into this directory");
  CLI11_PARSE(app, argc, argv);

  try {
    const auto& lens_info = fishproj::examples::lens(cfg.lens);
    const auto lens = lens_info.camera();
    const Eigen::Vector2i size(lens_info.width, lens_info.height);
    std::vector<Method> methods;
    for (Projection p : fishproj::kProjections) methods.emplace_back(std::string(short_name(p)));
    const std::vector<fishproj::HybridRule> rules{fishproj::HybridRule::degrees(110),
                                                  fishproj::HybridRule::degrees(135)};
    for (const auto& rule : rules) methods.emplace_back(fishproj::hybrid_name(rule));

    std::mt19937_64 rng(cfg.seed);
    std::normal_distribution<double> normal(0, 1);
    std::vector<SceneStats> scenes;
    int boxes_fitted = 0;
    Progress progress(cfg.scenes);
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < cfg.scenes; ++i) {
      const auto scene = fishproj::examples::random_scene(lens, size, rng);
      Box box = fishproj::examples::person_box(scene.uv, cfg.box_margin, size);
      const Box tight = box;
      if (!fit_to_lens(lens, box)) continue;
      boxes_fitted += box.width != tight.width;
      Pixels noise_px;
      Joints noise_mm;
      for (int k = 0; k < noise_px.size(); ++k) noise_px(k) = normal(rng);
      for (int k = 0; k < noise_mm.size(); ++k) noise_mm(k) = normal(rng);
      const SceneStats stats{fishproj::mpja(scene.joints_cam) / kDeg,
                             fishproj::comd(scene.joints_cam), fishproj::mbba(lens, box) / kDeg};
      scenes.push_back(stats);
      std::vector<Outcome> outcomes;
      for (Projection p : fishproj::kProjections) {
        outcomes.push_back(run(cfg, lens, size, box, p, scene.joints_cam, noise_px, noise_mm));
      }
      for (std::size_t r = 0; r < rules.size(); ++r) {
        outcomes.push_back(outcomes[index_of(rules[r].choose(stats.mbba_deg * kDeg))]);
      }
      for (std::size_t m = 0; m < methods.size(); ++m) {
        methods[m].reduced += outcomes[m].reduced;
        if (!outcomes[m].ok) {
          ++methods[m].failed;
          continue;
        }
        methods[m].all.add(outcomes[m].errors);
        methods[m].bins.add(stats.mpja_deg * kDeg, outcomes[m].errors);
        if (stats.mpja_deg >= kWideDeg) methods[m].wide.add(outcomes[m].errors);
      }
      progress.update(i + 1);
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    std::printf(
        "fishproj_study: %zu scenes (seed %llu), lens %s (%dx%d), noise %.3g px (in %d px crops) "
        "and %.3g mm, box margin %.2f; %.1f s\n",
        scenes.size(), static_cast<unsigned long long>(cfg.seed), cfg.lens.c_str(), size.x(),
        size.y(), cfg.noise_px, cfg.crop_size, cfg.noise_mm, cfg.box_margin, seconds);
    const auto table = [&](const char* title, auto summary_of) {
      std::printf(
          "\n%s\n\n| Projection | MPJPE [mm] | A-MPJPE [mm] | PCK150 [%%] | A-PCK150 [%%] "
          "| n |\n|---|---|---|---|---|---|\n",
          title);
      for (const Method& m : methods) {
        const fishproj::MetricSummary s = summary_of(m);
        std::printf("| %s | %.1f | %.1f | %.1f | %.1f | %zu |\n", m.name.c_str(), s.mpjpe,
                    s.a_mpjpe, s.pck, s.a_pck, s.num_samples);
      }
    };
    table("All scenes", [](const Method& m) { return m.all.summary(); });
    table("Scenes with MPJA >= 120 deg", [](const Method& m) { return m.wide.summary(); });
    std::printf("\nBoxes shrunk to the lens domain: %d;", boxes_fitted);
    std::printf(" boxes shrunk for PH / CC to see the side midpoints: %d / %d\n",
                methods[0].reduced, methods[3].reduced);
    for (const Method& m : methods) {
      if (m.failed)
        std::printf("%s: no pose in %d scenes (not scored)\n", m.name.c_str(), m.failed);
    }

    if (!cfg.json.empty()) {
      nlohmann::json out;
      out["config"] = {{"scenes", scenes.size()},    {"seed", cfg.seed},
                       {"lens", cfg.lens},           {"noise_px", cfg.noise_px},
                       {"noise_mm", cfg.noise_mm},   {"box_margin", cfg.box_margin},
                       {"crop_size", cfg.crop_size}, {"units", "mm and percent"}};
      for (const Method& m : methods) {
        nlohmann::json j = summary_json(m.all.summary());
        j["mpja_ge_120"] = summary_json(m.wide.summary());
        j["failed"] = m.failed;
        j["boxes_reduced"] = m.reduced;
        j["bins"] = nlohmann::json::array();
        for (const auto& bin : m.bins.bins()) {
          nlohmann::json b = summary_json(bin.summary);
          b["mpja_lo"] = bin.lo_deg;
          b["mpja_hi"] = bin.hi_deg;
          j["bins"].push_back(b);
        }
        out["projections"][m.name] = j;
      }
      std::ofstream(cfg.json) << out.dump(2) << "\n";
    }
    if (!cfg.plots.empty()) write_figures(cfg, methods, scenes);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fishproj_study: %s\n", e.what());
    return 1;
  }
  return 0;
}
