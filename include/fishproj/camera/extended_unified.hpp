// fishproj — wide-angle camera geometry. BSD-3-Clause.
#pragma once

#include <Eigen/Core>
#include <cstddef>

#include "fishproj/camera/common.hpp"
#include "fishproj/camera/detail/unit_jacobian.hpp"

namespace fishproj {

/// \brief Extended unified camera (EUCM), parameters
/// \f$[f_x, f_y, c_x, c_y, \alpha, \beta]\f$ (basalt's order).
///
/// B. Khomutenko, G. Garcia, P. Martinet, "An Enhanced Unified Camera Model", IEEE RA-L 1(1),
/// 2016, Eqs. (4)-(9); the unified model with the unit sphere replaced by an ellipsoid:
/// \f[ d = \sqrt{\beta (x^2 + y^2) + z^2},\quad n = \alpha d + (1 - \alpha) z,\quad
///     \pi(\mathbf{p}) = \begin{pmatrix} f_x\, x / n + c_x \\ f_y\, y / n + c_y \end{pmatrix},
/// \f]
/// \f[ \Omega = \{\mathbf{p} \mid z > -w d\},\qquad
///     w = \begin{cases} \frac{\alpha}{1-\alpha} & \alpha \le 0.5
///     \\ \frac{1-\alpha}{\alpha} & \alpha > 0.5 \end{cases}. \f]
/// For \f$\alpha \le 0.5\f$, \f$\Omega\f$ is \f$n > 0\f$; for \f$\alpha > 0.5\f$ it is the part
/// of \f$n > 0\f$ the projection maps one-to-one onto the disk \f$\Theta\f$ below.
///
/// Unprojection, with \f$m_x = (u - c_x)/f_x\f$, \f$m_y = (v - c_y)/f_y\f$,
/// \f$r^2 = m_x^2 + m_y^2\f$:
/// \f[ m_z = \frac{1 - \beta \alpha^2 r^2}{\alpha \sqrt{1 - (2\alpha - 1) \beta r^2} + 1 - \alpha},
///     \qquad \pi^{-1}(\mathbf{u}) = \frac{(m_x, m_y, m_z)^\top}{\sqrt{r^2 + m_z^2}}, \f]
/// \f[ \Theta = \{\mathbf{u} \mid \alpha \le 0.5 \;\lor\; r^2 \le 1 / (\beta (2\alpha - 1))\}. \f]
/// With \f$\beta = 1\f$ it is the unified model (UnifiedCamera), with \f$\alpha = 0\f$ the
/// pinhole. The same as basalt-headers' `ExtendedUnifiedCamera`.
///
/// Validity: both functions return false when the parameters are out of range
/// (\f$f_x, f_y \le 0\f$, \f$\alpha \notin [0, 1]\f$, \f$\beta \notin [0.01, 10^6]\f$, or not
/// finite), when
/// an input coordinate is NaN or infinite, when its magnitude is beyond what T squares with
/// full precision (the origin among them; detail::point_norm2_in_range(),
/// detail::image_norm2_in_range()), or outside \f$\Omega\f$ / \f$\Theta\f$, less an ulp at
/// their edges where the output or the Jacobian would be infinite (\f$n \le \epsilon d\f$;
/// \f$1 - (2\alpha - 1) \beta r^2 \le \epsilon\f$). When true, the outputs and Jacobians are
/// finite. When false the outputs (and requested Jacobians) are still written with the
/// closed-form expressions evaluated at the input; they may be non-finite and must not be used.
///
/// \tparam T float, double, ceres::Jet, or any scalar with the usual operators.
template <class T>
class ExtendedUnifiedCamera {
 public:
  using Scalar = T;
  static constexpr int kNumParams = 6;
  using Params = Eigen::Matrix<T, kNumParams, 1>;
  static constexpr const char* kName = "eucm";

  /// Unit focal lengths, principal point at the origin, alpha = 0, beta = 1 (a pinhole).
  ExtendedUnifiedCamera() { params_ << T(1), T(1), T(0), T(0), T(0), T(1); }
  explicit ExtendedUnifiedCamera(const Params& params) : params_(params) {}

  const Params& params() const { return params_; }
  Params& params() { return params_; }
  /// The smallest beta taken: 0.01 (lenses have beta of order 1; beta -> 0 flattens the
  /// ellipsoid into the pinhole's plane). The point Jacobian grows as 1 / sqrt(beta) at the edge
  /// of Omega (n = eps d); below about 3e-3 it overflows in float for the smallest points there
  /// (a subnormal beta made a double one infinite).
  static T min_beta() { return T(0.01); }
  /// The largest beta taken: 1e6. Above it the derivative of n with respect to rho overflows in
  /// float for the smallest points (beta = 1.6e29 made a valid point's Jacobian NaN).
  static T max_beta() { return T(1e6); }
  /// True when fx, fy > 0, alpha in [0, 1], beta in [min_beta(), max_beta()] and all parameters
  /// are finite.
  bool params_valid() const {
    return detail::intrinsics_valid(params_) && params_[4] >= T(0) && params_[4] <= T(1) &&
           params_[5] >= min_beta() && params_[5] <= max_beta();
  }

  /// Projects a 3D point to pixels; optional 2x3 and 2x6 Jacobians.
  template <class D1, class D2, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  bool project(const Eigen::MatrixBase<D1>& point, Eigen::MatrixBase<D2>& uv,
               J1 d_uv_d_point = nullptr, J2 d_uv_d_params = nullptr) const;

  /// Unprojects a pixel to a unit ray; optional 3x2 and 3x6 Jacobians.
  template <class D1, class D2, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  bool unproject(const Eigen::MatrixBase<D1>& uv, Eigen::MatrixBase<D2>& ray,
                 J1 d_ray_d_uv = nullptr, J2 d_ray_d_params = nullptr) const;

  /// The w of the projection domain: a point is projectable iff z > -w * d.
  T projection_bound() const {
    const T alpha = params_[4];
    return alpha <= T(0.5) ? alpha / (T(1) - alpha) : (T(1) - alpha) / alpha;
  }

 private:
  Params params_;
};

// ---------------------------------------------------------------------------------------------

template <class T>
template <class D1, class D2, class J1, class J2>
bool ExtendedUnifiedCamera<T>::project(const Eigen::MatrixBase<D1>& point,
                                       Eigen::MatrixBase<D2>& uv, J1 d_uv_d_point,
                                       J2 d_uv_d_params) const {
  detail::check_jacobian_shape<2, 3, J1>();
  detail::check_jacobian_shape<2, kNumParams, J2>();
  using std::sqrt;
  const T x = T(point(0)), y = T(point(1)), z = T(point(2));
  const T alpha = params_[4], beta = params_[5];

  const T rho2 = x * x + y * y;
  const T d = sqrt(beta * rho2 + z * z);
  // n = alpha d + (1 - alpha) z cancels behind the camera; there it is formed as
  // (alpha^2 d^2 - (1 - alpha)^2 z^2) / (alpha d - (1 - alpha) z), whose numerator
  // alpha^2 beta rho2 + (2 alpha - 1) z^2 cancels only toward the edge of Omega (alpha < 0.5),
  // where the output itself is that ill-conditioned (alpha = 0.5: no cancellation at all).
  const T n = z >= T(0) ? alpha * d + (T(1) - alpha) * z
                        : (alpha * alpha * beta * rho2 + (T(2) * alpha - T(1)) * z * z) /
                              (alpha * d - (T(1) - alpha) * z);
  const T n_inv = T(1) / n;
  const T mx = x * n_inv, my = y * n_inv;
  detail::write_pixel(params_, mx, my, uv);

  if (detail::wants(d_uv_d_point)) {
    // dn/dx = alpha beta x / d, dn/dy = alpha beta y / d, dn/dz = alpha z / d + 1 - alpha.
    const T c_n = alpha * beta / d * n_inv;
    const T e = (alpha * z / d + T(1) - alpha) * n_inv;
    Eigen::Matrix<T, 2, 3> d_m;
    d_m << n_inv - mx * x * c_n, -mx * y * c_n, -mx * e,  //
        -my * x * c_n, n_inv - my * y * c_n, -my * e;
    detail::write_d_uv_d_point(params_, d_m, d_uv_d_point);
  }
  if (detail::wants(d_uv_d_params)) {
    // dn/dalpha = d - z, dn/dbeta = alpha rho2 / (2 d).
    const T dn_dalpha = (d - z) * n_inv;
    const T dn_dbeta = alpha * rho2 / (T(2) * d) * n_inv;
    const T fx = params_[0], fy = params_[1];
    Eigen::Matrix<T, 2, kNumParams> j;
    j << mx, T(0), T(1), T(0), -fx * mx * dn_dalpha, -fx * mx * dn_dbeta,  //
        T(0), my, T(0), T(1), -fy * my * dn_dalpha, -fy * my * dn_dbeta;
    detail::assign(d_uv_d_params, j);
  }

  // n > eps d keeps uv and its Jacobians finite where n vanishes on the boundary (alpha < 0.5,
  // the image is unbounded there as a pinhole's at 90 degrees).
  return params_valid() && detail::point_norm2_in_range(rho2 + z * z) &&
         z > -projection_bound() * d && n > detail::epsilon<T>() * d;
}

template <class T>
template <class D1, class D2, class J1, class J2>
bool ExtendedUnifiedCamera<T>::unproject(const Eigen::MatrixBase<D1>& uv,
                                         Eigen::MatrixBase<D2>& ray, J1 d_ray_d_uv,
                                         J2 d_ray_d_params) const {
  detail::check_jacobian_shape<3, 2, J1>();
  detail::check_jacobian_shape<3, kNumParams, J2>();
  using std::sqrt;
  const T alpha = params_[4], beta = params_[5];
  const Eigen::Matrix<T, 2, 1> m = detail::normalized(params_, uv);
  const T r2 = m[0] * m[0] + m[1] * m[1];
  const T br2 = beta * r2;

  const T s2 = T(1) - (T(2) * alpha - T(1)) * br2;  // >= 0 exactly on Theta
  const T s = sqrt(s2);
  const T den = alpha * s + T(1) - alpha;
  const T mz = (T(1) - alpha * alpha * br2) / den;
  const T norm_inv = T(1) / sqrt(r2 + mz * mz);
  ray(0) = m[0] * norm_inv;
  ray(1) = m[1] * norm_inv;
  ray(2) = mz * norm_inv;

  if (detail::wants(d_ray_d_uv) || detail::wants(d_ray_d_params)) {
    // ray = v / |v|, v = (mx, my, mz(b)), b = beta r2: d ray / d v = (I - ray ray^T) / |v|.
    const T ds_db = -(T(2) * alpha - T(1)) / (T(2) * s);
    const T dmz_db = (-alpha * alpha - mz * alpha * ds_db) / den;
    const Eigen::Matrix<T, 3, 1> r(ray(0), ray(1), ray(2));
    const Eigen::Matrix<T, 3, 3> p = detail::d_normalized(r, norm_inv);
    const T g = T(2) * beta * dmz_db;  // dmz / d(mx, my) = g (mx, my)
    // d ray / d m = (I - r r^T) / |v| (I; g m^T) = ((q (r2 I - m m^T) + mz h I); -h m^T) / |v|^3
    // with q = 1 + mz g and h = mz - g r2. Far out, where the ray tends to a limit direction
    // (alpha < 0.5) or nears the rim, h is small and (I - r r^T) (1, 0, g mx) cancelled in all
    // but a few digits: h in closed form instead, h = nu / (s den^2),
    // nu = alpha + alpha (2 - 4 alpha + alpha^2) b + (1 - alpha) (1 + alpha^2 b) s, b = beta r2.
    const T nu = alpha + br2 * (alpha * (T(2) - T(4) * alpha + alpha * alpha)) +
                 (T(1) - alpha) * (T(1) + alpha * alpha * br2) * s;
    const T h = nu / (s * den * den) * norm_inv;  // h / |v|
    const T q = T(1) + mz * g;
    const T qxy = -q * r[0] * r[1];
    Eigen::Matrix<T, 3, 2> d_ray_d_m;
    d_ray_d_m << q * r[1] * r[1] + r[2] * h, qxy,  //
        qxy, q * r[0] * r[0] + r[2] * h,           //
        -h * r[0], -h * r[1];
    d_ray_d_m *= norm_inv;
    if (detail::wants(d_ray_d_uv))
      detail::assign(d_ray_d_uv, detail::d_ray_d_uv_from_m(params_, d_ray_d_m));
    if (detail::wants(d_ray_d_params)) {
      // mz as a function of alpha (b fixed) and of beta (through b).
      const T ds_dalpha = -br2 / s;
      const T dmz_dalpha = (-T(2) * alpha * br2 - mz * (s + alpha * ds_dalpha - T(1))) / den;
      Eigen::Matrix<T, 3, kNumParams> j;
      j.template leftCols<4>() = detail::d_ray_d_intrinsics(params_, m, d_ray_d_m);
      j.col(4) = p.col(2) * dmz_dalpha;
      j.col(5) = p.col(2) * (dmz_db * r2);
      detail::assign(d_ray_d_params, j);
    }
  }

  // s2 > eps rather than >= 0 (r2 <= 1 / (beta (2 alpha - 1))): on the rim itself d ray / d uv
  // is infinite. beta r2 in range as r2 itself: |mz| grows to alpha^2 beta r2, whose square
  // overflowed for a large beta (ray = 0, flagged valid); ray(2) is NaN where mz itself
  // overflows.
  return params_valid() && detail::image_norm2_in_range(r2) && detail::image_norm2_in_range(br2) &&
         (alpha <= T(0.5) || s2 > detail::epsilon<T>()) && detail::is_finite(ray(2));
}

}  // namespace fishproj
