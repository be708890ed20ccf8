// fishproj — wide-angle camera geometry. BSD-3-Clause.
#pragma once

#include <Eigen/Core>
#include <cstddef>

#include "fishproj/camera/common.hpp"

namespace fishproj {

/// \brief Pinhole (PH) camera, parameters \f$[f_x, f_y, c_x, c_y]\f$.
///
/// Projection of \f$\mathbf{p} = (x, y, z)^\top\f$:
/// \f[ \pi(\mathbf{p}) = \begin{pmatrix} f_x\, x / z + c_x \\ f_y\, y / z + c_y \end{pmatrix},
///     \qquad \Omega = \{\mathbf{p} \mid z > \epsilon \lVert \mathbf{p} \rVert\}, \f]
/// i.e. the open half space in front of the camera (rays less than 90° off the axis), with
/// \f$\epsilon\f$ the machine epsilon of \p T so that the test does not depend on the scale of
/// \f$\mathbf{p}\f$.
///
/// Unprojection of \f$\mathbf{u} = (u, v)^\top\f$, with \f$m_x = (u - c_x)/f_x\f$,
/// \f$m_y = (v - c_y)/f_y\f$:
/// \f[ \pi^{-1}(\mathbf{u}) = \frac{(m_x, m_y, 1)^\top}{\sqrt{m_x^2 + m_y^2 + 1}}, \f]
/// defined on the whole image plane.
///
/// Validity: both functions return false when the parameters are out of range
/// (\f$f_x, f_y \notin [10^{-6}, 10^{12}]\f$, \f$|c_x|, |c_y| > 10^{12}\f$ or any parameter not
/// finite), when an input coordinate is NaN or infinite, when the input's magnitude is beyond what
/// T represents with full precision
/// (\f$\lVert\mathbf{p}\rVert^2\f$ outside detail::point_norm2_in_range(), for double
/// \f$7\cdot10^{-139} \le \lVert\mathbf{p}\rVert \le 10^{146}\f$;
/// \f$m_x^2 + m_y^2\f$ outside detail::image_norm2_in_range()), or when the input is outside
/// the domain above. When true, the outputs and Jacobians are finite. When false the outputs
/// (and any requested Jacobians) are still written with the closed-form expressions evaluated
/// at the input; they may be non-finite and must not be used.
///
/// \tparam T float, double, ceres::Jet, or any scalar with the usual operators.
template <class T>
class Pinhole {
 public:
  using Scalar = T;
  static constexpr int kNumParams = 4;
  using Params = Eigen::Matrix<T, kNumParams, 1>;
  static constexpr const char* kName = "pinhole";

  /// Unit focal lengths, principal point at the origin.
  Pinhole() : params_(T(1), T(1), T(0), T(0)) {}
  explicit Pinhole(const Params& params) : params_(params) {}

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
bool Pinhole<T>::project(const Eigen::MatrixBase<D1>& point, Eigen::MatrixBase<D2>& uv,
                         J1 d_uv_d_point, J2 d_uv_d_params) const {
  detail::check_jacobian_shape<2, 3, J1>();
  detail::check_jacobian_shape<2, kNumParams, J2>();
  using std::sqrt;
  const T x = T(point(0)), y = T(point(1)), z = T(point(2));
  const T z_inv = T(1) / z;
  const T mx = x * z_inv, my = y * z_inv;
  detail::write_pixel(params_, mx, my, uv);

  if (detail::wants(d_uv_d_point)) {
    Eigen::Matrix<T, 2, 3> d_m;
    d_m << z_inv, T(0), -mx * z_inv,  //
        T(0), z_inv, -my * z_inv;
    detail::write_d_uv_d_point(params_, d_m, d_uv_d_point);
  }
  if (detail::wants(d_uv_d_params)) detail::write_d_uv_d_intrinsics(mx, my, d_uv_d_params);

  const T d2 = x * x + y * y + z * z;
  return params_valid() && detail::point_norm2_in_range(d2) && z > detail::epsilon<T>() * sqrt(d2);
}

template <class T>
template <class D1, class D2, class J1, class J2>
bool Pinhole<T>::unproject(const Eigen::MatrixBase<D1>& uv, Eigen::MatrixBase<D2>& ray,
                           J1 d_ray_d_uv, J2 d_ray_d_params) const {
  detail::check_jacobian_shape<3, 2, J1>();
  detail::check_jacobian_shape<3, kNumParams, J2>();
  using std::sqrt;
  const Eigen::Matrix<T, 2, 1> m = detail::normalized(params_, uv);
  const T r2 = m[0] * m[0] + m[1] * m[1];
  const T n = T(1) / sqrt(r2 + T(1));
  ray(0) = m[0] * n;
  ray(1) = m[1] * n;
  ray(2) = n;

  if (detail::wants(d_ray_d_uv) || detail::wants(d_ray_d_params)) {
    // d(m, 1)/|(m, 1)| / dm = n [I; 0] - n^3 (m, 1) m^T, with n - n^3 mx^2 = n^3 (my^2 + 1)
    // written without the cancellation that costs digits far off the axis, and n^3 applied
    // as n (n^2 ...) so that it does not underflow there.
    const T n2 = n * n;
    const T mxy = -n2 * m[0] * m[1];
    Eigen::Matrix<T, 3, 2> d_ray_d_m;
    d_ray_d_m << n * (n2 * (m[1] * m[1] + T(1))), n * mxy,  //
        n * mxy, n * (n2 * (m[0] * m[0] + T(1))),           //
        -n * (n2 * m[0]), -n * (n2 * m[1]);
    if (detail::wants(d_ray_d_uv))
      detail::assign(d_ray_d_uv, detail::d_ray_d_uv_from_m(params_, d_ray_d_m));
    if (detail::wants(d_ray_d_params))
      detail::assign(d_ray_d_params, detail::d_ray_d_intrinsics(params_, m, d_ray_d_m));
  }
  return params_valid() && detail::image_norm2_in_range(r2);
}

}  // namespace fishproj
