// fishproj — wide-angle camera geometry. BSD-3-Clause.
#pragma once

#include <Eigen/Core>
#include <cstddef>

#include "fishproj/camera/common.hpp"

namespace fishproj {

/// \brief Central cylindrical (CC) camera, parameters \f$[f_x, f_y, c_x, c_y]\f$: rays from
/// the centre meet a cylinder around the camera's y axis (D. Plaut et al., "3D object detection
/// from a single fisheye image without a single fisheye training image", CVPR-W 2021).
///
/// With \f$\varphi = \operatorname{atan2}(x, z)\f$ and \f$r = \sqrt{x^2 + z^2}\f$:
/// \f[ \pi(\mathbf{p}) = \begin{pmatrix} f_x\, \varphi + c_x \\ f_y\, y / r + c_y \end{pmatrix},
///     \qquad \Omega = \{\mathbf{p} \mid r > \epsilon \lVert \mathbf{p} \rVert\}: \f]
/// all 360° around the axis, but rays along \f$\pm y\f$ (the cylinder axis) are unreachable,
/// as 90° off the axis is for a pinhole. \f$\epsilon\f$ is the machine epsilon of \p T.
///
/// Unprojection, with \f$\varphi = (u - c_x)/f_x\f$, \f$h = (v - c_y)/f_y\f$:
/// \f[ \pi^{-1}(\mathbf{u}) = \frac{(\sin\varphi,\; h,\; \cos\varphi)^\top}{\sqrt{1 + h^2}},
///     \qquad \Theta = \{\mathbf{u} \mid |\varphi| \le \pi\}. \f]
///
/// Validity: false for out-of-range parameters (\f$f_x, f_y \notin [10^{-6}, 10^{12}]\f$, \f$|c_x|,
/// |c_y| > 10^{12}\f$ or not finite), NaN or infinite inputs, inputs whose magnitude T cannot
/// square with full precision (the origin among them; detail::point_norm2_in_range(),
/// detail::image_norm2_in_range()), and inputs outside \f$\Omega\f$ / \f$\Theta\f$. When true, the
/// outputs and Jacobians are finite. When false, the outputs (and requested Jacobians) are still
/// written with the closed-form expressions evaluated at the input; they may be non-finite and must
/// not be used.
template <class T>
class CentralCylindrical {
 public:
  using Scalar = T;
  static constexpr int kNumParams = 4;
  using Params = Eigen::Matrix<T, kNumParams, 1>;
  static constexpr const char* kName = "cc";

  /// Unit focal lengths, principal point at the origin.
  CentralCylindrical() : params_(T(1), T(1), T(0), T(0)) {}
  explicit CentralCylindrical(const Params& params) : params_(params) {}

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
bool CentralCylindrical<T>::project(const Eigen::MatrixBase<D1>& point, Eigen::MatrixBase<D2>& uv,
                                    J1 d_uv_d_point, J2 d_uv_d_params) const {
  detail::check_jacobian_shape<2, 3, J1>();
  detail::check_jacobian_shape<2, kNumParams, J2>();
  using std::atan2;
  using std::sqrt;
  const T x = T(point(0)), y = T(point(1)), z = T(point(2));
  const T r2 = x * x + z * z;
  const T r = sqrt(r2);
  const T r_inv = T(1) / r;
  const T mx = atan2(x, z), my = y * r_inv;
  detail::write_pixel(params_, mx, my, uv);

  if (detail::wants(d_uv_d_point)) {
    // Products ordered so that no intermediate overflows next to the poles of small points.
    const T ex = x * r_inv, ez = z * r_inv, my_r = my * r_inv;
    Eigen::Matrix<T, 2, 3> d_m;
    d_m << ez * r_inv, T(0), -ex * r_inv,  //
        -ex * my_r, r_inv, -ez * my_r;
    detail::write_d_uv_d_point(params_, d_m, d_uv_d_point);
  }
  if (detail::wants(d_uv_d_params)) detail::write_d_uv_d_intrinsics(mx, my, d_uv_d_params);

  const T d2 = r2 + y * y;
  return params_valid() && detail::point_norm2_in_range(d2) && r > detail::epsilon<T>() * sqrt(d2);
}

template <class T>
template <class D1, class D2, class J1, class J2>
bool CentralCylindrical<T>::unproject(const Eigen::MatrixBase<D1>& uv, Eigen::MatrixBase<D2>& ray,
                                      J1 d_ray_d_uv, J2 d_ray_d_params) const {
  detail::check_jacobian_shape<3, 2, J1>();
  detail::check_jacobian_shape<3, kNumParams, J2>();
  using std::abs;
  using std::cos;
  using std::sin;
  using std::sqrt;
  const Eigen::Matrix<T, 2, 1> m = detail::normalized(params_, uv);
  const T phi = m[0], h = m[1];
  const T n = T(1) / sqrt(T(1) + h * h);
  const T sp = sin(phi), cp = cos(phi);
  ray(0) = sp * n;
  ray(1) = h * n;
  ray(2) = cp * n;

  if (detail::wants(d_ray_d_uv) || detail::wants(d_ray_d_params)) {
    // d(h n)/dh = n - h^2 n^3 = n^3, written without the cancellation at large |h|; n^3 h as
    // n (n (n h)), which does not underflow before the result does.
    const T n3 = n * n * n, n3h = n * (n * (n * h));
    Eigen::Matrix<T, 3, 2> d_ray_d_m;
    d_ray_d_m << cp * n, -sp * n3h,  //
        T(0), n3,                    //
        -sp * n, -cp * n3h;
    if (detail::wants(d_ray_d_uv))
      detail::assign(d_ray_d_uv, detail::d_ray_d_uv_from_m(params_, d_ray_d_m));
    if (detail::wants(d_ray_d_params))
      detail::assign(d_ray_d_params, detail::d_ray_d_intrinsics(params_, m, d_ray_d_m));
  }
  return params_valid() && detail::is_finite(phi) && detail::image_norm2_in_range(h * h) &&
         abs(phi) <= T(double(EIGEN_PI));
}

}  // namespace fishproj
