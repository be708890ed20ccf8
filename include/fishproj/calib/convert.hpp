// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Model-to-model conversion: the parameters of one camera model that best reproduce another
/// camera over its image, fitted with Ceres. Needs Ceres (CMake target fishproj::calib).
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include "fishproj/calib/detail/initialization.hpp"
#include "fishproj/camera/any_camera.hpp"

namespace fishproj {

/// Thrown by convert_camera() for unusable input: an unknown target model, an image size
/// below 2 x 2, options out of range (samples < 2, max_angle_deg outside (0, 180], band_deg
/// outside (0, 180], max_iterations < 1, NaN included), a source with no valid pixel,
/// initial_params of the wrong size or out of range, a target that can represent none of the
/// rays, or a solve that failed from every start.
class ConversionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ConversionOptions {
  /// Grid samples along the longer image side (the shorter side gets as many as keep the cells
  /// square); both image borders are sampled.
  int samples = 80;
  /// Only rays up to this angle off the optical axis are fitted (degrees): set it to half the
  /// lens's field of view so that the fit does not follow the source model beyond the lens.
  double max_angle_deg = 180;
  /// Keep the principal point at its starting value (without initial_params: the source's
  /// image of the optical axis).
  bool fix_principal_point = false;
  /// Starting target parameters (storage order); empty: found as described at convert_camera.
  Eigen::VectorXd initial_params;
  int max_iterations = 200;
  /// Width of the angle bands of ConversionResult::bands (degrees).
  double band_deg = 10;
};

/// Fit error over the rays from angle_min_deg (inclusive) to angle_max_deg off the axis.
struct ConversionBand {
  double angle_min_deg = 0;
  double angle_max_deg = 0;
  int samples = 0;
  double rms_px = 0;
  double max_px = 0;
};

struct ConversionResult {
  AnyCamera<double> camera;  ///< the fitted target camera
  double rms_px = 0;         ///< sqrt(mean |target(ray) - source pixel|^2) over the samples
  double max_px = 0;         ///< the largest of those errors
  /// Twice the largest angle off the optical axis among the fitted rays (degrees): the field
  /// of view over which rms_px and max_px hold.
  double fov_deg = 0;
  int samples = 0;  ///< grid pixels fitted
  /// Grid pixels the source unprojects but that were not fitted: beyond max_angle_deg, where
  /// the source does not round-trip, or rays the target model cannot represent (a pinhole
  /// target and rays at 90 degrees or more).
  int samples_dropped = 0;
  std::vector<ConversionBand> bands;  ///< the error by angle off the axis, band_deg wide
  bool converged = false;             ///< Ceres reported convergence
  std::string solver_report;          ///< Ceres's brief report
  /// What the user should know about this fit (see conversion_warnings()); empty when none.
  std::vector<std::string> warnings;
};

/// The RMS error (px) above which a conversion is reported as not reproducing its source.
inline constexpr double kConversionWarnRmsPx = 0.2;

/// \brief Fits the target model ModelT to a source camera of `width` x `height` pixels.
///
/// The source's image is sampled on a grid (pixel centres at integer coordinates, both borders
/// included); each pixel \f$\mathbf{u}_i\f$ the source unprojects to a ray
/// \f$\mathbf{r}_i\f$ that projects back to it (to 1e-6 px) and that lies within
/// max_angle_deg of the axis is kept. The target's parameters \f$\mathbf{k}\f$ minimise
/// \f[ \sum_i \lVert \pi_{target}(\mathbf{r}_i; \mathbf{k}) - \mathbf{u}_i \rVert^2 \f]
/// by Levenberg-Marquardt with the models' closed-form Jacobians, within the parameter ranges
/// (DS: \f$\xi \in [-1, 1]\f$, \f$\alpha \in [0, 1]\f$), rejecting any step after which the
/// target cannot project one of the rays. The error is in pixels of the common image.
///
/// Start (without initial_params): the principal point is the source's image of the optical
/// axis; the model-specific parameters start at a projection that covers the whole sphere
/// (DS \f$\xi = 0, \alpha = 0.5\f$, the stereographic projection; KB4 \f$k = 0\f$, the
/// equidistant one; the others have none) and, for DS, also at (0.3, 0.6), (-0.2, 0.6) and the
/// pinhole (0, 0), as DS has several local minima; fx and fy are then the linear least-squares
/// fit \f$f_x = \sum m_x (u - c_x) / \sum m_x^2\f$ of the target's unit-focal image
/// \f$\mathbf{m}\f$ of each ray. Among the starts that represent the most rays, the solution
/// with the lowest cost is returned.
///
/// Exact cases, where the fit ends at rounding level: a model into itself; EF into KB4
/// (k = 0); PH into DS (\f$\xi = \alpha = 0\f$). EF into DS is not exact: no DS has
/// \f$r = f\theta\f$, though over 180 degrees it comes within about 1e-3 px at f = 300 px.
///
/// \throws ConversionError on unusable input (see there).
template <template <class> class ModelT, class Source>
ConversionResult convert_camera(const Source& source, int width, int height,
                                const ConversionOptions& options = {});

/// The same with the target model chosen by name, as AnyCamera::from_name takes it ("ds",
/// "kb4", "equidistant", "pinhole", "cc", "ec").
template <class Source>
ConversionResult convert_camera(const Source& source, int width, int height,
                                std::string_view target_model,
                                const ConversionOptions& options = {});

/// The models convert_best() tries: those with a closed-form unprojection (all but KB4,
/// radtan and omni, whose unprojections are iterative).
inline constexpr std::string_view kClosedFormModels[] = {"ds",          "eucm",    "ucm", "fov",
                                                         "equidistant", "pinhole", "cc",  "ec"};

/// One model's fit in convert_best(): the result, or why there is none.
struct ModelFit {
  std::string model;
  std::optional<ConversionResult> result;
  std::string error;  ///< the ConversionError's message when there is no result
};

struct BestConversion {
  std::vector<ModelFit> fits;  ///< in kClosedFormModels order
  std::size_t best = 0;        ///< index into fits of the chosen one
};

/// \brief Fits every model of kClosedFormModels and picks the one with the lowest RMS error
/// among those that represent the most rays (a pinhole cannot take rays at 90 degrees or
/// more: it does not win by leaving them out). Ties go to the earlier model.
/// \throws ConversionError when no model can be fitted.
template <class Source>
BestConversion convert_best(const Source& source, int width, int height,
                            const ConversionOptions& options = {});

/// \brief The warnings of a conversion, as convert_camera() stores them in
/// ConversionResult::warnings:
///  - the RMS error is above `max_rms_px`: names the first angle band where it is, and the worst;
///  - the source is a polynomial model (KB4, radtan), valid only where it was calibrated, whose
///    radius grows faster toward the image's corner than any real lens's: the slope of its
///    distortion polynomial (d theta_d / d theta for KB4, d r_d / d r for radtan) at the widest
///    fitted angle is more than twice that at the centre, or not positive (the polynomial folds
///    back); the fit then follows the polynomial beyond the lens, and max_angle_deg should be
///    half the lens's field of view.
template <class Source>
std::vector<std::string> conversion_warnings(const Source& source, const ConversionResult& result,
                                             double max_rms_px = kConversionWarnRmsPx);

// ---------------------------------------------------------------------------------------------

namespace detail::convert {

/// One sample: pixel error of the target's image of a fixed ray, with the model's closed-form
/// d_uv_d_params. Returns false where the target cannot project the ray (Ceres then rejects
/// the step).
template <class Model>
class RayToPixelCost final : public ceres::SizedCostFunction<2, Model::kNumParams> {
 public:
  RayToPixelCost(const Eigen::Vector3d& ray, const Eigen::Vector2d& uv) : ray_(ray), uv_(uv) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Model camera{typename Model::Params(parameters[0])};
    Eigen::Vector2d uv;
    bool ok;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, Model::kNumParams, Eigen::RowMajor>> j(jacobians[0]);
      ok = camera.project(ray_, uv, nullptr, &j);
    } else {
      ok = camera.project(ray_, uv);
    }
    Eigen::Map<Eigen::Vector2d> r(residuals);
    r = uv - uv_;
    return ok && uv.allFinite();
  }

 private:
  Eigen::Vector3d ray_;
  Eigen::Vector2d uv_;
};

struct Sample {
  Eigen::Vector3d ray;
  Eigen::Vector2d uv;
  double angle_deg;
};

/// The model's unit-focal starting points (principal point at 0). DS has several local minima
/// in (f, xi, alpha) when fitted to another model: it starts from the stereographic projection
/// (xi = 0, alpha = 0.5, which projects every ray but the one straight behind), from two
/// points on either side of it, and from the pinhole (xi = alpha = 0) for narrow sources.
template <class Model>
std::vector<typename Model::Params> unit_starts() {
  const typename Model::Params p = Model().params();
  if constexpr (std::is_same_v<Model, DoubleSphere<double>>) {
    std::vector<typename Model::Params> starts;
    for (const auto& [xi, alpha] :
         {std::pair(0.0, 0.5), std::pair(0.3, 0.6), std::pair(-0.2, 0.6), std::pair(0.0, 0.0)}) {
      starts.push_back(p);
      starts.back()[4] = xi;
      starts.back()[5] = alpha;
    }
    return starts;
  }
  // The unified models: alpha = 0.5 (beta = 1) is the stereographic projection, as DS's start,
  // and alpha = 0 the pinhole, for narrow sources. Omni: xi = 1 is the stereographic projection
  // too (and xi = 0 the pinhole). FOV reaches every ray but the one straight behind with any w;
  // w = 1 is near the lenses' values (basalt's and Kalibr's FOV fisheyes have w of 0.9 to 1).
  if constexpr (std::is_same_v<Model, UnifiedCamera<double>> ||
                std::is_same_v<Model, ExtendedUnifiedCamera<double>> ||
                std::is_same_v<Model, Omnidirectional<double>>) {
    constexpr double wide = std::is_same_v<Model, Omnidirectional<double>> ? 1.0 : 0.5;
    std::vector<typename Model::Params> starts{p, p};
    starts[0][4] = wide;
    starts[1][4] = 0.0;
    return starts;
  }
  if constexpr (std::is_same_v<Model, FieldOfView<double>>) {
    typename Model::Params k = p;
    k[4] = 1.0;
    return {k};
  }
  return {p};
}

/// The parameter ranges of the fit beyond fx, fy > 0: {index, lower, upper} (an infinite bound
/// is not set). Those of calibration, CalibrationModelTraits<M>::bounds(), the model's own
/// params_valid() ranges; none for the models calibrate() does not take (CC, EC, whose only
/// parameters are the intrinsics).
template <template <class> class M>
auto calibration_bounds(const M<double>*) -> decltype(CalibrationModelTraits<M>::bounds()) {
  return CalibrationModelTraits<M>::bounds();
}
inline std::vector<std::array<double, 3>> calibration_bounds(const void*) { return {}; }

template <class Model>
std::vector<std::array<double, 3>> parameter_ranges() {
  return calibration_bounds(static_cast<const Model*>(nullptr));
}

template <class Source>
std::vector<Sample> sample_source(const Source& source, int width, int height,
                                  const ConversionOptions& o, int& dropped) {
  const double step = double(std::max(width, height) - 1) / double(o.samples - 1);
  const int nu = std::max(2, int(std::lround((width - 1) / step)) + 1);
  const int nv = std::max(2, int(std::lround((height - 1) / step)) + 1);
  std::vector<Sample> samples;
  for (int j = 0; j < nv; ++j) {
    for (int i = 0; i < nu; ++i) {
      const Eigen::Vector2d uv(double(width - 1) * i / (nu - 1), double(height - 1) * j / (nv - 1));
      Eigen::Vector3d ray;
      Eigen::Vector2d back;
      if (!source.unproject(uv, ray)) continue;
      const double angle = std::acos(std::clamp(ray.z(), -1.0, 1.0)) * 180 / double(EIGEN_PI);
      if (!source.project(ray, back) || (back - uv).norm() > 1e-6 || angle > o.max_angle_deg) {
        ++dropped;
        continue;
      }
      samples.push_back({ray, uv, angle});
    }
  }
  return samples;
}

inline void fill_errors(const std::vector<Sample>& samples, const std::vector<double>& errors,
                        const ConversionOptions& o, ConversionResult& r) {
  double sum = 0, max_angle = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    sum += errors[i] * errors[i];
    r.max_px = std::max(r.max_px, errors[i]);
    max_angle = std::max(max_angle, samples[i].angle_deg);
  }
  r.rms_px = std::sqrt(sum / double(samples.size()));
  r.fov_deg = 2 * max_angle;
  const double band = o.band_deg;
  r.bands.resize(std::size_t(std::floor(max_angle / band)) + 1);
  for (std::size_t b = 0; b < r.bands.size(); ++b) {
    r.bands[b].angle_min_deg = band * double(b);
    r.bands[b].angle_max_deg = band * double(b + 1);
  }
  for (std::size_t i = 0; i < samples.size(); ++i) {
    ConversionBand& b =
        r.bands[std::min(r.bands.size() - 1, std::size_t(std::floor(samples[i].angle_deg / band)))];
    ++b.samples;
    b.rms_px += errors[i] * errors[i];  // a sum of squares until the loop below
    b.max_px = std::max(b.max_px, errors[i]);
  }
  for (ConversionBand& b : r.bands) b.rms_px = b.samples ? std::sqrt(b.rms_px / b.samples) : 0;
}

/// Levenberg-Marquardt from k over the samples, within the parameter ranges.
template <class Model>
void solve(const std::vector<Sample>& samples, const ConversionOptions& o,
           typename Model::Params& k, ceres::Solver::Summary& summary) {
  ceres::Problem problem;
  for (const Sample& s : samples) {
    problem.AddResidualBlock(new RayToPixelCost<Model>(s.ray, s.uv), nullptr, k.data());
  }
  const double f_min = 1e-6 * std::max(k[0], k[1]);
  problem.SetParameterLowerBound(k.data(), 0, f_min);
  problem.SetParameterLowerBound(k.data(), 1, f_min);
  for (const auto& [index, lower, upper] : parameter_ranges<Model>()) {
    if (std::isfinite(lower)) problem.SetParameterLowerBound(k.data(), int(index), lower);
    if (std::isfinite(upper)) problem.SetParameterUpperBound(k.data(), int(index), upper);
  }
  if (o.fix_principal_point) {
    problem.SetManifold(k.data(), new ceres::SubsetManifold(Model::kNumParams, {2, 3}));
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = o.max_iterations;
  // A start that fails (a pinhole in convert_best(), say) is reported in the result, not logged.
  so.logging_type = ceres::SILENT;
  // Exact conversions (a model into itself, EF into KB4) should end at rounding level.
  so.function_tolerance = 1e-16;
  so.gradient_tolerance = 1e-16;
  so.parameter_tolerance = 1e-14;
  ceres::Solve(so, &problem, &summary);
}

template <class Model, class Source>
ConversionResult fit(const Source& source, int width, int height, const ConversionOptions& o) {
  using Params = typename Model::Params;
  const std::string who = std::string("fishproj::convert_camera to '") + Model::kName + "': ";
  if (width < 2 || height < 2) throw ConversionError(who + "image size below 2 x 2");
  if (o.samples < 2) throw ConversionError(who + "samples must be >= 2");
  if (!(o.max_angle_deg > 0 && o.max_angle_deg <= 180))
    throw ConversionError(who + "max_angle_deg must be in (0, 180]");
  if (!(o.band_deg > 0 && o.band_deg <= 180))
    throw ConversionError(who + "band_deg must be in (0, 180]");
  if (o.max_iterations < 1) throw ConversionError(who + "max_iterations must be >= 1");
  ConversionResult result;
  std::vector<Sample> all = sample_source(source, width, height, o, result.samples_dropped);
  if (all.empty()) throw ConversionError(who + "the source camera unprojects no pixel validly");

  // Starting points: the given one, or each unit start with the source's principal point and
  // the linear focal fit. Only those representing the most rays are solved from.
  std::vector<Params> starts;
  Eigen::Vector2d c(0.5 * (width - 1), 0.5 * (height - 1)), axis;
  if (source.project(Eigen::Vector3d(0, 0, 1), axis) && axis.allFinite()) c = axis;
  if (o.initial_params.size() > 0) {
    if (o.initial_params.size() != Model::kNumParams)
      throw ConversionError(who + "initial_params has the wrong size");
    starts.push_back(o.initial_params);
  } else {
    for (Params k : unit_starts<Model>()) {
      Eigen::Vector2d mm = Eigen::Vector2d::Zero(), mu = Eigen::Vector2d::Zero();
      for (const Sample& s : all) {
        Eigen::Vector2d m;
        if (!Model(k).project(s.ray, m) || !m.allFinite()) continue;
        mm += m.cwiseProduct(m);
        mu += m.cwiseProduct(s.uv - c);
      }
      if (!(mm.minCoeff() > 0)) continue;
      k[0] = mu[0] / mm[0];
      k[1] = mu[1] / mm[1];
      k[2] = c[0];
      k[3] = c[1];
      starts.push_back(k);
    }
  }
  std::vector<std::pair<Params, std::vector<Sample>>> candidates;
  std::size_t most = 0;
  for (const Params& k : starts) {
    if (!Model(k).params_valid()) continue;
    std::vector<Sample> kept;  // the rays this start represents
    for (const Sample& s : all) {
      Eigen::Vector2d uv;
      if (Model(k).project(s.ray, uv) && uv.allFinite()) kept.push_back(s);
    }
    most = std::max(most, kept.size());
    candidates.emplace_back(k, std::move(kept));
  }
  if (candidates.empty()) throw ConversionError(who + "no valid starting parameters");
  if (most == 0) throw ConversionError(who + "the target represents none of the rays");

  Params k;
  std::vector<Sample> samples;
  double best_cost = std::numeric_limits<double>::infinity();
  for (auto& [start, kept] : candidates) {
    if (kept.size() < most) continue;
    Params x = start;
    ceres::Solver::Summary summary;
    solve<Model>(kept, o, x, summary);
    if (summary.IsSolutionUsable() && summary.final_cost < best_cost) {
      best_cost = summary.final_cost;
      k = x;
      samples = kept;
      result.converged = summary.termination_type == ceres::CONVERGENCE;
      result.solver_report = summary.BriefReport();
    }
  }
  if (samples.empty()) throw ConversionError(who + "the solver failed from every start");
  result.samples_dropped += int(all.size() - samples.size());
  result.samples = int(samples.size());

  const Model target(k);
  std::vector<double> errors;
  for (const Sample& s : samples) {
    Eigen::Vector2d uv;
    const bool ok = target.project(s.ray, uv);  // true at every accepted step
    errors.push_back(ok ? (uv - s.uv).norm() : std::numeric_limits<double>::infinity());
  }
  fill_errors(samples, errors, o, result);
  result.camera = target;
  result.warnings = conversion_warnings(source, result);
  return result;
}

/// The slope of a polynomial model's distortion at `theta` off the axis relative to that at the
/// centre (1): d theta_d / d theta for KB4, d r_d / d r at r = tan(theta) for radtan; none for
/// the other models (and radtan at 90 degrees or more).
inline std::optional<double> polynomial_slope(const KannalaBrandt4<double>& c, double theta) {
  const auto& k = c.params();
  const double t2 = theta * theta;
  return 1 + t2 * (3 * k[4] + t2 * (5 * k[5] + t2 * (7 * k[6] + t2 * 9 * k[7])));
}
inline std::optional<double> polynomial_slope(const PinholeRadTan<double>& c, double theta) {
  if (!(theta < 0.5 * double(EIGEN_PI))) return std::nullopt;
  const auto& k = c.params();
  const double r2 = std::tan(theta) * std::tan(theta);
  return 1 + r2 * (3 * k[4] + r2 * (5 * k[5] + r2 * 7 * k[8]));
}
template <class Model>
std::optional<double> polynomial_slope(const Model&, double) {
  return std::nullopt;
}
inline std::optional<double> polynomial_slope(const AnyCamera<double>& c, double theta) {
  return std::visit([&](const auto& m) { return polynomial_slope(m, theta); }, c.variant());
}

inline std::string fixed(double v, int digits) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, v);
  return text;
}

}  // namespace detail::convert

template <class Source>
std::vector<std::string> conversion_warnings(const Source& source, const ConversionResult& r,
                                             double max_rms_px) {
  using detail::convert::fixed;
  std::vector<std::string> warnings;
  const std::string target(r.camera.name());
  if (r.rms_px > max_rms_px) {
    const ConversionBand* first = nullptr;
    const ConversionBand* worst = nullptr;
    for (const ConversionBand& b : r.bands) {
      if (b.samples == 0) continue;
      if (first == nullptr && b.rms_px > max_rms_px) first = &b;
      if (worst == nullptr || b.rms_px > worst->rms_px) worst = &b;
    }
    std::string w = "the " + target + " fit does not reproduce the source: RMS " +
                    fixed(r.rms_px, 3) + " px (max " + fixed(r.max_px, 3) + " px) over " +
                    fixed(r.fov_deg, 1) + " deg, above " + fixed(max_rms_px, 2) + " px";
    if (first != nullptr && worst != nullptr) {
      w += "; the error exceeds it from " + fixed(first->angle_min_deg, 0) + " deg off the axis (" +
           fixed(first->angle_min_deg, 0) + "-" + fixed(first->angle_max_deg, 0) + " deg: RMS " +
           fixed(first->rms_px, 3) + " px) and is largest at " + fixed(worst->angle_min_deg, 0) +
           "-" + fixed(worst->angle_max_deg, 0) + " deg (RMS " + fixed(worst->rms_px, 3) + " px)";
    }
    warnings.push_back(w);
  }
  const double widest = 0.5 * r.fov_deg * double(EIGEN_PI) / 180;
  if (const std::optional<double> slope = detail::convert::polynomial_slope(source, widest)) {
    if (!(*slope > 0 && *slope <= 2)) {
      warnings.push_back(
          "the source is a polynomial model, valid only where it was calibrated, and at " +
          fixed(0.5 * r.fov_deg, 1) + " deg off the axis (the widest fitted ray) its " +
          "distortion's slope is " + fixed(*slope, 2) + " times that at the centre" +
          (*slope > 0 ? " (no real lens's radius grows so fast toward the image corner)"
                      : " (the polynomial folds back there)") +
          ": the fit follows the polynomial beyond the lens; fit only up to half the lens's "
          "field of view (ConversionOptions::max_angle_deg, --max-angle)");
    }
  }
  return warnings;
}

template <class Source>
BestConversion convert_best(const Source& source, int width, int height,
                            const ConversionOptions& options) {
  BestConversion best;
  std::string errors;
  int most = -1;
  double lowest = std::numeric_limits<double>::infinity();
  for (std::string_view name : kClosedFormModels) {
    ModelFit fit{std::string(name), std::nullopt, ""};
    try {
      fit.result = convert_camera(source, width, height, name, options);
    } catch (const ConversionError& e) {
      fit.error = e.what();
      errors += "\n  " + fit.error;
    }
    best.fits.push_back(std::move(fit));
  }
  for (std::size_t i = 0; i < best.fits.size(); ++i) {
    const auto& r = best.fits[i].result;
    if (r && r->samples > most) most = r->samples;
  }
  if (most < 0) throw ConversionError("fishproj::convert_best: no model could be fitted:" + errors);
  for (std::size_t i = 0; i < best.fits.size(); ++i) {
    const auto& r = best.fits[i].result;
    if (r && r->samples == most && r->rms_px < lowest) {
      lowest = r->rms_px;
      best.best = i;
    }
  }
  return best;
}

namespace detail::convert {

template <class Source, std::size_t I = 0>
ConversionResult by_name(const Source& source, int width, int height, std::string_view name,
                         const ConversionOptions& o) {
  using Variant = AnyCamera<double>::Variant;
  if constexpr (I == std::variant_size_v<Variant>) {
    throw ConversionError("fishproj::convert_camera: unknown target model '" + std::string(name) +
                          "' (known: " + detail::any_camera_names<Variant>() + ")");
  } else {
    using Model = std::variant_alternative_t<I, Variant>;
    if (name == Model::kName) return fit<Model>(source, width, height, o);
    return by_name<Source, I + 1>(source, width, height, name, o);
  }
}

}  // namespace detail::convert

template <template <class> class ModelT, class Source>
ConversionResult convert_camera(const Source& source, int width, int height,
                                const ConversionOptions& options) {
  return detail::convert::fit<ModelT<double>>(source, width, height, options);
}

template <class Source>
ConversionResult convert_camera(const Source& source, int width, int height,
                                std::string_view target_model, const ConversionOptions& options) {
  return detail::convert::by_name(source, width, height, target_model, options);
}

}  // namespace fishproj
