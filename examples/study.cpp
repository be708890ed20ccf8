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
//                  [--json out.json]
// Defaults: 10000 scenes, seed 1, lens mv_2p4mp_195, 5 px and 50 mm of noise (roughly what a
// good crop network gets wrong), so that the projections' geometric differences show.
// The figures are drawn from the JSON by examples/python/plots.py (matplotlib).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fishproj/fishproj.hpp>
#include <fishproj/pose/absolute_pose.hpp>
#include <fishproj/pose/extent.hpp>
#include <fishproj/pose/hybrid.hpp>
#include <fishproj/pose/metrics.hpp>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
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
  std::string json;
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
  FISHPROJ_CLI_PARSE(app, argc, argv);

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
      out["config"] = {
          {"scenes", scenes.size()},    {"seed", cfg.seed},         {"lens", cfg.lens},
          {"noise_px", cfg.noise_px},   {"noise_mm", cfg.noise_mm}, {"box_margin", cfg.box_margin},
          {"crop_size", cfg.crop_size}, {"min_bin", cfg.min_bin},   {"units", "mm and percent"}};
      // Per scene, for the figures (CoMD against MPJA, the MPJA histogram).
      nlohmann::json mpja = nlohmann::json::array(), comd = nlohmann::json::array();
      for (const SceneStats& st : scenes) {
        mpja.push_back(st.mpja_deg);
        comd.push_back(st.comd_mm);
      }
      out["scenes"] = {{"mpja_deg", mpja}, {"comd_mm", comd}};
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
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fishproj_study: %s\n", e.what());
    return 1;
  }
  return 0;
}
