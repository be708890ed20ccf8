// fishproj — wide-angle camera geometry. BSD-3-Clause.
#pragma once

#include <Eigen/Core>
#include <cstddef>

#include "fishproj/camera/common.hpp"

namespace fishproj {

/// \brief Equidistant cylindrical (EC) camera, parameters \f$[f_x, f_y, c_x, c_y]\f$: the
/// longitude/latitude (equirectangular) map about the camera's y axis (D. Plaut et al., CVPR-W
/// 2021): u follows the azimuth, v the elevation, so the whole sphere fits in one image.
///
/// With \f$\varphi = \operatorname{atan2}(x, z)\f$, \f$r = \sqrt{x^2 + z^2}\f$ and
/// \f$\psi = \operatorname{atan2}(y, r)\f$:
/// \f[ \pi(\mathbf{p}) = \begin{pmatrix} f_x\, \varphi + c_x \\ f_y\, \psi + c_y \end{pmatrix},
///     \qquad \Omega = \{\mathbf{p} \mid r > \epsilon \lVert \mathbf{p} \rVert\}: \f]
/// every direction except the two poles \f$\pm y\f$, where the azimuth (and so the image
/// point) is undefined and the Jacobian is singular. \f$\epsilon\f$ is the machine epsilon of
/// \p T.
///
/// Unprojection, with \f$\varphi = (u - c_x)/f_x\f$, \f$\psi = (v - c_y)/f_y\f$:
/// \f[ \pi^{-1}(\mathbf{u}) = (\sin\varphi\cos\psi,\; \sin\psi,\; \cos\varphi\cos\psi)^\top,
///     \qquad \Theta = \{\mathbf{u} \mid |\varphi| \le \pi,\ |\psi| \le \pi / 2\}. \f]
///
/// Validity: false for out-of-range parameters (\f$f_x, f_y \notin [10^{-6}, 10^{12}]\f$, \f$|c_x|,
/// |c_y| > 10^{12}\f$ or not finite), NaN or infinite inputs, points whose magnitude T cannot
/// square with full precision (the origin among them; detail::point_norm2_in_range()), and inputs
/// outside \f$\Omega\f$ / \f$\Theta\f$. When true, the outputs and Jacobians are finite. When
/// false, the outputs (and requested Jacobians) are still written with the closed-form expressions
/// evaluated at the input; they may be non-finite and must not be used.
template <class T>
class EquidistantCylindrical {
 public:
  using Scalar = T;
  static constexpr int kNumParams = 4;
  using Params = Eigen::Matrix<T, kNumParams, 1>;
  static constexpr const char* kName = "ec";

  /// Unit focal lengths, principal point at the origin.
  EquidistantCylindrical() : params_(T(1), T(1), T(0), T(0)) {}
  explicit EquidistantCylindrical(const Params& params) : params_(params) {}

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
bool EquidistantCylindrical<T>::project(const Eigen::MatrixBase<D1>& point,
                                        Eigen::MatrixBase<D2>& uv, J1 d_uv_d_point,
                                        J2 d_uv_d_params) const {
  detail::check_jacobian_shape<2, 3, J1>();
  detail::check_jacobian_shape<2, kNumParams, J2>();
  using std::atan2;
  using std::sqrt;
  const T x = T(point(0)), y = T(point(1)), z = T(point(2));
  const T r2 = x * x + z * z;
  const T r = sqrt(r2);
  const T d2 = r2 + y * y;
  const T mx = atan2(x, z), my = atan2(y, r);
  detail::write_pixel(params_, mx, my, uv);

  if (detail::wants(d_uv_d_point)) {
    // dpsi/dr = -y / d2, dr/dx = x / r; products ordered so that no intermediate overflows
    // next to the poles of small or large points.
    const T r_inv = T(1) / r;
    const T ex = x * r_inv, ez = z * r_inv, c = -y / d2;
    Eigen::Matrix<T, 2, 3> d_m;
    d_m << ez * r_inv, T(0), -ex * r_inv,  //
        ex * c, r / d2, ez * c;
    detail::write_d_uv_d_point(params_, d_m, d_uv_d_point);
  }
  if (detail::wants(d_uv_d_params)) detail::write_d_uv_d_intrinsics(mx, my, d_uv_d_params);

  return params_valid() && detail::point_norm2_in_range(d2) && r > detail::epsilon<T>() * sqrt(d2);
}

template <class T>
template <class D1, class D2, class J1, class J2>
bool EquidistantCylindrical<T>::unproject(const Eigen::MatrixBase<D1>& uv,
                                          Eigen::MatrixBase<D2>& ray, J1 d_ray_d_uv,
                                          J2 d_ray_d_params) const {
  detail::check_jacobian_shape<3, 2, J1>();
  detail::check_jacobian_shape<3, kNumParams, J2>();
  using std::abs;
  using std::cos;
  using std::sin;
  const Eigen::Matrix<T, 2, 1> m = detail::normalized(params_, uv);
  const T phi = m[0], psi = m[1];
  const T sp = sin(phi), cp = cos(phi), ss = sin(psi), cs = cos(psi);
  ray(0) = sp * cs;
  ray(1) = ss;
  ray(2) = cp * cs;

  if (detail::wants(d_ray_d_uv) || detail::wants(d_ray_d_params)) {
    Eigen::Matrix<T, 3, 2> d_ray_d_m;
    d_ray_d_m << cp * cs, -sp * ss,  //
        T(0), cs,                    //
        -sp * cs, -cp * ss;
    if (detail::wants(d_ray_d_uv))
      detail::assign(d_ray_d_uv, detail::d_ray_d_uv_from_m(params_, d_ray_d_m));
    if (detail::wants(d_ray_d_params))
      detail::assign(d_ray_d_params, detail::d_ray_d_intrinsics(params_, m, d_ray_d_m));
  }
  return params_valid() && detail::is_finite(phi) && detail::is_finite(psi) &&
         abs(phi) <= T(double(EIGEN_PI)) && abs(psi) <= T(double(EIGEN_PI) / 2);
}

}  // namespace fishproj
