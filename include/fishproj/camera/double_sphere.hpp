// fishproj — wide-angle camera geometry. BSD-3-Clause.
#pragma once

#include <Eigen/Core>
#include <cstddef>

#include "fishproj/camera/common.hpp"

namespace fishproj {

/// \brief Double sphere (DS) camera, parameters \f$[f_x, f_y, c_x, c_y, \xi, \alpha]\f$
/// (basalt's order).
///
/// V. Usenko, N. Demmel, D. Cremers, "The Double Sphere Camera Model", 3DV 2018, Eqs. (40)-(47).
/// A point is projected onto a unit sphere, then onto a second unit sphere shifted by
/// \f$\xi\f$ along the axis, then through a pinhole shifted by \f$\frac{\alpha}{1-\alpha}\f$:
/// \f[ d_1 = \lVert \mathbf{p} \rVert,\quad k = \xi d_1 + z,\quad
///     d_2 = \sqrt{x^2 + y^2 + k^2},\quad n = \alpha d_2 + (1 - \alpha) k, \f]
/// \f[ \pi(\mathbf{p}) = \begin{pmatrix} f_x\, x / n + c_x \\ f_y\, y / n + c_y \end{pmatrix},
///     \qquad \Omega = \{\mathbf{p} \mid z > -w_2 d_1\}, \f]
/// \f[ w_1 = \begin{cases} \frac{\alpha}{1-\alpha} & \alpha \le 0.5
///     \\ \frac{1-\alpha}{\alpha} & \alpha > 0.5 \end{cases}, \qquad
///     w_2 = \frac{w_1 + \xi}{\sqrt{2 w_1 \xi + \xi^2 + 1}}. \f]
///
/// Unprojection, with \f$m_x = (u - c_x)/f_x\f$, \f$m_y = (v - c_y)/f_y\f$,
/// \f$r^2 = m_x^2 + m_y^2\f$:
/// \f[ m_z = \frac{1 - \alpha^2 r^2}{\alpha\sqrt{1 - (2\alpha - 1) r^2} + 1 - \alpha}, \qquad
///     \pi^{-1}(\mathbf{u}) = \frac{m_z \xi + \sqrt{m_z^2 + (1 - \xi^2) r^2}}{m_z^2 + r^2}
///     \begin{pmatrix} m_x \\ m_y \\ m_z \end{pmatrix} - \begin{pmatrix} 0 \\ 0 \\ \xi
///     \end{pmatrix}, \f]
/// \f[ \Theta = \{\mathbf{u} \mid (\alpha \le 0.5 \;\lor\; r^2 \le 1 / (2\alpha - 1)) \;\land\;
///     m_z \xi + \sqrt{m_z^2 + (1 - \xi^2) r^2} > 0\}; \f]
/// the second condition excludes pixels only for \f$|\xi| = 1\f$: where \f$\xi m_z \le 0\f$
/// (inside the circle \f$r = 1 / \alpha\f$ for \f$\xi = -1\f$, outside it for \f$\xi = 1\f$)
/// no point projects. The ray is of unit length by construction. With \f$\xi = \alpha = 0\f$ the
/// model is the pinhole.
///
/// Validity: both functions return false when the parameters are out of range
/// (\f$f_x, f_y \notin [10^{-6}, 10^{12}]\f$, \f$|c_x|, |c_y| > 10^{12}\f$, \f$\xi \notin [-1,
/// 1]\f$, \f$\alpha \notin [0, 1]\f$, or not finite), when an input coordinate is NaN or infinite,
/// when its magnitude is beyond what T squares with full precision (the origin among them;
/// detail::point_norm2_in_range(), detail::image_norm2_in_range()), or outside \f$\Omega\f$ /
/// \f$\Theta\f$, less an ulp at their edges where the output or the Jacobian would be infinite
/// (\f$n \le \epsilon d_1\f$; \f$1 - (2\alpha - 1) r^2 \le \epsilon\f$). \f$\Theta\f$ reaches
/// slightly beyond the image of \f$\Omega\f$ (the paper's two bounds are not exact inverses): those
/// pixels unproject to rays that project() rejects. When true, the outputs and Jacobians are
/// finite. When false the outputs (and requested Jacobians) are still written with the closed-form
/// expressions evaluated at the input; they may be non-finite and must not be used.
///
/// \tparam T float, double, ceres::Jet, or any scalar with the usual operators.
template <class T>
class DoubleSphere {
 public:
  using Scalar = T;
  static constexpr int kNumParams = 6;
  using Params = Eigen::Matrix<T, kNumParams, 1>;
  static constexpr const char* kName = "ds";

  /// Unit focal lengths, principal point at the origin, xi = alpha = 0 (a pinhole).
  DoubleSphere() { params_ << T(1), T(1), T(0), T(0), T(0), T(0); }
  explicit DoubleSphere(const Params& params) : params_(params) {}

  const Params& params() const { return params_; }
  Params& params() { return params_; }
  /// True when all parameters are finite, fx, fy in [1e-6, 1e12], |cx|, |cy| <= 1e12,
  /// xi in [-1, 1] and alpha in [0, 1].
  bool params_valid() const {
    return detail::intrinsics_valid(params_) && params_[4] >= T(-1) && params_[4] <= T(1) &&
           params_[5] >= T(0) && params_[5] <= T(1);
  }

  /// Projects a 3D point to pixels; optional 2x3 and 2x6 Jacobians.
  template <class D1, class D2, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  bool project(const Eigen::MatrixBase<D1>& point, Eigen::MatrixBase<D2>& uv,
               J1 d_uv_d_point = nullptr, J2 d_uv_d_params = nullptr) const;

  /// Unprojects a pixel to a unit ray; optional 3x2 and 3x6 Jacobians.
  template <class D1, class D2, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  bool unproject(const Eigen::MatrixBase<D1>& uv, Eigen::MatrixBase<D2>& ray,
                 J1 d_ray_d_uv = nullptr, J2 d_ray_d_params = nullptr) const;

  /// The w2 of the projection domain: a point is projectable iff z > -w2 * |p|.
  T projection_bound() const {
    using std::sqrt;
    const T xi = params_[4], alpha = params_[5];
    const T w1 = alpha <= T(0.5) ? alpha / (T(1) - alpha) : (T(1) - alpha) / alpha;
    return (w1 + xi) / sqrt(T(2) * w1 * xi + xi * xi + T(1));
  }

 private:
  Params params_;
};

// ---------------------------------------------------------------------------------------------

template <class T>
template <class D1, class D2, class J1, class J2>
bool DoubleSphere<T>::project(const Eigen::MatrixBase<D1>& point, Eigen::MatrixBase<D2>& uv,
                              J1 d_uv_d_point, J2 d_uv_d_params) const {
  detail::check_jacobian_shape<2, 3, J1>();
  detail::check_jacobian_shape<2, kNumParams, J2>();
  using std::sqrt;
  const T x = T(point(0)), y = T(point(1)), z = T(point(2));
  const T xi = params_[4], alpha = params_[5];

  const T rho2 = x * x + y * y;
  const T d1 = sqrt(rho2 + z * z);
  const T k = xi * d1 + z;
  const T d2 = sqrt(rho2 + k * k);
  // n = alpha d2 + (1 - alpha) k, as num / den. For k < 0 the two terms cancel (towards the
  // negative axis with alpha = 0.5, where n ~ rho^2: the pixels far from the centre), so there
  // n = (alpha^2 rho^2 + (2 alpha - 1) k^2) / (alpha d2 - (1 - alpha) k), the same value with
  // a positive denominator; its numerator cancels only for alpha < 0.5 next to the domain's
  // edge, where n does vanish.
  const bool k_negative = k < T(0);
  const T num = k_negative ? alpha * alpha * rho2 + (T(2) * alpha - T(1)) * (k * k)
                           : alpha * d2 + (T(1) - alpha) * k;
  const T den = k_negative ? alpha * d2 - (T(1) - alpha) * k : T(1);
  const T n_inv = den / num;
  const T mx = x * n_inv, my = y * n_inv;
  detail::write_pixel(params_, mx, my, uv);

  if (detail::wants(d_uv_d_point)) {
    // dn/dx = x * c, dn/dy = y * c, dn/dz = e, with
    // c = alpha (1 + xi k / d1) / d2 + (1 - alpha) xi / d1 and e = (xi z / d1 + 1)(alpha k / d2
    // + 1 - alpha).
    const T c = alpha * (T(1) + xi * k / d1) / d2 + (T(1) - alpha) * xi / d1;
    const T e = (xi * z / d1 + T(1)) * (alpha * k / d2 + T(1) - alpha);
    const T c_n = c * n_inv;
    Eigen::Matrix<T, 2, 3> d_m;
    d_m << n_inv - mx * x * c_n, -mx * y * c_n, -mx * e * n_inv,  //
        -my * x * c_n, n_inv - my * y * c_n, -my * e * n_inv;
    detail::write_d_uv_d_point(params_, d_m, d_uv_d_point);
  }
  if (detail::wants(d_uv_d_params)) {
    // dn/dxi = d1 (alpha k / d2 + 1 - alpha), dn/dalpha = d2 - k.
    const T dn_dxi = d1 * (alpha * k / d2 + T(1) - alpha);
    const T dn_dalpha = d2 - k;
    const T fx = params_[0], fy = params_[1];
    Eigen::Matrix<T, 2, kNumParams> j;
    j << mx, T(0), T(1), T(0), -fx * mx * dn_dxi * n_inv, -fx * mx * dn_dalpha * n_inv,  //
        T(0), my, T(0), T(1), -fy * my * dn_dxi * n_inv, -fy * my * dn_dalpha * n_inv;
    detail::assign(d_uv_d_params, j);
  }

  // Where n vanishes on the boundary (xi < 0 with alpha < 0.5, the image is unbounded there as
  // a pinhole's at 90 degrees), n > eps d1 keeps uv and its Jacobians finite.
  return params_valid() && detail::point_norm2_in_range(rho2 + z * z) &&
         z > -projection_bound() * d1 && num > detail::epsilon<T>() * d1 * den;
}

template <class T>
template <class D1, class D2, class J1, class J2>
bool DoubleSphere<T>::unproject(const Eigen::MatrixBase<D1>& uv, Eigen::MatrixBase<D2>& ray,
                                J1 d_ray_d_uv, J2 d_ray_d_params) const {
  detail::check_jacobian_shape<3, 2, J1>();
  detail::check_jacobian_shape<3, kNumParams, J2>();
  using std::sqrt;
  const T xi = params_[4], alpha = params_[5];
  const Eigen::Matrix<T, 2, 1> m = detail::normalized(params_, uv);
  const T r2 = m[0] * m[0] + m[1] * m[1];

  const T s2 = T(1) - (T(2) * alpha - T(1)) * r2;  // >= 0 exactly on Theta
  const T s = sqrt(s2);
  const T den = alpha * s + T(1) - alpha;
  const T mz = (T(1) - alpha * alpha * r2) / den;
  const T q = sqrt(mz * mz + (T(1) - xi * xi) * r2);
  const T num_k = mz * xi + q;
  const T den_k = mz * mz + r2;
  const T k = num_k / den_k;
  ray(0) = k * m[0];
  ray(1) = k * m[1];
  ray(2) = k * mz - xi;

  if (detail::wants(d_ray_d_uv) || detail::wants(d_ray_d_params)) {
    // k as a function of (r2, mz): dk/dmz and dk/dr2 (mz held fixed).
    // Quotient rules divided through by the denominators (num_k / den_k = k, (1 - alpha^2 r2)
    // / den = mz), so that no intermediate grows like r2^2 and overflows far out.
    const T dk_dmz = (xi + mz / q - k * T(2) * mz) / den_k;
    const T dk_dr2_partial = ((T(1) - xi * xi) / (T(2) * q) - k) / den_k;
    // mz as a function of r2: d/dr2 of (1 - alpha^2 r2) / (alpha s + 1 - alpha).
    const T ds_dr2 = -(T(2) * alpha - T(1)) / (T(2) * s);
    const T dmz_dr2 = (-alpha * alpha - mz * alpha * ds_dr2) / den;
    const T dk_dr2 = dk_dr2_partial + dk_dmz * dmz_dr2;
    // ray = (k mx, k my, k mz - xi); d/dm through r2 = mx^2 + my^2.
    const T g0 = T(2) * m[0], g1 = T(2) * m[1];
    const T dz_dr2 = dk_dr2 * mz + k * dmz_dr2;
    Eigen::Matrix<T, 3, 2> d_ray_d_m;
    d_ray_d_m << k + m[0] * dk_dr2 * g0, m[0] * dk_dr2 * g1,  //
        m[1] * dk_dr2 * g0, k + m[1] * dk_dr2 * g1,           //
        dz_dr2 * g0, dz_dr2 * g1;
    if (detail::wants(d_ray_d_uv))
      detail::assign(d_ray_d_uv, detail::d_ray_d_uv_from_m(params_, d_ray_d_m));
    if (detail::wants(d_ray_d_params)) {
      // xi: k depends on it directly; alpha: through mz.
      const T dk_dxi = (mz - xi * r2 / q) / den_k;
      const T ds_dalpha = -r2 / s;
      const T dmz_dalpha = (-T(2) * alpha * r2 - mz * (s + alpha * ds_dalpha - T(1))) / den;
      const T dk_dalpha = dk_dmz * dmz_dalpha;
      Eigen::Matrix<T, 3, kNumParams> j;
      j.template leftCols<4>() = detail::d_ray_d_intrinsics(params_, m, d_ray_d_m);
      // d(k mz - xi)/dxi = mz dk_dxi - 1 = -r2 (1 + xi mz / q) / den_k, without the
      // cancellation near the centre.
      j.col(4) << m[0] * dk_dxi, m[1] * dk_dxi, -r2 * (T(1) + xi * mz / q) / den_k;
      j.col(5) << m[0] * dk_dalpha, m[1] * dk_dalpha, mz * dk_dalpha + k * dmz_dalpha;
      detail::assign(d_ray_d_params, j);
    }
  }

  // s2 > eps rather than >= 0 (r2 <= 1 / (2 alpha - 1)): on the rim itself d ray / d uv is
  // infinite. ray(2) is NaN where mz^2 overflows (alpha near 0.5, huge r2). num_k > 0: zero
  // only for |xi| = 1 where xi mz <= 0, pixels that are the image of no point (k = 0 put them
  // all on the axis, and mz = 0 made the Jacobian NaN).
  return params_valid() && detail::image_norm2_in_range(r2) &&
         (alpha <= T(0.5) || s2 > detail::epsilon<T>()) && num_k > T(0) &&
         detail::is_finite(ray(2));
}

}  // namespace fishproj
