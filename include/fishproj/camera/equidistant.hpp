// fishproj — wide-angle camera geometry. BSD-3-Clause.
#pragma once

#include <Eigen/Core>
#include <cstddef>

#include "fishproj/camera/common.hpp"

namespace fishproj {

/// \brief Equidistant fisheye (EF) camera, parameters \f$[f_x, f_y, c_x, c_y]\f$: the image
/// radius grows linearly with the angle off the optical axis (C. Hughes et al., "Accuracy of
/// fish-eye lens models", Applied Optics 49(17), 2010, Eq. (3); OpenCV's fisheye model with
/// \f$k_1 = \dots = k_4 = 0\f$).
///
/// With \f$\rho = \sqrt{x^2 + y^2}\f$ and \f$\theta = \operatorname{atan2}(\rho, z)\f$ (atan2,
/// so that points more than 90° off the axis project correctly):
/// \f[ \pi(\mathbf{p}) = \begin{pmatrix} f_x\, \theta\, x / \rho + c_x
///     \\ f_y\, \theta\, y / \rho + c_y \end{pmatrix}, \qquad
///     \Omega = \{\mathbf{p} \ne 0 \mid \theta < \pi\}. \f]
/// On the axis \f$\theta / \rho \to 1 / z\f$; where \f$(\rho / z)^2 < \sqrt{\epsilon}\f$ the
/// factor and its derivative are taken from the series
/// \f$\theta / \rho = \frac{1}{z}\left(1 - \frac{t}{3} + \frac{t^2}{5}\right)\f$,
/// \f$t = \rho^2 / z^2\f$, so values and Jacobians stay finite (and exact to rounding) there.
///
/// Unprojection, with \f$\mathbf{m} = ((u - c_x)/f_x, (v - c_y)/f_y)\f$ and
/// \f$\theta = \lVert \mathbf{m} \rVert\f$:
/// \f[ \pi^{-1}(\mathbf{u}) = \left(\frac{\sin\theta}{\theta}\, \mathbf{m},\; \cos\theta\right),
///     \qquad \Theta = \{\mathbf{u} \mid \theta < \pi\}, \f]
/// with \f$\sin\theta / \theta\f$ from its series where \f$\theta^2 < \sqrt{\epsilon}\f$.
///
/// Validity: false for out-of-range parameters (\f$f_x, f_y \notin [10^{-6}, 10^{12}]\f$, \f$|c_x|,
/// |c_y| > 10^{12}\f$ or not finite), NaN or infinite inputs, points whose magnitude T cannot
/// square with full precision (the origin among them; see detail::point_norm2_in_range()), and
/// inputs outside \f$\Omega\f$ / \f$\Theta\f$ (the points straight behind the camera, \f$\theta =
/// \pi\f$, and those within \f$\epsilon \lVert \mathbf{p} \rVert\f$ of that axis are excluded:
/// their image is the rim circle). When true, the outputs and Jacobians are finite. When false, the
/// outputs (and requested Jacobians) are still written with the closed-form expressions evaluated
/// at the input; they may be non-finite and must not be used.
template <class T>
class Equidistant {
 public:
  using Scalar = T;
  static constexpr int kNumParams = 4;
  using Params = Eigen::Matrix<T, kNumParams, 1>;
  static constexpr const char* kName = "equidistant";

  /// Unit focal lengths, principal point at the origin.
  Equidistant() : params_(T(1), T(1), T(0), T(0)) {}
  explicit Equidistant(const Params& params) : params_(params) {}

  const Params& params() const { return params_; }
  Params& params() { return params_; }
  /// True when all parameters are finite, fx, fy in [1e-6, 1e12] and |cx|, |cy| <= 1e12.
  bool params_valid() const { return detail::intrinsics_valid(params_); }

  /// Projects a 3D point to pixels; optional 2x3 and 2x4 Jacobians.
  template <class D1, class D2, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  bool project(const Eigen::MatrixBase<D1>& point, Eigen::MatrixBase<D2>& uv,
               J1 d_uv_d_point = nullptr, J2 d_uv_d_params = nullptr) const;

  /// Unprojects a pixel to a unit ray; optional 3x2 and 3x4 Jacobians.
  template <class D1, class D2, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  bool unproject(const Eigen::MatrixBase<D1>& uv, Eigen::MatrixBase<D2>& ray,
                 J1 d_ray_d_uv = nullptr, J2 d_ray_d_params = nullptr) const;

 private:
  Params params_;
};

// ---------------------------------------------------------------------------------------------

template <class T>
template <class D1, class D2, class J1, class J2>
bool Equidistant<T>::project(const Eigen::MatrixBase<D1>& point, Eigen::MatrixBase<D2>& uv,
                             J1 d_uv_d_point, J2 d_uv_d_params) const {
  detail::check_jacobian_shape<2, 3, J1>();
  detail::check_jacobian_shape<2, kNumParams, J2>();
  const T x = T(point(0)), y = T(point(1)), z = T(point(2));
  const T rho2 = x * x + y * y;
  const T d2 = rho2 + z * z;
  const detail::OffAxis<T> a = detail::off_axis(x, y, z);  // g = theta / rho
  const T mx = a.g * x, my = a.g * y;
  detail::write_pixel(params_, mx, my, uv);

  if (detail::wants(d_uv_d_point)) {
    // The radial slope of g (x, y) is dtheta / drho = r.
    Eigen::Matrix<T, 2, 3> d_m;
    d_m.template leftCols<2>() = detail::radial_jacobian(a, a.g, a.w, a.r);
    d_m.col(2) << -x / d2, -y / d2;
    detail::write_d_uv_d_point(params_, d_m, d_uv_d_point);
  }
  if (detail::wants(d_uv_d_params)) detail::write_d_uv_d_intrinsics(mx, my, d_uv_d_params);

  // theta < pi, with the points within eps |p| of the negative axis excluded: their image is
  // the rim circle and their Jacobian ~ 1 / rho.
  const T eps = detail::epsilon<T>();
  return params_valid() && detail::point_norm2_in_range(d2) && (z > T(0) || rho2 > eps * eps * d2);
}

template <class T>
template <class D1, class D2, class J1, class J2>
bool Equidistant<T>::unproject(const Eigen::MatrixBase<D1>& uv, Eigen::MatrixBase<D2>& ray,
                               J1 d_ray_d_uv, J2 d_ray_d_params) const {
  detail::check_jacobian_shape<3, 2, J1>();
  detail::check_jacobian_shape<3, kNumParams, J2>();
  using std::cos;
  using std::sin;
  using std::sqrt;
  const Eigen::Matrix<T, 2, 1> m = detail::normalized(params_, uv);
  const T t = m[0] * m[0] + m[1] * m[1];  // theta^2

  // s = sin(theta) / theta, c = cos(theta), k = 2 ds/dt.
  T s, c, k;
  if (t < detail::series_threshold_sq<T>()) {
    // Series at the centre: sqrt(t) would give NaN derivatives at t = 0.
    s = T(1) + t * (T(-1) / T(6) + t / T(120));
    c = T(1) + t * (T(-1) / T(2) + t / T(24));
    k = T(-1) / T(3) + t / T(30);
  } else {
    const T theta = sqrt(t);
    s = sin(theta) / theta;
    c = cos(theta);
    k = (c - s) / t;
  }
  ray(0) = s * m[0];
  ray(1) = s * m[1];
  ray(2) = c;

  if (detail::wants(d_ray_d_uv) || detail::wants(d_ray_d_params)) {
    // d(s m)/dm = s I + k m m^T, d(cos theta)/dm = -s m^T.
    Eigen::Matrix<T, 3, 2> d_ray_d_m;
    d_ray_d_m << s + k * m[0] * m[0], k * m[0] * m[1],  //
        k * m[0] * m[1], s + k * m[1] * m[1],           //
        -s * m[0], -s * m[1];
    if (detail::wants(d_ray_d_uv))
      detail::assign(d_ray_d_uv, detail::d_ray_d_uv_from_m(params_, d_ray_d_m));
    if (detail::wants(d_ray_d_params))
      detail::assign(d_ray_d_params, detail::d_ray_d_intrinsics(params_, m, d_ray_d_m));
  }
  const T pi = T(double(EIGEN_PI));
  return params_valid() && detail::is_finite(t) && t < pi * pi;
}

}  // namespace fishproj
