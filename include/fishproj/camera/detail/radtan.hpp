// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The radial-tangential (Brown-Conrady) distortion of OpenCV's standard model, shared by
/// PinholeRadTan and Omnidirectional: the distortion of normalised coordinates with its
/// Jacobians, the test for where it is one-to-one, and its inversion by Newton's method.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>  // determinant()
#include <cmath>
#include <limits>

#include "fishproj/camera/common.hpp"

namespace fishproj {
namespace detail {

/// The coefficients in the order of the Jacobian columns: k1, k2, p1, p2, k3.
template <class T>
using RadTanCoeffs = Eigen::Matrix<T, 5, 1>;

/// (x, y) -> (x R + 2 p1 x y + p2 (r2 + 2 x^2), y R + p1 (r2 + 2 y^2) + 2 p2 x y),
/// R = 1 + k1 r2 + k2 r2^2 + k3 r2^3, r2 = x^2 + y^2 (OpenCV's cv::projectPoints).
template <class T>
struct RadTan {
  RadTanCoeffs<T> c;

  /// The largest |k_i|, |p_i| taken: 1000. Published radial-tangential calibrations have
  /// coefficients below 2 (EuRoC's k1 = -0.28; strong wide-angle fits a few tenths to a few
  /// units), so it excludes no lens; it keeps the constants times coefficients of the Jacobians
  /// finite (a float p1 = 1.7e38 made 6 p1 infinite, and a valid point's Jacobian NaN).
  static T max_coefficient() { return T(1000); }
  /// True when params[first], ..., params[first + count - 1] lie within +-max_coefficient()
  /// (false for NaN).
  template <class Params>
  static bool coefficients_valid(const Params& params, int first, int count) {
    bool ok = true;
    for (int i = first; i < first + count; ++i) {
      ok = ok && params[i] >= -max_coefficient() && params[i] <= max_coefficient();
    }
    return ok;
  }

  T radial(const T& r2) const { return T(1) + r2 * (c[0] + r2 * (c[1] + r2 * c[4])); }
  T radial_dr2(const T& r2) const { return c[0] + r2 * (T(2) * c[1] + r2 * T(3) * c[4]); }
  /// The slope of the radial map r -> r R(r^2) at r2 = r^2: 1 + 3 k1 r2 + 5 k2 r2^2 + 7 k3 r2^3.
  T slope(const T& r2) const {
    return T(1) + r2 * (T(3) * c[0] + r2 * (T(5) * c[1] + r2 * T(7) * c[4]));
  }

  Eigen::Matrix<T, 2, 1> distort(const Eigen::Matrix<T, 2, 1>& p) const {
    const T x = p[0], y = p[1], xy = x * y, r2 = x * x + y * y;
    const T r = radial(r2);
    return Eigen::Matrix<T, 2, 1>(x * r + T(2) * c[2] * xy + c[3] * (r2 + T(2) * x * x),
                                  y * r + c[2] * (r2 + T(2) * y * y) + T(2) * c[3] * xy);
  }
  /// d distort / d (x, y).
  Eigen::Matrix<T, 2, 2> d_point(const Eigen::Matrix<T, 2, 1>& p) const {
    const T x = p[0], y = p[1], r2 = x * x + y * y;
    const T r = radial(r2), dr = T(2) * radial_dr2(r2);
    const T off = x * y * dr + T(2) * c[2] * x + T(2) * c[3] * y;
    Eigen::Matrix<T, 2, 2> j;
    j << r + x * x * dr + T(2) * c[2] * y + T(6) * c[3] * x, off,  //
        off, r + y * y * dr + T(6) * c[2] * y + T(2) * c[3] * x;
    return j;
  }
  /// d distort / d (k1, k2, p1, p2, k3).
  Eigen::Matrix<T, 2, 5> d_coeffs(const Eigen::Matrix<T, 2, 1>& p) const {
    const T x = p[0], y = p[1], r2 = x * x + y * y, r4 = r2 * r2, xy2 = T(2) * x * y;
    Eigen::Matrix<T, 2, 5> j;
    j << x * r2, x * r4, xy2, r2 + T(2) * x * x, x * r4 * r2,  //
        y * r2, y * r4, r2 + T(2) * y * y, xy2, y * r4 * r2;
    return j;
  }

  /// True when the radial map is increasing on all of [0, r2]: the slope (a cubic in r2,
  /// 1 at 0) is positive at r2 and at each of its own turning points in (0, r2) (the roots of
  /// 3 k1 + 10 k2 s + 21 k3 s^2, in closed form). Beyond the first zero of the slope the
  /// polynomial folds back and two radii share one image radius.
  bool monotone_to(const T& r2) const {
    using std::sqrt;
    const T eps = epsilon<T>();
    if (!(slope(r2) > eps)) return false;
    const T qa = T(21) * c[4], qb = T(10) * c[1], qc = T(3) * c[0];
    const auto check = [&](const T& s) { return !(s > T(0) && s < r2) || slope(s) > eps; };
    if (qa != T(0)) {
      const T disc = qb * qb - T(4) * qa * qc;
      if (disc < T(0)) return true;
      const T q = sqrt(disc);
      return check((-qb + q) / (T(2) * qa)) && check((-qb - q) / (T(2) * qa));
    }
    if (qb != T(0)) return check(-qc / qb);
    return true;
  }

  /// True when r2 = |p|^2 is small enough for the powers of r the Jacobians take (up to r^7, in
  /// the k3 column of d_coeffs(), times a focal length) to be finite:
  /// r^8 <= max / max_focal_length() (products alone, one power of r to spare). For float
  /// r <= 1.9e3, a ray 89.97 degrees off the axis; for double r <= 5e36. (A float pixel at
  /// r = 4e5, within image_norm2_in_range(), had an infinite d ray / d k3.)
  static bool in_range(const T& r2) {
    return r2 * r2 * (r2 * r2) <= T(std::numeric_limits<T>::max()) / max_focal_length<T>();
  }

  /// True when the distortion is one-to-one about p: the radial map increases up to |p| and
  /// the determinant of d_point(p) is above eps (the tangential terms, small for real lenses,
  /// are checked locally); and |p| is in_range().
  bool valid_at(const Eigen::Matrix<T, 2, 1>& p, const Eigen::Matrix<T, 2, 2>& j) const {
    const T r2 = p.squaredNorm();
    return in_range(r2) && monotone_to(r2) && j.determinant() > epsilon<T>();
  }

  /// Solves distort(p) = d for p by Newton's method from p = d, until the step is below one
  /// ulp of |p| (at most kMaxSteps), then one step more (with ceres::Jet it carries the
  /// derivative of the converged root). True when it converged (residual within 64 eps of
  /// 1 + |d|) to a point where the distortion is one-to-one (valid_at()); j gets
  /// d_point(p) there.
  static constexpr int kMaxSteps = 64;
  bool undistort(const Eigen::Matrix<T, 2, 1>& d, Eigen::Matrix<T, 2, 1>& p,
                 Eigen::Matrix<T, 2, 2>& j) const {
    using std::abs;
    using std::sqrt;
    const auto step = [&](const Eigen::Matrix<T, 2, 1>& at) {
      const Eigen::Matrix<T, 2, 2> jj = d_point(at);
      const Eigen::Matrix<T, 2, 1> e = distort(at) - d;
      const T det = jj(0, 0) * jj(1, 1) - jj(0, 1) * jj(1, 0);
      return Eigen::Matrix<T, 2, 1>((jj(1, 1) * e[0] - jj(0, 1) * e[1]) / det,
                                    (jj(0, 0) * e[1] - jj(1, 0) * e[0]) / det);
    };
    p = d;
    // Far out, where a high power of r dominates the radial term (R(|d|^2) far from 1),
    // Newton's method from d shrinks r by a constant factor a step and runs out of steps: the
    // radius is first solved for the radial part alone, by Newton's method in log r (exact in
    // one step for a pure power of r), where r R(r^2) increases.
    const T rd = sqrt(d.squaredNorm());
    const T r_start = radial(rd * rd);
    if (r_start > T(4) || (r_start > T(0) && r_start < T(0.25))) {
      using std::exp;
      using std::log;
      T r = rd;
      for (int i = 0; i < kMaxSteps; ++i) {
        const T r2 = r * r, big_r = radial(r2), s = slope(r2);
        if (!(big_r > T(0) && s > T(0))) break;
        // log(r R / rd) as a sum: r R itself overflows far out in float.
        const T log_step = (log(r / rd) + log(big_r)) * big_r / s;
        r = r * exp(-log_step);
        if (!(abs(log_step) > epsilon<T>())) break;  // converged, or NaN
      }
      if (is_finite(r) && r > T(0)) p = d * (r / rd);
    }
    for (int i = 0; i < kMaxSteps; ++i) {
      const Eigen::Matrix<T, 2, 1> s = step(p);
      p -= s;
      const T s2 = s.squaredNorm();
      if (!(s2 > epsilon<T>() * epsilon<T>() * (T(1) + p.squaredNorm()))) break;  // or NaN
    }
    p -= step(p);
    j = d_point(p);
    const T residual = (distort(p) - d).norm();
    return all_finite(p) && residual <= T(64) * epsilon<T>() * (T(1) + sqrt(d.squaredNorm())) &&
           valid_at(p, j);
  }
};

}  // namespace detail
}  // namespace fishproj
