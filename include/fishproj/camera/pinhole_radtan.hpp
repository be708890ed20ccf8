// fishproj — wide-angle camera geometry. BSD-3-Clause.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>  // inverse()
#include <cstddef>

#include "fishproj/camera/common.hpp"
#include "fishproj/camera/detail/radtan.hpp"
#include "fishproj/camera/detail/unit_jacobian.hpp"

namespace fishproj {

/// \brief Pinhole camera with radial-tangential distortion, parameters
/// \f$[f_x, f_y, c_x, c_y, k_1, k_2, p_1, p_2, k_3]\f$ — OpenCV's standard model
/// (`cv::calibrateCamera` with 5 coefficients, in OpenCV's order); Kalibr's `pinhole` +
/// `radtan` is \f$k_3 = 0\f$.
///
/// D. C. Brown, "Decentering distortion of lenses", Photogrammetric Engineering 32(3), 1966;
/// the form of the OpenCV documentation (calib3d, "Detailed Description"). With
/// \f$(x', y') = (x / z, y / z)\f$, \f$r^2 = x'^2 + y'^2\f$,
/// \f$R = 1 + k_1 r^2 + k_2 r^4 + k_3 r^6\f$:
/// \f[ x'' = x' R + 2 p_1 x' y' + p_2 (r^2 + 2 x'^2),\qquad
///     y'' = y' R + p_1 (r^2 + 2 y'^2) + 2 p_2 x' y', \f]
/// \f[ \pi(\mathbf{p}) = (f_x x'' + c_x,\; f_y y'' + c_y). \f]
///
/// Domain: \f$z > \epsilon \lVert\mathbf{p}\rVert\f$ (as the pinhole) and the distortion
/// one-to-one about \f$(x', y')\f$: the radial map \f$r \mapsto r R(r^2)\f$ increasing on all of
/// \f$[0, r]\f$ — its slope \f$1 + 3 k_1 r^2 + 5 k_2 r^4 + 7 k_3 r^6\f$ is positive at \f$r^2\f$
/// and at its own turning points below \f$r^2\f$, which are the roots of a quadratic in
/// \f$r^2\f$, found in closed form — and the determinant of the 2x2 Jacobian of the distortion
/// positive at the point (the tangential terms, a few thousandths for real lenses, checked
/// locally). Beyond the first zero of the slope the polynomial folds back: a calibration is
/// only meaningful where it was fitted, usually well inside that radius.
///
/// Unprojection: \f$(x', y')\f$ solves \f$(x'', y'') = \mathbf{m}\f$,
/// \f$\mathbf{m} = ((u - c_x)/f_x, (v - c_y)/f_y)\f$, by Newton's method from
/// \f$(x', y') = \mathbf{m}\f$ (detail::RadTan::undistort: to one ulp, then one step more so
/// that ceres::Jet derivatives are those of the root); the ray is
/// \f$(x', y', 1) / \sqrt{1 + r^2}\f$. \f$\Theta\f$: the pixels for which the iteration
/// converged to a point of the domain above. Otherwise unproject() returns false rather than a
/// ray that does not project back to the pixel (OpenCV's cv::undistortPoints runs a fixed
/// number of fixed-point steps and returns whatever it reached).
///
/// Validity: false for out-of-range parameters (\f$f_x, f_y \le 0\f$, a coefficient beyond
/// \f$\pm 1000\f$, or any parameter not finite), NaN or infinite inputs, inputs whose magnitude T
/// cannot square with full precision, and inputs outside the domains above. When true, the outputs
/// and Jacobians are finite. When false the outputs (and requested Jacobians) are still written;
/// they may be non-finite and must not be used.
///
/// \tparam T float, double, ceres::Jet, or any scalar with the usual operators.
template <class T>
class PinholeRadTan {
 public:
  using Scalar = T;
  static constexpr int kNumParams = 9;
  using Params = Eigen::Matrix<T, kNumParams, 1>;
  static constexpr const char* kName = "radtan";

  /// Unit focal lengths, principal point at the origin, no distortion (a pinhole).
  PinholeRadTan() { params_ << T(1), T(1), T(0), T(0), T(0), T(0), T(0), T(0), T(0); }
  explicit PinholeRadTan(const Params& params) : params_(params) {}

  const Params& params() const { return params_; }
  Params& params() { return params_; }
  /// The largest |k_i|, |p_i| taken: 1000 (detail::RadTan::max_coefficient()).
  static T max_coefficient() { return detail::RadTan<T>::max_coefficient(); }
  /// True when fx, fy > 0, every |k_i|, |p_i| <= max_coefficient() and all parameters are
  /// finite.
  bool params_valid() const {
    return detail::intrinsics_valid(params_) &&
           detail::RadTan<T>::coefficients_valid(params_, 4, 5);
  }

  /// Projects a 3D point to pixels; optional 2x3 and 2x9 Jacobians.
  template <class D1, class D2, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  bool project(const Eigen::MatrixBase<D1>& point, Eigen::MatrixBase<D2>& uv,
               J1 d_uv_d_point = nullptr, J2 d_uv_d_params = nullptr) const;

  /// Unprojects a pixel to a unit ray; optional 3x2 and 3x9 Jacobians.
  template <class D1, class D2, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  bool unproject(const Eigen::MatrixBase<D1>& uv, Eigen::MatrixBase<D2>& ray,
                 J1 d_ray_d_uv = nullptr, J2 d_ray_d_params = nullptr) const;

  /// The distortion of normalised coordinates.
  detail::RadTan<T> distortion() const { return detail::RadTan<T>{params_.template segment<5>(4)}; }

 private:
  Params params_;
};

// ---------------------------------------------------------------------------------------------

template <class T>
template <class D1, class D2, class J1, class J2>
bool PinholeRadTan<T>::project(const Eigen::MatrixBase<D1>& point, Eigen::MatrixBase<D2>& uv,
                               J1 d_uv_d_point, J2 d_uv_d_params) const {
  detail::check_jacobian_shape<2, 3, J1>();
  detail::check_jacobian_shape<2, kNumParams, J2>();
  using std::sqrt;
  const T x = T(point(0)), y = T(point(1)), z = T(point(2));
  const detail::RadTan<T> dist = distortion();
  const T z_inv = T(1) / z;
  const Eigen::Matrix<T, 2, 1> p(x * z_inv, y * z_inv);
  const Eigen::Matrix<T, 2, 1> m = dist.distort(p);
  detail::write_pixel(params_, m[0], m[1], uv);
  const Eigen::Matrix<T, 2, 2> j_dist = dist.d_point(p);

  if (detail::wants(d_uv_d_point)) {
    Eigen::Matrix<T, 2, 3> d_p;
    d_p << z_inv, T(0), -p[0] * z_inv,  //
        T(0), z_inv, -p[1] * z_inv;
    detail::write_d_uv_d_point(params_, Eigen::Matrix<T, 2, 3>(j_dist * d_p), d_uv_d_point);
  }
  if (detail::wants(d_uv_d_params)) {
    Eigen::Matrix<T, 2, kNumParams> j;
    j.template leftCols<4>() << m[0], T(0), T(1), T(0),  //
        T(0), m[1], T(0), T(1);
    j.template rightCols<5>() =
        Eigen::Matrix<T, 2, 1>(params_[0], params_[1]).asDiagonal() * dist.d_coeffs(p);
    detail::assign(d_uv_d_params, j);
  }

  const T n2 = x * x + y * y + z * z;
  return params_valid() && detail::point_norm2_in_range(n2) &&
         z > detail::epsilon<T>() * sqrt(n2) && dist.valid_at(p, j_dist) &&
         detail::image_norm2_in_range(m.squaredNorm());  // as unproject() requires
}

template <class T>
template <class D1, class D2, class J1, class J2>
bool PinholeRadTan<T>::unproject(const Eigen::MatrixBase<D1>& uv, Eigen::MatrixBase<D2>& ray,
                                 J1 d_ray_d_uv, J2 d_ray_d_params) const {
  detail::check_jacobian_shape<3, 2, J1>();
  detail::check_jacobian_shape<3, kNumParams, J2>();
  using std::sqrt;
  const detail::RadTan<T> dist = distortion();
  const Eigen::Matrix<T, 2, 1> m = detail::normalized(params_, uv);
  const T md2 = m.squaredNorm();
  bool ok = params_valid() && detail::image_norm2_in_range(md2);
  Eigen::Matrix<T, 2, 1> p;
  Eigen::Matrix<T, 2, 2> j_dist;
  ok = dist.undistort(m, p, j_dist) && ok;
  const T norm_inv = T(1) / sqrt(T(1) + p.squaredNorm());
  ray(0) = p[0] * norm_inv;
  ray(1) = p[1] * norm_inv;
  ray(2) = norm_inv;

  if (detail::wants(d_ray_d_uv) || detail::wants(d_ray_d_params)) {
    // ray = v / |v| with v = (p, 1); p(m) the inverse of the distortion: dp/dm = j_dist^-1,
    // dp/dk = -j_dist^-1 d distort / dk.
    const Eigen::Matrix<T, 3, 1> r(ray(0), ray(1), ray(2));
    const Eigen::Matrix<T, 3, 2> d_ray_d_p =
        detail::d_normalized(r, norm_inv).template leftCols<2>();
    const Eigen::Matrix<T, 2, 2> j_inv = j_dist.inverse();
    const Eigen::Matrix<T, 3, 2> d_ray_d_m = d_ray_d_p * j_inv;
    if (detail::wants(d_ray_d_uv))
      detail::assign(d_ray_d_uv, detail::d_ray_d_uv_from_m(params_, d_ray_d_m));
    if (detail::wants(d_ray_d_params)) {
      Eigen::Matrix<T, 3, kNumParams> j;
      j.template leftCols<4>() = detail::d_ray_d_intrinsics(params_, m, d_ray_d_m);
      j.template rightCols<5>() = -d_ray_d_m * dist.d_coeffs(p);
      detail::assign(d_ray_d_params, j);
    }
  }
  return ok;
}

}  // namespace fishproj
