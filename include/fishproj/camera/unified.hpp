// fishproj — wide-angle camera geometry. BSD-3-Clause.
#pragma once

#include <Eigen/Core>
#include <cstddef>

#include "fishproj/camera/common.hpp"
#include "fishproj/camera/extended_unified.hpp"

namespace fishproj {

/// \brief Unified camera (UCM), parameters \f$[f_x, f_y, c_x, c_y, \alpha]\f$ (basalt's
/// order and parametrisation).
///
/// C. Geyer, K. Daniilidis, "A Unifying Theory for Central Panoramic Systems", ECCV 2000;
/// C. Mei, P. Rives, "Single View Point Omnidirectional Camera Calibration from Planar
/// Grids", ICRA 2007; in the form of Usenko et al., "The Double Sphere Camera Model", 3DV 2018,
/// Eqs. (9)-(16): with \f$d = \lVert \mathbf{p} \rVert\f$,
/// \f[ n = \alpha d + (1 - \alpha) z,\qquad
///     \pi(\mathbf{p}) = \begin{pmatrix} f_x\, x / n + c_x \\ f_y\, y / n + c_y \end{pmatrix},
///     \qquad \Omega = \{\mathbf{p} \mid z > -w d\},\quad
///     w = \begin{cases} \frac{\alpha}{1-\alpha} & \alpha \le 0.5
///     \\ \frac{1-\alpha}{\alpha} & \alpha > 0.5 \end{cases}, \f]
/// and, with \f$\mathbf{m} = ((u - c_x)/f_x, (v - c_y)/f_y)\f$, \f$r^2 =
/// \lVert\mathbf{m}\rVert^2\f$, \f[ m_z = \frac{1 - \alpha^2 r^2}{\alpha \sqrt{1 - (2\alpha - 1)
/// r^2} + 1 - \alpha},
///     \qquad \pi^{-1}(\mathbf{u}) = \frac{(m_x, m_y, m_z)^\top}{\sqrt{r^2 + m_z^2}},\qquad
///     \Theta = \{\mathbf{u} \mid \alpha \le 0.5 \;\lor\; r^2 \le 1 / (2\alpha - 1)\}. \f]
/// It is ExtendedUnifiedCamera with \f$\beta = 1\f$ and is computed as such (the same domain
/// edges and validity rules, see there); the DS model with \f$\xi = 0\f$.
///
/// Kalibr's `omni` model (Mei's \f$\xi\f$ form, intrinsics \f$[\xi, f_u, f_v, p_u, p_v]\f$,
/// \f$u = f_u\, x / (z + \xi d) + p_u\f$) is the same projection exactly: dividing
/// numerator and denominator by \f$1 + \xi\f$ gives
/// \f[ \alpha = \frac{\xi}{1 + \xi},\quad f_x = \frac{f_u}{1 + \xi},\quad f_y = \frac{f_v}{1 +
///     \xi},\quad c_x = p_u,\quad c_y = p_v \f]
/// and back \f$\xi = \alpha / (1 - \alpha)\f$, \f$f_u = f_x / (1 - \alpha)\f$ (\f$\xi \ge 0\f$,
/// \f$\alpha < 1\f$); from_mei() and to_mei() do this.
///
/// \tparam T float, double, ceres::Jet, or any scalar with the usual operators.
template <class T>
class UnifiedCamera {
 public:
  using Scalar = T;
  static constexpr int kNumParams = 5;
  using Params = Eigen::Matrix<T, kNumParams, 1>;
  using MeiParams = Eigen::Matrix<T, 5, 1>;
  static constexpr const char* kName = "ucm";

  /// Unit focal lengths, principal point at the origin, alpha = 0 (a pinhole).
  UnifiedCamera() { params_ << T(1), T(1), T(0), T(0), T(0); }
  explicit UnifiedCamera(const Params& params) : params_(params) {}

  /// From Mei's / Kalibr's `omni` intrinsics [xi, fu, fv, pu, pv].
  static UnifiedCamera from_mei(const MeiParams& mei) {
    const T s = T(1) + mei[0];
    Params p;
    p << mei[1] / s, mei[2] / s, mei[3], mei[4], mei[0] / s;
    return UnifiedCamera(p);
  }
  /// Mei's / Kalibr's `omni` intrinsics [xi, fu, fv, pu, pv] (alpha < 1).
  MeiParams to_mei() const {
    const T s = T(1) - params_[4];
    MeiParams mei;
    mei << params_[4] / s, params_[0] / s, params_[1] / s, params_[2], params_[3];
    return mei;
  }

  const Params& params() const { return params_; }
  Params& params() { return params_; }
  /// True when fx, fy > 0, alpha in [0, 1] and all parameters are finite.
  bool params_valid() const { return extended().params_valid(); }

  /// Projects a 3D point to pixels; optional 2x3 and 2x5 Jacobians.
  template <class D1, class D2, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  bool project(const Eigen::MatrixBase<D1>& point, Eigen::MatrixBase<D2>& uv,
               J1 d_uv_d_point = nullptr, J2 d_uv_d_params = nullptr) const {
    detail::check_jacobian_shape<2, 3, J1>();
    detail::check_jacobian_shape<2, kNumParams, J2>();
    if constexpr (detail::kJacobianType<J2>) {
      if (detail::wants(d_uv_d_params)) {
        Eigen::Matrix<T, 2, 6> j;
        const bool ok = extended().project(point, uv, d_uv_d_point, &j);
        detail::assign(d_uv_d_params, j.template leftCols<5>());
        return ok;
      }
    }
    return extended().project(point, uv, d_uv_d_point);
  }

  /// Unprojects a pixel to a unit ray; optional 3x2 and 3x5 Jacobians.
  template <class D1, class D2, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  bool unproject(const Eigen::MatrixBase<D1>& uv, Eigen::MatrixBase<D2>& ray,
                 J1 d_ray_d_uv = nullptr, J2 d_ray_d_params = nullptr) const {
    detail::check_jacobian_shape<3, 2, J1>();
    detail::check_jacobian_shape<3, kNumParams, J2>();
    if constexpr (detail::kJacobianType<J2>) {
      if (detail::wants(d_ray_d_params)) {
        Eigen::Matrix<T, 3, 6> j;
        const bool ok = extended().unproject(uv, ray, d_ray_d_uv, &j);
        detail::assign(d_ray_d_params, j.template leftCols<5>());
        return ok;
      }
    }
    return extended().unproject(uv, ray, d_ray_d_uv);
  }

  /// The w of the projection domain: a point is projectable iff z > -w * |p|.
  T projection_bound() const { return extended().projection_bound(); }

 private:
  ExtendedUnifiedCamera<T> extended() const {
    typename ExtendedUnifiedCamera<T>::Params p;
    p.template head<kNumParams>() = params_;
    p[kNumParams] = T(1);
    return ExtendedUnifiedCamera<T>(p);
  }

  Params params_;
};

}  // namespace fishproj
