// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Fixtures of the camera-model tests: the models under test with their parameter sets and
/// valid domains, seeded samplers over those domains, and the three independent ways to get a
/// Jacobian (the closed form under test, ceres::Jet autodiff, central differences).
#pragma once

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <fishproj/fishproj.hpp>
#include <initializer_list>
#include <limits>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "lenses.hpp"

namespace fishproj::test {

using Rng = std::mt19937_64;
constexpr double kPi = EIGEN_PI;
constexpr double kDeg = kPi / 180.0;
/// How far inside a domain boundary the "near the boundary" samples stay (rad). Central
/// differences need room for their stencil there, and the seam of the cylindrical models
/// (u jumps by 2 pi fx behind the camera) is no validity boundary a stencil could detect.
constexpr double kMargin = 1e-3;

/// Model<T> -> Model<U>.
template <class Model, class U>
struct Rebind;
template <template <class> class M, class T, class U>
struct Rebind<M<T>, U> {
  using type = M<U>;
};
template <class Model, class U>
using RebindT = typename Rebind<Model, U>::type;

/// The same camera with its parameters cast to U.
template <class U, class Model>
RebindT<Model, U> cast_model(const Model& model) {
  return RebindT<Model, U>(model.params().template cast<U>());
}

/// Every model of the library, in float and in double.
using AllModels =
    ::testing::Types<Pinhole<float>, Pinhole<double>, Equidistant<float>, Equidistant<double>,
                     DoubleSphere<float>, DoubleSphere<double>, CentralCylindrical<float>,
                     CentralCylindrical<double>, EquidistantCylindrical<float>,
                     EquidistantCylindrical<double>, KannalaBrandt4<float>, KannalaBrandt4<double>>;

/// Optical: the domain is the cone of rays less than max_angle() off +z.
/// Cylinder: every ray but the poles +-y; the seam phi = +-pi lies behind the camera.
enum class Shape { kOptical, kCylinder };

/// Where in its domain a sample is drawn: anywhere, or within 1 degree of the boundary.
enum class Band { kAll, kBoundary };

inline double uniform(Rng& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

/// A point uniform by area in the disk of radius r.
inline Eigen::Vector2d uniform_disk(Rng& rng, double r) {
  const double rho = r * std::sqrt(uniform(rng, 0.0, 1.0)), phi = uniform(rng, -kPi, kPi);
  return Eigen::Vector2d(rho * std::cos(phi), rho * std::sin(phi));
}

template <class Params>
Params make_params(std::initializer_list<double> values) {
  Params p;
  std::copy(values.begin(), values.end(), p.data());
  return p;
}

/// Samples of bounded unprojection domains stay this far inside (relative), so that rounding
/// the pixel to float cannot push it out.
constexpr double kInside = 1 - 1e-5;

/// Test data of one model (specialised for Model<double>): parameter sets, the shape of the
/// projection domain and a sampler of normalised image coordinates m = ((u-cx)/fx, (v-cy)/fy)
/// uniform over the unprojection domain (or a large part of it where it is unbounded).
template <class ModelD>
struct Spec;

template <>
struct Spec<Pinhole<double>> {
  using Params = Pinhole<double>::Params;
  static constexpr Shape kShape = Shape::kOptical;
  static std::vector<Params> param_sets() {
    return {make_params<Params>({500, 480, 320, 240}), make_params<Params>({1, 1, 0, 0})};
  }
  static double max_angle(const Params&) { return kPi / 2; }
  static Eigen::Vector2d sample_m(Rng& rng, const Params&) {
    return Eigen::Vector2d(uniform(rng, -4, 4), uniform(rng, -4, 4));
  }
};

template <>
struct Spec<Equidistant<double>> {
  using Params = Equidistant<double>::Params;
  static constexpr Shape kShape = Shape::kOptical;
  static std::vector<Params> param_sets() {
    return {make_params<Params>({300, 310, 640, 480}), make_params<Params>({1, 1, 0, 0})};
  }
  static double max_angle(const Params&) { return kPi; }
  static Eigen::Vector2d sample_m(Rng& rng, const Params&) {
    return uniform_disk(rng, kInside * kPi);
  }
};

template <>
struct Spec<DoubleSphere<double>> {
  using Params = DoubleSphere<double>::Params;
  static constexpr Shape kShape = Shape::kOptical;
  /// Two real lenses (alpha > 0.5, xi < 0) and one of each other sign combination.
  static std::vector<Params> param_sets() {
    return {examples::lens("mv_2p4mp_195").params(), examples::lens("dscamera_640").params(),
            make_params<Params>({400, 390, 500, 400, 0.5, 0.3}),
            make_params<Params>({300, 300, 500, 400, 0.8, 0.7}),
            make_params<Params>({300, 300, 500, 400, -0.5, 0.2})};
  }
  /// The rim of the projection domain as the DS paper (Usenko et al. 2018) and DESIGN.md state
  /// it, written out here rather than taken from the model's projection_bound():
  /// z > -w2 |p| with w1 = alpha / (1 - alpha) for alpha <= 0.5, else (1 - alpha) / alpha, and
  /// w2 = (w1 + xi) / sqrt(2 w1 xi + xi^2 + 1). (tests/test_camera_references.cpp compares it
  /// with the rim of the two-sphere construction.)
  static double max_angle(const Params& k) {
    const double xi = k[4], alpha = k[5];
    const double w1 = alpha <= 0.5 ? alpha / (1 - alpha) : (1 - alpha) / alpha;
    return std::acos(-(w1 + xi) / std::sqrt(2 * w1 * xi + xi * xi + 1));
  }
  /// The disk r^2 <= 1 / (2 alpha - 1), or a large square where the domain is the plane.
  static Eigen::Vector2d sample_m(Rng& rng, const Params& k) {
    if (k[5] > 0.5) return uniform_disk(rng, kInside * std::sqrt(1 / (2 * k[5] - 1)));
    return Eigen::Vector2d(uniform(rng, -20, 20), uniform(rng, -20, 20));
  }
};

template <>
struct Spec<CentralCylindrical<double>> {
  using Params = CentralCylindrical<double>::Params;
  static constexpr Shape kShape = Shape::kCylinder;
  static std::vector<Params> param_sets() {
    return {make_params<Params>({300, 320, 960, 600}), make_params<Params>({1, 1, 0, 0})};
  }
  static Eigen::Vector2d sample_m(Rng& rng, const Params&) {
    return Eigen::Vector2d(uniform(rng, -kInside * kPi, kInside * kPi), uniform(rng, -20, 20));
  }
};

template <>
struct Spec<EquidistantCylindrical<double>> {
  using Params = EquidistantCylindrical<double>::Params;
  static constexpr Shape kShape = Shape::kCylinder;
  static std::vector<Params> param_sets() {
    return {make_params<Params>({300, 320, 960, 600}), make_params<Params>({1, 1, 0, 0})};
  }
  static Eigen::Vector2d sample_m(Rng& rng, const Params&) {
    return Eigen::Vector2d(uniform(rng, -kInside * kPi, kInside * kPi),
                           uniform(rng, -kInside * kPi / 2, kInside * kPi / 2));
  }
};

/// KB4: theta_d(theta) = theta (1 + k1 theta^2 + ... + k4 theta^8).
inline double kb4_theta_d(const KannalaBrandt4<double>::Params& k, double theta) {
  const double t = theta * theta;
  return theta * (1 + t * (k[4] + t * (k[5] + t * (k[6] + t * k[7]))));
}
inline double kb4_slope(const KannalaBrandt4<double>::Params& k, double theta) {
  const double t = theta * theta;
  return 1 + t * (3 * k[4] + t * (5 * k[5] + t * (7 * k[6] + t * 9 * k[7])));
}

template <>
struct Spec<KannalaBrandt4<double>> {
  using Params = KannalaBrandt4<double>::Params;
  static constexpr Shape kShape = Shape::kOptical;
  /// A lens polynomial increasing up to pi, one that folds back at 142 degrees (as a
  /// calibration fitted to a narrower lens does when extrapolated), and k = 0.
  static std::vector<Params> param_sets() {
    return {make_params<Params>({400, 410, 640, 480, -0.02, 0.003, -0.0004, 0.00002}),
            make_params<Params>({350, 350, 640, 480, -0.05, 0.01, -0.002, 0.0001}),
            make_params<Params>({300, 300, 640, 480, 0, 0, 0, 0})};
  }
  /// The first fold of theta_d(theta), or pi: where the polynomial stops being one-to-one.
  static double max_angle(const Params& k) {
    double lo = 0;
    for (int i = 1; i <= 4096; ++i) {
      double hi = kPi * i / 4096;
      if (kb4_slope(k, hi) <= 0) {
        for (int j = 0; j < 60; ++j) {
          const double mid = 0.5 * (lo + hi);
          if (kb4_slope(k, mid) > 0) {
            lo = mid;
          } else {
            hi = mid;
          }
        }
        return lo;
      }
      lo = hi;
    }
    return kPi;
  }
  static Eigen::Vector2d sample_m(Rng& rng, const Params& k) {
    return uniform_disk(rng, kInside * kb4_theta_d(k, max_angle(k)));
  }
};

template <class Model>
using SpecOf = Spec<RebindT<Model, double>>;
/// A model's parameters in double.
template <class Model>
using ParamsD = typename RebindT<Model, double>::Params;

/// A unit direction in the projection domain of a model with parameters k.
template <class Model>
Eigen::Vector3d sample_direction(Rng& rng, const ParamsD<Model>& k, Band band) {
  using S = SpecOf<Model>;
  if constexpr (S::kShape == Shape::kOptical) {
    const double max_angle = S::max_angle(k);
    const double theta = band == Band::kAll
                             ? std::acos(uniform(rng, std::cos(max_angle - kMargin), 1.0))
                             : uniform(rng, max_angle - kDeg, max_angle - kMargin);
    const double phi = uniform(rng, -kPi, kPi);
    return Eigen::Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                           std::cos(theta));
  } else {
    // Uniform on the sphere off the poles and the seam; or within 1 degree of either.
    double y = uniform(rng, -std::cos(kMargin), std::cos(kMargin));
    double phi = uniform(rng, -kPi + kMargin, kPi - kMargin);
    if (band == Band::kBoundary) {
      const double side = uniform(rng, 0, 1) < 0.5 ? -1.0 : 1.0;
      const double delta = uniform(rng, kMargin, kDeg);
      if (uniform(rng, 0, 1) < 0.5) {
        y = side * std::cos(delta);  // near a pole
      } else {
        phi = side * (kPi - delta);  // near the seam
      }
    }
    const double r = std::sqrt(1 - y * y);
    return Eigen::Vector3d(r * std::sin(phi), y, r * std::cos(phi));
  }
}

/// A point in the projection domain at a log-uniform distance in [0.01, 100].
template <class Model>
Eigen::Vector3d sample_point(Rng& rng, const ParamsD<Model>& k, Band band) {
  return sample_direction<Model>(rng, k, band) * std::pow(10.0, uniform(rng, -2, 2));
}

/// A pixel uniform over the unprojection domain (see Spec::sample_m).
template <class Model>
Eigen::Vector2d sample_pixel(Rng& rng, const ParamsD<Model>& k) {
  const Eigen::Vector2d m = SpecOf<Model>::sample_m(rng, k);
  return Eigen::Vector2d(k[0] * m[0] + k[2], k[1] * m[1] + k[3]);
}

// ---- Jacobians three ways ---------------------------------------------------------------------

/// project(): 3D point in, pixel out.
struct ProjectOp {
  static constexpr int kIn = 3, kOut = 2;
  template <class C, class X, class Y, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  static bool call(const C& c, const X& x, Y& y, J1 j1 = nullptr, J2 j2 = nullptr) {
    return c.project(x, y, j1, j2);
  }
};
/// unproject(): pixel in, unit ray out.
struct UnprojectOp {
  static constexpr int kIn = 2, kOut = 3;
  template <class C, class X, class Y, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  static bool call(const C& c, const X& x, Y& y, J1 j1 = nullptr, J2 j2 = nullptr) {
    return c.unproject(x, y, j1, j2);
  }
};

/// An output with its Jacobians, in double whatever the scalar that computed it.
template <class Op, int N>
struct Eval {
  bool valid = false;
  Eigen::Matrix<double, Op::kOut, 1> y;
  Eigen::Matrix<double, Op::kOut, Op::kIn> d_x;
  Eigen::Matrix<double, Op::kOut, N> d_k;
};

/// The closed-form Jacobians under test, evaluated in the model's own scalar.
template <class Op, class Model>
Eval<Op, Model::kNumParams> closed_form(const Model& cam,
                                        const Eigen::Matrix<double, Op::kIn, 1>& x) {
  using T = typename Model::Scalar;
  Eigen::Matrix<T, Op::kOut, 1> y;
  Eigen::Matrix<T, Op::kOut, Op::kIn> d_x;
  Eigen::Matrix<T, Op::kOut, Model::kNumParams> d_k;
  Eval<Op, Model::kNumParams> e;
  e.valid = Op::call(cam, x.template cast<T>().eval(), y, &d_x, &d_k);
  e.y = y.template cast<double>();
  e.d_x = d_x.template cast<double>();
  e.d_k = d_k.template cast<double>();
  return e;
}

/// Forward-mode autodiff with one ceres::Jet<S> over the input and all parameters. With
/// S = long double (64-bit mantissa) it is the reference the closed forms are held to: its own
/// rounding error is 2^11 times below that of double.
template <class Op, class S = long double, class ModelD>
Eval<Op, ModelD::kNumParams> autodiff(const ModelD& cam,
                                      const Eigen::Matrix<double, Op::kIn, 1>& x) {
  constexpr int kIn = Op::kIn, kN = ModelD::kNumParams;
  using J = ceres::Jet<S, kIn + kN>;
  Eigen::Matrix<J, kIn, 1> xj;
  for (int i = 0; i < kIn; ++i) xj[i] = J(S(x[i]), i);
  Eigen::Matrix<J, kN, 1> kj;
  for (int i = 0; i < kN; ++i) kj[i] = J(S(cam.params()[i]), kIn + i);
  Eigen::Matrix<J, Op::kOut, 1> yj;
  Eval<Op, kN> e;
  e.valid = Op::call(RebindT<ModelD, J>(kj), xj, yj);
  for (int r = 0; r < Op::kOut; ++r) {
    e.y[r] = double(yj[r].a);
    e.d_x.row(r) = yj[r].v.template head<kIn>().template cast<double>();
    e.d_k.row(r) = yj[r].v.template tail<kN>().template cast<double>();
  }
  return e;
}

/// The scale of an input: |p| for points, fx (1 + |m|) for pixels (m the normalised
/// coordinates), so that relative steps and rounding mean the same far from the centre.
template <class Op, class ModelD>
double input_scale(const ModelD& cam, const Eigen::Matrix<double, Op::kIn, 1>& x) {
  if constexpr (Op::kIn == 3) {
    return x.norm();
  } else {
    const auto& k = cam.params();
    const Eigen::Vector2d m((x[0] - k[2]) / k[0], (x[1] - k[3]) / k[1]);
    return k[0] * (1 + m.norm());
  }
}

/// Column weights for parameter Jacobians, the typical size of each parameter: the focal
/// lengths (pixels) for fx, fy, cx, cy, and 1 for the dimensionless rest (xi, alpha, k_i).
template <class Params>
Eigen::VectorXd param_scale(const Params& k) {
  Eigen::VectorXd c = Eigen::VectorXd::Ones(k.size());
  c.head<4>() << double(k[0]), double(k[1]), double(k[0]), double(k[1]);
  return c;
}

/// Derivative along one variable by the 5-point central difference
/// (8 (f(+h) - f(-h)) - (f(+2h) - f(-2h))) / (12 h), truncation error O(h^4). The step starts
/// at h0 and is halved until f is valid at +-128 h, so the stencil stays far from the
/// boundary of the domain. std::nullopt when no step works.
template <int Out, class F>
std::optional<Eigen::Matrix<double, Out, 1>> central_difference(F&& f, double h0) {
  Eigen::Matrix<double, Out, 1> y[4];
  for (double h = h0; h > h0 * 1e-12; h *= 0.5) {
    if (!f(128 * h, y[0]) || !f(-128 * h, y[0])) continue;
    if (f(h, y[0]) && f(-h, y[1]) && f(2 * h, y[2]) && f(-2 * h, y[3])) {
      return ((8 * (y[0] - y[1]) - (y[2] - y[3])) / (12 * h)).eval();
    }
  }
  return std::nullopt;
}

/// Central differences of the double model in every input and parameter; steps 1e-6 of
/// input_scale() and of param_scale(). valid is
/// false when a column found no valid stencil.
template <class Op, class ModelD>
Eval<Op, ModelD::kNumParams> central_differences(const ModelD& cam,
                                                 const Eigen::Matrix<double, Op::kIn, 1>& x) {
  constexpr int kIn = Op::kIn, kOut = Op::kOut, kN = ModelD::kNumParams;
  using Y = Eigen::Matrix<double, kOut, 1>;
  Eval<Op, kN> e;
  e.valid = Op::call(cam, x, e.y);
  const double x_scale = input_scale<Op>(cam, x);
  const Eigen::VectorXd k_scale = param_scale(cam.params());
  for (int i = 0; i < kIn; ++i) {
    auto d = central_difference<kOut>(
        [&](double h, Y& y) {
          Eigen::Matrix<double, kIn, 1> xh = x;
          xh[i] += h;
          return Op::call(cam, xh, y);
        },
        1e-6 * x_scale);
    e.valid = e.valid && d.has_value();
    if (d) e.d_x.col(i) = *d;
  }
  for (int i = 0; i < kN; ++i) {
    auto d = central_difference<kOut>(
        [&](double h, Y& y) {
          ModelD c = cam;
          c.params()[i] += h;
          return Op::call(c, x, y);
        },
        1e-6 * k_scale[i]);
    e.valid = e.valid && d.has_value();
    if (d) e.d_k.col(i) = *d;
  }
  return e;
}

/// The condition number of the Jacobian with respect to the input: how many times faster its
/// relative size changes than the input does, kappa = max_i ||dJ / dx_i|| s / ||J||, with s
/// the input_scale(). Rounding the input, or an intermediate quantity of its size, by eps
/// moves the Jacobian by about kappa eps: no evaluation in floating point can be closer than
/// that. Taken from autodiff Jacobians at x +- h e_i.
template <class Op, class ModelD>
double jacobian_condition(const ModelD& cam, const Eigen::Matrix<double, Op::kIn, 1>& x) {
  const double s = input_scale<Op>(cam, x);
  const double h = 1e-7 * s;
  const double nj = autodiff<Op, double>(cam, x).d_x.norm();
  double kappa = 0;
  for (int i = 0; i < Op::kIn; ++i) {
    Eigen::Matrix<double, Op::kIn, 1> xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    const auto jp = autodiff<Op, double>(cam, xp), jm = autodiff<Op, double>(cam, xm);
    if (!jp.valid || !jm.valid) continue;
    kappa = std::max(kappa, (jp.d_x - jm.d_x).norm() / (2 * h) * s / nj);
  }
  return kappa;
}

/// What rounding the input and the output once each costs project() at p, in units of eps:
/// |uv - c| + |c| + ||d uv / d p|| |p| (pixels). Near the edge of the DS domain, where
/// n = alpha d2 + (1 - alpha) k cancels, the last term dominates. Works in any scalar
/// (long double keeps the extreme inputs of float and double in range).
template <class Model>
double project_error_scale(const Model& cam, const Eigen::Matrix<typename Model::Scalar, 3, 1>& p) {
  using T = typename Model::Scalar;
  Eigen::Matrix<T, 2, 1> uv;
  Eigen::Matrix<T, 2, 3> d_p;
  cam.project(p, uv, &d_p);
  const Eigen::Matrix<T, 2, 1> c = cam.params().template segment<2>(2);
  return double((uv - c).norm() + c.norm() + d_p.norm() * p.norm());
}

/// The same for unproject() at uv: 1 + ||d ray / d uv|| (|uv - c| + |c|) (the ray is unit).
/// Next to the rim of the DS and KB4 unprojection the Jacobian grows without bound.
template <class Model>
double unproject_error_scale(const Model& cam,
                             const Eigen::Matrix<typename Model::Scalar, 2, 1>& uv) {
  using T = typename Model::Scalar;
  Eigen::Matrix<T, 3, 1> ray;
  Eigen::Matrix<T, 3, 2> d_uv;
  cam.unproject(uv, ray, &d_uv);
  const Eigen::Matrix<T, 2, 1> c = cam.params().template segment<2>(2);
  return double(T(1) + d_uv.norm() * ((uv - c).norm() + c.norm()));
}

template <class Op, class Model>
double error_scale(const Model& cam, const Eigen::Matrix<typename Model::Scalar, Op::kIn, 1>& x) {
  if constexpr (Op::kIn == 3) {
    return project_error_scale(cam, x);
  } else {
    return unproject_error_scale(cam, x);
  }
}

/// How far Op (project or unproject) at x in T is from the same in long double, in units of
/// eps of T times error_scale(): the rounding the operation cannot avoid. Infinite when
/// either evaluation is invalid.
template <class Op, class Model>
double rounding_error(const Model& cam,
                      const Eigen::Matrix<typename Model::Scalar, Op::kIn, 1>& x) {
  using T = typename Model::Scalar;
  using L = long double;
  const auto cam_l = cast_model<L>(cam);
  const Eigen::Matrix<L, Op::kIn, 1> x_l = x.template cast<L>();
  Eigen::Matrix<T, Op::kOut, 1> y;
  Eigen::Matrix<L, Op::kOut, 1> y_l;
  if (!Op::call(cam, x, y) || !Op::call(cam_l, x_l, y_l)) {
    return std::numeric_limits<double>::infinity();
  }
  const L eps = std::numeric_limits<T>::epsilon();
  return double((y.template cast<L>() - y_l).norm() / (eps * error_scale<Op>(cam_l, x_l)));
}

/// ||(A - B) diag(c)||_F / ||B diag(c)||_F: the error relative to the size of the Jacobian,
/// each column weighted by the typical size c_j of its variable (absolute when B is 0).
template <class MA, class MB, class C>
double relative_error(const MA& a, const MB& b, const C& col_scale) {
  const auto scale = col_scale.asDiagonal();
  const double nb = (b * scale).norm(), err = ((a - b) * scale).norm();
  return nb > 0 ? err / nb : err;
}

/// The largest error seen over a sample, with a description of where.
struct MaxError {
  double value = 0;
  std::string where;
  void update(double e, const std::string& at) {
    if (std::isnan(value)) return;  // the first NaN stays
    if (!(e <= value)) {            // also records a NaN
      value = e;
      where = at;
    }
  }
};

template <class Derived>
std::string str(const Eigen::MatrixBase<Derived>& v) {
  std::ostringstream os;
  os.precision(17);
  os << v.transpose();
  return os.str();
}

}  // namespace fishproj::test
