// fishproj — wide-angle camera geometry. BSD-3-Clause.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>  // inverse()
#include <cstddef>

#include "fishproj/camera/common.hpp"
#include "fishproj/camera/detail/radtan.hpp"

namespace fishproj {

/// \brief Omnidirectional camera of Mei and Rives, the unified model with radial-tangential
/// distortion, parameters \f$[f_x, f_y, c_x, c_y, \xi, k_1, k_2, p_1, p_2]\f$ — Kalibr's
/// `omni` + `radtan` and OpenCV's `cv::omnidir` (without skew).
///
/// C. Mei, P. Rives, "Single View Point Omnidirectional Camera Calibration from Planar
/// Grids", ICRA 2007, Sec. III: the point goes to the unit sphere and through a pinhole
/// \f$\xi\f$ behind its centre, \f$d = \lVert\mathbf{p}\rVert\f$,
/// \f[ (x', y') = \frac{(x, y)}{z + \xi d}, \f]
/// then the distortion of detail::RadTan with \f$k_3 = 0\f$ (see PinholeRadTan) to
/// \f$(x'', y'')\f$, and \f$\pi(\mathbf{p}) = (f_x x'' + c_x, f_y y'' + c_y)\f$.
/// \f[ \Omega = \{\mathbf{p} \mid z > -w d\},\quad w = \min(\xi, 1/\xi), \f]
/// intersected with the part where the distortion is one-to-one (as PinholeRadTan's).
/// Without distortion it is the unified model: UnifiedCamera with \f$\alpha = \xi / (1 + \xi)\f$,
/// \f$f_x^{\mathrm{UCM}} = f_x / (1 + \xi)\f$.
///
/// Unprojection: \f$(x', y')\f$ from \f$\mathbf{m} = ((u - c_x)/f_x, (v - c_y)/f_y)\f$ by
/// Newton's method (detail::RadTan::undistort, failure reported), then, with
/// \f$r^2 = x'^2 + y'^2\f$, the lift to the unit sphere (Mei, Eq. (6))
/// \f[ f = \frac{\xi + \sqrt{1 + (1 - \xi^2) r^2}}{1 + r^2},\qquad
///     \pi^{-1}(\mathbf{u}) = (f x', f y', f - \xi),\qquad
///     \Theta = \{\xi \le 1 \;\lor\; r^2 \le 1 / (\xi^2 - 1)\}, \f]
/// a unit ray by construction; less an ulp at the rim, where the Jacobian is infinite.
///
/// Validity: false for out-of-range parameters (\f$f_x, f_y \le 0\f$, \f$\xi \notin [0, 1000]\f$,
/// a distortion coefficient beyond \f$\pm 1000\f$, or any parameter not finite), NaN or infinite
/// inputs, inputs whose magnitude T cannot square with full precision, and inputs outside
/// \f$\Omega\f$ / \f$\Theta\f$ (and \f$z + \xi d \le \epsilon d\f$). When true, the outputs and
/// Jacobians are finite. When false the outputs (and requested Jacobians) are still written; they
/// may be non-finite and must not be used.
///
/// \tparam T float, double, ceres::Jet, or any scalar with the usual operators.
template <class T>
class Omnidirectional {
 public:
  using Scalar = T;
  static constexpr int kNumParams = 9;
  using Params = Eigen::Matrix<T, kNumParams, 1>;
  static constexpr const char* kName = "omni";

  /// Unit focal lengths, principal point at the origin, xi = 0, no distortion (a pinhole).
  Omnidirectional() { params_ << T(1), T(1), T(0), T(0), T(0), T(0), T(0), T(0), T(0); }
  explicit Omnidirectional(const Params& params) : params_(params) {}

  const Params& params() const { return params_; }
  Params& params() { return params_; }
  /// The largest xi taken: 1000 (mirrors and fisheye lenses have xi of order 1). It keeps xi |p|
  /// finite for every point in range, in float too (xi = 1.6e31 made z + xi |p| infinite and a
  /// valid point's Jacobian NaN).
  static T max_xi() { return T(1000); }
  /// The largest |k_i|, |p_i| taken: 1000 (detail::RadTan::max_coefficient()).
  static T max_coefficient() { return detail::RadTan<T>::max_coefficient(); }
  /// True when fx, fy > 0, 0 <= xi <= max_xi(), every |k_i|, |p_i| <= max_coefficient() and all
  /// parameters are finite.
  bool params_valid() const {
    return detail::intrinsics_valid(params_) && params_[4] >= T(0) && params_[4] <= max_xi() &&
           detail::RadTan<T>::coefficients_valid(params_, 5, 4);
  }

  /// Projects a 3D point to pixels; optional 2x3 and 2x9 Jacobians.
  template <class D1, class D2, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  bool project(const Eigen::MatrixBase<D1>& point, Eigen::MatrixBase<D2>& uv,
               J1 d_uv_d_point = nullptr, J2 d_uv_d_params = nullptr) const;

  /// Unprojects a pixel to a unit ray; optional 3x2 and 3x9 Jacobians.
  template <class D1, class D2, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  bool unproject(const Eigen::MatrixBase<D1>& uv, Eigen::MatrixBase<D2>& ray,
                 J1 d_ray_d_uv = nullptr, J2 d_ray_d_params = nullptr) const;

  /// The w of the projection domain: a point is projectable iff z > -w * |p| (and the
  /// distortion is one-to-one there).
  T projection_bound() const {
    const T xi = params_[4];
    return xi <= T(1) ? xi : T(1) / xi;
  }

  /// The distortion of the normalised coordinates (k3 = 0).
  detail::RadTan<T> distortion() const {
    detail::RadTan<T> d;
    d.c << params_[5], params_[6], params_[7], params_[8], T(0);
    return d;
  }

 private:
  Params params_;
};

// ---------------------------------------------------------------------------------------------

template <class T>
template <class D1, class D2, class J1, class J2>
bool Omnidirectional<T>::project(const Eigen::MatrixBase<D1>& point, Eigen::MatrixBase<D2>& uv,
                                 J1 d_uv_d_point, J2 d_uv_d_params) const {
  detail::check_jacobian_shape<2, 3, J1>();
  detail::check_jacobian_shape<2, kNumParams, J2>();
  using std::sqrt;
  const T x = T(point(0)), y = T(point(1)), z = T(point(2));
  const T xi = params_[4];
  const detail::RadTan<T> dist = distortion();
  const T rho2 = x * x + y * y;
  const T n2 = rho2 + z * z;
  const T d = sqrt(n2);
  // Behind the camera (z < 0, a mirror's or a wide lens's rays) z + xi d cancels; there the
  // form (xi^2 rho^2 + (xi^2 - 1) z^2) / (xi d - z) (a ray 1e-7 from the negative axis with
  // xi = 1 once came back 3 % off its pixel). Likewise d den / d z = 1 + xi z / d.
  // den = den_num / den_den, in one division with its inverse.
  const bool back = z < T(0);
  const T den_num = back ? xi * xi * rho2 + (xi * xi - T(1)) * z * z : z + xi * d;
  const T den_den = back ? xi * d - z : T(1);  // > 0
  const T den_inv = den_den / den_num;
  const Eigen::Matrix<T, 2, 1> p(x * den_inv, y * den_inv);
  const Eigen::Matrix<T, 2, 1> m = dist.distort(p);
  detail::write_pixel(params_, m[0], m[1], uv);
  const Eigen::Matrix<T, 2, 2> j_dist = dist.d_point(p);

  if (detail::wants(d_uv_d_point)) {
    // d den / d p = (xi x / d, xi y / d, 1 + xi z / d).
    const T c = xi / d * den_inv;
    const T dden_dz =
        back ? (rho2 + (T(1) - xi * xi) * z * z) / (d * (d - xi * z)) : T(1) + xi * z / d;
    const T e = dden_dz * den_inv;
    Eigen::Matrix<T, 2, 3> d_p;
    d_p << den_inv - p[0] * x * c, -p[0] * y * c, -p[0] * e,  //
        -p[1] * x * c, den_inv - p[1] * y * c, -p[1] * e;
    detail::write_d_uv_d_point(params_, Eigen::Matrix<T, 2, 3>(j_dist * d_p), d_uv_d_point);
  }
  if (detail::wants(d_uv_d_params)) {
    const Eigen::Matrix<T, 2, 1> f(params_[0], params_[1]);
    const Eigen::Matrix<T, 2, 1> dm_dxi = j_dist * (p * (-d * den_inv));
    Eigen::Matrix<T, 2, kNumParams> j;
    j.template leftCols<4>() << m[0], T(0), T(1), T(0),  //
        T(0), m[1], T(0), T(1);
    j.col(4) = f.asDiagonal() * dm_dxi;
    j.template rightCols<4>() = f.asDiagonal() * dist.d_coeffs(p).template leftCols<4>();
    detail::assign(d_uv_d_params, j);
  }

  return params_valid() && detail::point_norm2_in_range(n2) && z > -projection_bound() * d &&
         den_num > detail::epsilon<T>() * d * den_den && dist.valid_at(p, j_dist) &&
         detail::image_norm2_in_range(m.squaredNorm());  // as unproject() requires
}

template <class T>
template <class D1, class D2, class J1, class J2>
bool Omnidirectional<T>::unproject(const Eigen::MatrixBase<D1>& uv, Eigen::MatrixBase<D2>& ray,
                                   J1 d_ray_d_uv, J2 d_ray_d_params) const {
  detail::check_jacobian_shape<3, 2, J1>();
  detail::check_jacobian_shape<3, kNumParams, J2>();
  using std::sqrt;
  const T xi = params_[4];
  const detail::RadTan<T> dist = distortion();
  const Eigen::Matrix<T, 2, 1> m = detail::normalized(params_, uv);
  bool ok = params_valid() && detail::image_norm2_in_range(m.squaredNorm());
  Eigen::Matrix<T, 2, 1> p;
  Eigen::Matrix<T, 2, 2> j_dist;
  ok = dist.undistort(m, p, j_dist) && ok;
  const T r2 = p.squaredNorm();
  const T q2 = T(1) + (T(1) - xi * xi) * r2;  // >= 0 exactly on Theta
  const T q = sqrt(q2);
  const T den = T(1) + r2;
  const T f = (xi + q) / den;
  ray(0) = f * p[0];
  ray(1) = f * p[1];
  // f - xi = (1 - xi^2 r2) / (q + xi r2): without the cancellation of f - xi, which for a large
  // xi (f ~ xi) left z with an error of eps xi (a float ray 1e-5 off unit length at xi = 240).
  ray(2) = (T(1) - xi * xi * r2) / (q + xi * r2);

  if (detail::wants(d_ray_d_uv) || detail::wants(d_ray_d_params)) {
    const T df_dr2 = ((T(1) - xi * xi) / (T(2) * q) - f) / den;
    const T g0 = T(2) * p[0] * df_dr2, g1 = T(2) * p[1] * df_dr2;
    Eigen::Matrix<T, 3, 2> d_ray_d_p;
    d_ray_d_p << f + p[0] * g0, p[0] * g1,  //
        p[1] * g0, f + p[1] * g1,           //
        g0, g1;
    const Eigen::Matrix<T, 3, 2> d_ray_d_m = d_ray_d_p * j_dist.inverse();
    if (detail::wants(d_ray_d_uv))
      detail::assign(d_ray_d_uv, detail::d_ray_d_uv_from_m(params_, d_ray_d_m));
    if (detail::wants(d_ray_d_params)) {
      // df/dxi = (1 - xi r2 / q) / (1 + r2); d(f - xi)/dxi without the cancellation.
      const T df_dxi = (T(1) - xi * r2 / q) / den;
      Eigen::Matrix<T, 3, kNumParams> j;
      j.template leftCols<4>() = detail::d_ray_d_intrinsics(params_, m, d_ray_d_m);
      j.col(4) << p[0] * df_dxi, p[1] * df_dxi, -r2 * (T(1) + xi / q) / den;
      j.template rightCols<4>() = -d_ray_d_m * dist.d_coeffs(p).template leftCols<4>();
      detail::assign(d_ray_d_params, j);
    }
  }
  // q2 > eps rather than >= 0: on the rim itself d ray / d uv is infinite.
  return ok && (xi <= T(1) || q2 > detail::epsilon<T>()) && detail::is_finite(ray(2));
}

}  // namespace fishproj
