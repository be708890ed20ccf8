// fishproj — wide-angle camera geometry. BSD-3-Clause.
#pragma once

#include <Eigen/Core>
#include <cstddef>

#include "fishproj/camera/common.hpp"
#include "fishproj/camera/detail/unit_jacobian.hpp"

namespace fishproj {

/// \brief Field-of-view camera (FOV), parameters \f$[f_x, f_y, c_x, c_y, w]\f$ (basalt's
/// order; Kalibr's `pinhole` + `fov` distortion with the same \f$w\f$).
///
/// F. Devernay, O. Faugeras, "Straight lines have to be straight", Machine Vision and
/// Applications 13(1), 2001, Eqs. (13)-(14): the image radius is
/// \f$r_d = \frac{1}{w} \arctan\left(2 r_u \tan\frac{w}{2}\right)\f$ of the pinhole radius
/// \f$r_u = \rho / z\f$, \f$\rho = \sqrt{x^2 + y^2}\f$. Written with atan2, so that it holds
/// beyond 90° (the form basalt uses), with \f$t = \tan(w/2)\f$:
/// \f[ a = \operatorname{atan2}(2 t \rho, z),\qquad
///     \pi(\mathbf{p}) = \begin{pmatrix} f_x\, \frac{a}{w \rho}\, x + c_x
///     \\ f_y\, \frac{a}{w \rho}\, y + c_y \end{pmatrix},\qquad
///     \Omega = \{\mathbf{p} \ne 0 \mid a < \pi\}, \f]
/// i.e. every ray but the negative axis. It is the equidistant projection of the point
/// \f$(2 t x, 2 t y, z)\f$ scaled by \f$1/w\f$, and computed so (the same on-axis series,
/// detail::off_axis()); \f$a\f$ grows monotonically with the off-axis angle, so the projection
/// is one-to-one on \f$\Omega\f$.
///
/// Unprojection, with \f$\mathbf{m} = ((u - c_x)/f_x, (v - c_y)/f_y)\f$,
/// \f$r_d = \lVert \mathbf{m} \rVert\f$ and \f$a = w r_d\f$:
/// \f[ \pi^{-1}(\mathbf{u}) = \frac{\mathbf{v}}{\lVert\mathbf{v}\rVert},\quad
///     \mathbf{v} = \left(\frac{\sin a}{2 t\, r_d}\, \mathbf{m},\; \cos a\right),\qquad
///     \Theta = \{\mathbf{u} \mid w r_d < \pi\}, \f]
/// with \f$\sin(a) / r_d = w\,\mathrm{sinc}(a)\f$ from its series where
/// \f$a^2 < \sqrt{\epsilon}\f$ (sin(a) / a would give NaN derivatives at the centre).
///
/// Validity: both functions return false when the parameters are out of range
/// (\f$f_x, f_y \le 0\f$, \f$w \notin [10^{-6}, \pi)\f$, or not finite), for NaN or infinite
/// inputs, points whose scaled point \f$\mathbf{p}_s = (2 t x, 2 t y, z)\f$ T cannot square with
/// full precision (the origin among them), points with \f$\mathbf{p}_s\f$ within
/// \f$\epsilon \lVert \mathbf{p}_s \rVert\f$ of the negative axis, and inputs outside
/// \f$\Omega\f$ / \f$\Theta\f$. When true, the outputs and Jacobians are finite. When false
/// the outputs (and requested Jacobians) are still written with the closed-form expressions
/// evaluated at the input; they may be non-finite and must not be used.
///
/// \tparam T float, double, ceres::Jet, or any scalar with the usual operators.
template <class T>
class FieldOfView {
 public:
  using Scalar = T;
  static constexpr int kNumParams = 5;
  using Params = Eigen::Matrix<T, kNumParams, 1>;
  static constexpr const char* kName = "fov";

  /// Unit focal lengths, principal point at the origin, w = 1.
  FieldOfView() { params_ << T(1), T(1), T(0), T(0), T(1); }
  explicit FieldOfView(const Params& params) : params_(params) {}

  const Params& params() const { return params_; }
  Params& params() { return params_; }
  /// The smallest w taken: 1e-6, where the model is a pinhole to 1e-12 (r_d = r_u (1 +
  /// w^2 (1/12 - r_u^2 / 3)) + O(w^4)); lenses have w near 1. Below it the pixels of points behind
  /// the camera (|m| up to pi / w) and their Jacobians (up to fx pi / w^2 with respect to w)
  /// overflow in float, and the scaled point (2 t x, 2 t y, z) of an ordinary point underflows
  /// (w = 9.5e-31 made a valid float pixel infinite).
  static T min_w() { return T(1e-6); }
  /// True when fx, fy > 0, min_w() <= w < pi and all parameters are finite.
  bool params_valid() const {
    return detail::intrinsics_valid(params_) && params_[4] >= min_w() &&
           params_[4] < T(double(EIGEN_PI));
  }

  /// Projects a 3D point to pixels; optional 2x3 and 2x5 Jacobians.
  template <class D1, class D2, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  bool project(const Eigen::MatrixBase<D1>& point, Eigen::MatrixBase<D2>& uv,
               J1 d_uv_d_point = nullptr, J2 d_uv_d_params = nullptr) const;

  /// Unprojects a pixel to a unit ray; optional 3x2 and 3x5 Jacobians.
  template <class D1, class D2, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  bool unproject(const Eigen::MatrixBase<D1>& uv, Eigen::MatrixBase<D2>& ray,
                 J1 d_ray_d_uv = nullptr, J2 d_ray_d_params = nullptr) const;

 private:
  Params params_;
};

// ---------------------------------------------------------------------------------------------

template <class T>
template <class D1, class D2, class J1, class J2>
bool FieldOfView<T>::project(const Eigen::MatrixBase<D1>& point, Eigen::MatrixBase<D2>& uv,
                             J1 d_uv_d_point, J2 d_uv_d_params) const {
  detail::check_jacobian_shape<2, 3, J1>();
  detail::check_jacobian_shape<2, kNumParams, J2>();
  using std::tan;
  const T x = T(point(0)), y = T(point(1)), z = T(point(2));
  const T w = params_[4];
  const T t2 = T(2) * tan(w / T(2));
  const T xs = t2 * x, ys = t2 * y;  // the scaled point (2 t x, 2 t y, z)
  const detail::OffAxis<T> a = detail::off_axis(xs, ys, z);
  const T w_inv = T(1) / w;
  const T gw = a.g * w_inv;  // m = gw (xs, ys)
  const T mx = gw * xs, my = gw * ys;
  detail::write_pixel(params_, mx, my, uv);

  const T rho2s = xs * xs + ys * ys, ps2 = rho2s + z * z;
  if (detail::wants(d_uv_d_point) || detail::wants(d_uv_d_params)) {
    // d(g (xs, ys)) / d(xs, ys) as the equidistant model's (detail::radial_jacobian), with
    // dg/dz = -1 / |ps|^2.
    const Eigen::Matrix<T, 2, 2> a_s = detail::radial_jacobian(a, a.g, a.w, a.r);
    if (detail::wants(d_uv_d_point)) {
      Eigen::Matrix<T, 2, 3> d_m;
      d_m.template leftCols<2>() = a_s * (t2 * w_inv);
      d_m.col(2) << -xs * w_inv / ps2, -ys * w_inv / ps2;
      detail::write_d_uv_d_point(params_, d_m, d_uv_d_point);
    }
    if (detail::wants(d_uv_d_params)) {
      // m = M(2 t x, 2 t y, z) / w with d(2t)/dw = 1 + t^2.
      const T dt2_dw = T(1) + t2 * t2 / T(4);
      const Eigen::Matrix<T, 2, 1> dm_dw = a_s * Eigen::Matrix<T, 2, 1>(x, y) * (dt2_dw * w_inv) -
                                           Eigen::Matrix<T, 2, 1>(mx, my) * w_inv;
      Eigen::Matrix<T, 2, kNumParams> j;
      j << mx, T(0), T(1), T(0), params_[0] * dm_dw[0],  //
          T(0), my, T(0), T(1), params_[1] * dm_dw[1];
      detail::assign(d_uv_d_params, j);
    }
  }

  // The equidistant model's validity for the scaled point, which is what is squared: a < pi,
  // without the points within eps |ps| of the negative axis.
  const T eps = detail::epsilon<T>();
  return params_valid() && detail::point_norm2_in_range(ps2) &&
         (z > T(0) || rho2s > eps * eps * ps2);
}

template <class T>
template <class D1, class D2, class J1, class J2>
bool FieldOfView<T>::unproject(const Eigen::MatrixBase<D1>& uv, Eigen::MatrixBase<D2>& ray,
                               J1 d_ray_d_uv, J2 d_ray_d_params) const {
  detail::check_jacobian_shape<3, 2, J1>();
  detail::check_jacobian_shape<3, kNumParams, J2>();
  using std::cos;
  using std::sin;
  using std::sqrt;
  using std::tan;
  const T w = params_[4];
  const Eigen::Matrix<T, 2, 1> m = detail::normalized(params_, uv);
  const T rd2 = m[0] * m[0] + m[1] * m[1];
  const T a2 = w * w * rd2;
  const T t2 = T(2) * tan(w / T(2));
  // sinc(a) = sin(a) / a and h(a) = (a cos a - sin a) / a^3 = sinc'(a) / a.
  T sinc, h, ca;
  if (a2 < detail::series_threshold_sq<T>()) {
    // sqrt(a2) would give NaN derivatives at the centre. The first neglected terms (a^6 / 5040,
    // a^6 / 45360, a^6 / 720) are below one ulp.
    sinc = T(1) + a2 * (T(-1) / T(6) + a2 / T(120));
    h = T(-1) / T(3) + a2 * (T(1) / T(30) - a2 / T(840));
    ca = T(1) + a2 * (T(-0.5) + a2 / T(24));
  } else {
    const T a = sqrt(a2);
    const T sa = sin(a);
    ca = cos(a);
    sinc = sa / a;
    h = (a * ca - sa) / (a2 * a);
  }
  const T s = w * sinc / t2;  // sin(a) / (2 t r_d)
  const Eigen::Matrix<T, 3, 1> v(s * m[0], s * m[1], ca);
  const T norm_inv = T(1) / sqrt(s * s * rd2 + ca * ca);
  ray(0) = v[0] * norm_inv;
  ray(1) = v[1] * norm_inv;
  ray(2) = v[2] * norm_inv;

  if (detail::wants(d_ray_d_uv) || detail::wants(d_ray_d_params)) {
    const Eigen::Matrix<T, 3, 1> r(ray(0), ray(1), ray(2));
    const Eigen::Matrix<T, 3, 3> p = detail::d_normalized(r, norm_inv);
    // ds/dm = k m with k = (ds/dr_d) / r_d = w^3 h / (2t); d cos(a) / dm = -w^2 sinc m.
    const T k = w * w * w * h / t2;
    const T l = -w * w * sinc;
    Eigen::Matrix<T, 3, 2> d_v_d_m;
    d_v_d_m << s + k * m[0] * m[0], k * m[0] * m[1],  //
        k * m[0] * m[1], s + k * m[1] * m[1],         //
        l * m[0], l * m[1];
    const Eigen::Matrix<T, 3, 2> d_ray_d_m = p * d_v_d_m;
    if (detail::wants(d_ray_d_uv))
      detail::assign(d_ray_d_uv, detail::d_ray_d_uv_from_m(params_, d_ray_d_m));
    if (detail::wants(d_ray_d_params)) {
      // s = sin(w r_d) / (2 t r_d): ds/dw = cos(a) / (2t) - s (1 + t^2) / (2t);
      // d cos(a) / dw = -sin(a) r_d = -w sinc rd2.
      const T dt2_dw = T(1) + t2 * t2 / T(4);
      const T ds_dw = (ca - s * dt2_dw) / t2;
      const Eigen::Matrix<T, 3, 1> dv_dw(ds_dw * m[0], ds_dw * m[1], -w * sinc * rd2);
      Eigen::Matrix<T, 3, kNumParams> j;
      j.template leftCols<4>() = detail::d_ray_d_intrinsics(params_, m, d_ray_d_m);
      j.col(4) = p * dv_dw;
      detail::assign(d_ray_d_params, j);
    }
  }
  const T pi = T(double(EIGEN_PI));
  return params_valid() && detail::image_norm2_in_range(rd2) && a2 < pi * pi;
}

}  // namespace fishproj
