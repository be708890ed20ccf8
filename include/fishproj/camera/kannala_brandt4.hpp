// fishproj — wide-angle camera geometry. BSD-3-Clause.
#pragma once

#include <Eigen/Core>
#include <cstddef>

#include "fishproj/camera/common.hpp"

namespace fishproj {

/// \brief Kannala-Brandt camera with four radial terms (KB4), parameters
/// \f$[f_x, f_y, c_x, c_y, k_1, k_2, k_3, k_4]\f$ — OpenCV's `cv::fisheye` model
/// (J. Kannala, S. Brandt, "A generic camera model and calibration method for conventional,
/// wide-angle, and fish-eye lenses", TPAMI 28(8), 2006, Eq. (6) with four terms).
///
/// With \f$\rho = \sqrt{x^2 + y^2}\f$, \f$\theta = \operatorname{atan2}(\rho, z)\f$ (atan2, not
/// OpenCV's atan(ρ/z), so that it works beyond 90°) and
/// \f$\theta_d = \theta (1 + k_1\theta^2 + k_2\theta^4 + k_3\theta^6 + k_4\theta^8)\f$:
/// \f[ \pi(\mathbf{p}) = \begin{pmatrix} f_x\, \theta_d\, x / \rho + c_x
///     \\ f_y\, \theta_d\, y / \rho + c_y \end{pmatrix}, \qquad
///     \Omega = \{\mathbf{p} \ne 0 \mid \theta < \pi\}, \f]
/// with the same on-axis series for \f$\theta / \rho\f$ as the equidistant model.
///
/// Unprojection: \f$\theta_d = \lVert \mathbf{m} \rVert\f$ with
/// \f$\mathbf{m} = ((u - c_x)/f_x, (v - c_y)/f_y)\f$; \f$\theta\f$ solves
/// \f$\theta_d(\theta) = \theta_d\f$ by Newton's method from \f$\theta = \theta_d\f$, run
/// until the step is below one ulp (a handful of steps; up to about 50 within a fraction of a
/// degree of a fold of \f$\theta_d(\theta)\f$, where the root becomes double and the
/// convergence linear; at most kMaxNewtonSteps), then one step more: with ceres::Jet that last
/// step carries the derivative of the converged root, whatever path the iteration took; and
/// \f[ \pi^{-1}(\mathbf{u}) = \left(\frac{\sin\theta}{\theta_d}\, \mathbf{m},\;
///     \cos\theta\right). \f]
/// \f$\Theta\f$: the pixels for which the iteration converged to a \f$\theta \in [0, \pi)\f$
/// where \f$\theta_d(\theta)\f$ is increasing (\f$d\theta_d / d\theta > 0\f$): the part of the
/// image the lens polynomial maps one-to-one. Where \f$\theta_d^2 < \sqrt{\epsilon}\f$ the
/// second-order series around the centre is used.
///
/// Validity: false for out-of-range parameters (\f$f_x, f_y \notin [10^{-6}, 10^{12}]\f$, \f$|c_x|,
/// |c_y| > 10^{12}\f$ or any parameter not finite), NaN or infinite inputs, points whose magnitude
/// T cannot square with full precision (the origin among them; see detail::point_norm2_in_range()),
/// points within \f$\epsilon \lVert \mathbf{p} \rVert\f$ of the negative axis, and inputs outside
/// \f$\Omega\f$ / \f$\Theta\f$. The projection is valid beyond a fold of the polynomial
/// (where it is no longer one-to-one), the unprojection only before it. When true, the outputs
/// and Jacobians are finite. When false, the outputs (and requested Jacobians) are still
/// written with the closed-form expressions evaluated at the input; they may be non-finite and
/// must not be used.
template <class T>
class KannalaBrandt4 {
 public:
  using Scalar = T;
  static constexpr int kNumParams = 8;
  /// Newton steps that reach one ulp except within about a degree of a fold of
  /// theta_d(theta) (what a fixed-count, branch-free loop such as a SIMD kernel can use).
  static constexpr int kNewtonSteps = 12;
  /// The most Newton steps unproject() takes before it gives up (and returns false).
  static constexpr int kMaxNewtonSteps = 64;
  using Params = Eigen::Matrix<T, kNumParams, 1>;
  static constexpr const char* kName = "kb4";

  /// Unit focal lengths, principal point at the origin, k = 0 (the equidistant model).
  KannalaBrandt4() { params_ << T(1), T(1), T(0), T(0), T(0), T(0), T(0), T(0); }
  explicit KannalaBrandt4(const Params& params) : params_(params) {}

  const Params& params() const { return params_; }
  Params& params() { return params_; }
  /// The largest |k_i| taken: 100. Lenses have |k_i| of order 1. The bound keeps every
  /// output of a valid input finite in float: theta_d / rho, up to
  /// pi (1 + 100 (pi^2 + pi^4 + pi^6 + pi^8)) / (eps |p|) = 1e26 next to the negative axis of
  /// the smallest points, times the largest focal length is 1e38 at most (coefficients near
  /// 1e246 made pixels and Jacobians of valid points infinite even in double).
  static T max_coefficient() { return T(100); }
  /// True when all parameters are finite, fx, fy in [1e-6, 1e12], |cx|, |cy| <= 1e12 and
  /// |k_i| <= max_coefficient().
  bool params_valid() const {
    const T k_max = max_coefficient();
    bool ok = detail::intrinsics_valid(params_);
    for (int i = 4; i < kNumParams; ++i) ok = ok && params_[i] >= -k_max && params_[i] <= k_max;
    return ok;
  }

  /// Projects a 3D point to pixels; optional 2x3 and 2x8 Jacobians.
  template <class D1, class D2, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  bool project(const Eigen::MatrixBase<D1>& point, Eigen::MatrixBase<D2>& uv,
               J1 d_uv_d_point = nullptr, J2 d_uv_d_params = nullptr) const;

  /// Unprojects a pixel to a unit ray; optional 3x2 and 3x8 Jacobians.
  template <class D1, class D2, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  bool unproject(const Eigen::MatrixBase<D1>& uv, Eigen::MatrixBase<D2>& ray,
                 J1 d_ray_d_uv = nullptr, J2 d_ray_d_params = nullptr) const;

 private:
  /// P(t) = 1 + k1 t + k2 t^2 + k3 t^3 + k4 t^4 and dP/dt.
  T poly(const T& t) const {
    return T(1) + t * (params_[4] + t * (params_[5] + t * (params_[6] + t * params_[7])));
  }
  T poly_dt(const T& t) const {
    return params_[4] + t * (T(2) * params_[5] + t * (T(3) * params_[6] + t * T(4) * params_[7]));
  }

  Params params_;
};

// ---------------------------------------------------------------------------------------------

template <class T>
template <class D1, class D2, class J1, class J2>
bool KannalaBrandt4<T>::project(const Eigen::MatrixBase<D1>& point, Eigen::MatrixBase<D2>& uv,
                                J1 d_uv_d_point, J2 d_uv_d_params) const {
  detail::check_jacobian_shape<2, 3, J1>();
  detail::check_jacobian_shape<2, kNumParams, J2>();
  const T x = T(point(0)), y = T(point(1)), z = T(point(2));
  const T rho2 = x * x + y * y;
  const T d2 = rho2 + z * z;
  const detail::OffAxis<T> a = detail::off_axis(x, y, z);  // as in the equidistant model
  const T g = a.g, theta2 = a.theta2;
  const T p = poly(theta2);
  const T big_g = g * p;  // theta_d / rho
  const T mx = big_g * x, my = big_g * y;
  detail::write_pixel(params_, mx, my, uv);

  if (detail::wants(d_uv_d_point)) {
    // d(big_g (x, y))/d(x, y) = big_g I + big_w q q^T, from dtheta2/d(x, y) = 2 (g s)^2 z q /
    // (s d2) and dtheta2/dz = -2 theta2 / d2 (theta2 = theta^2, q = (x, y) / s); its radial
    // slope is dtheta_d / dtheta * dtheta / drho = (p + 2 theta2 dp) r.
    const T dp = poly_dt(theta2);
    const T slope = p + T(2) * theta2 * dp;  // dtheta_d / dtheta
    const T big_w = a.w * p + T(2) * a.gs2 * z * dp / d2;
    const T dg_dz = -slope / d2;
    Eigen::Matrix<T, 2, 3> d_m;
    d_m.template leftCols<2>() = detail::radial_jacobian(a, big_g, big_w, T(slope * a.r));
    d_m.col(2) << x * dg_dz, y * dg_dz;
    detail::write_d_uv_d_point(params_, d_m, d_uv_d_point);
  }
  if (detail::wants(d_uv_d_params)) {
    const T fx = params_[0], fy = params_[1];
    const T ex = fx * g * x, ey = fy * g * y;  // d u / d k_i = fx (theta x / rho) theta^(2i)
    const T t1 = theta2, t2 = t1 * theta2, t3 = t2 * theta2, t4 = t3 * theta2;
    Eigen::Matrix<T, 2, kNumParams> j;
    j << mx, T(0), T(1), T(0), ex * t1, ex * t2, ex * t3, ex * t4,  //
        T(0), my, T(0), T(1), ey * t1, ey * t2, ey * t3, ey * t4;
    detail::assign(d_uv_d_params, j);
  }

  // theta < pi, without the points within eps |p| of the negative axis (as the equidistant).
  const T eps = detail::epsilon<T>();
  return params_valid() && detail::point_norm2_in_range(d2) && (z > T(0) || rho2 > eps * eps * d2);
}

template <class T>
template <class D1, class D2, class J1, class J2>
bool KannalaBrandt4<T>::unproject(const Eigen::MatrixBase<D1>& uv, Eigen::MatrixBase<D2>& ray,
                                  J1 d_ray_d_uv, J2 d_ray_d_params) const {
  detail::check_jacobian_shape<3, 2, J1>();
  detail::check_jacobian_shape<3, kNumParams, J2>();
  using std::abs;
  using std::cos;
  using std::sin;
  using std::sqrt;
  const Eigen::Matrix<T, 2, 1> m = detail::normalized(params_, uv);
  const T td2 = m[0] * m[0] + m[1] * m[1];  // theta_d^2

  bool ok = params_valid() && detail::is_finite(td2);
  // S = sin(theta) / theta_d, C = cos(theta); K = (dS/dtheta_d) / theta_d;
  // L = (dC/dtheta_d) / theta_d; dS_dk, dC_dk: derivatives with respect to k1..k4.
  T s, c, k, l;
  Eigen::Matrix<T, 1, 4> ds_dk, dc_dk;
  if (td2 < detail::series_threshold_sq<T>()) {
    // Second order around the centre (sqrt(td2) would give NaN derivatives there), from the
    // inverse series theta = theta_d (1 + a1 td2 + a2 td2^2 + O(td2^3)), a1 = -k1,
    // a2 = 3 k1^2 - k2: S = 1 + s1 td2 + s2 td2^2, C = 1 - td2 / 2 + c2 td2^2, K = 2 dS/dtd2,
    // L = 2 dC/dtd2. The first neglected terms are below one ulp of each output.
    const T k1 = params_[4], k2 = params_[5];
    const T a1 = -k1, a2 = T(3) * k1 * k1 - k2;
    const T s1 = a1 - T(1) / T(6), s2 = a2 - a1 / T(2) + T(1) / T(120);
    const T c2 = T(1) / T(24) - a1;
    const T td4 = td2 * td2;
    s = T(1) + td2 * (s1 + td2 * s2);
    c = T(1) + td2 * (T(-0.5) + td2 * c2);
    k = T(2) * s1 + T(4) * s2 * td2;
    l = T(-1) + T(4) * c2 * td2;
    ds_dk << -td2 + (T(0.5) + T(6) * k1) * td4, -td4, T(0), T(0);
    dc_dk << td4, T(0), T(0), T(0);
  } else {
    const T theta_d = sqrt(td2);
    auto newton_step = [&](const T& th) {
      const T t = th * th;
      return (th * poly(t) - theta_d) / (poly(t) + T(2) * t * poly_dt(t));
    };
    T theta = theta_d;
    for (int i = 0; i < kMaxNewtonSteps; ++i) {
      const T step = newton_step(theta);
      theta = theta - step;
      if (!(abs(step) > detail::epsilon<T>() * theta)) break;  // converged, or NaN
    }
    theta = theta - newton_step(theta);  // the step that makes Jet derivatives exact
    const T t = theta * theta;
    const T df = poly(t) + T(2) * t * poly_dt(t);  // d theta_d / d theta
    const T residual = theta * poly(t) - theta_d;
    // df > eps rather than > 0: at the fold itself d ray / d uv is infinite.
    ok = ok && df > detail::epsilon<T>() && theta >= T(0) && theta < T(double(EIGEN_PI)) &&
         abs(residual) <= T(64) * detail::epsilon<T>() * (T(1) + theta_d);
    const T st = sin(theta), ct = cos(theta);
    const T dtheta_dtd = T(1) / df;
    s = st / theta_d;
    c = ct;
    k = (ct * dtheta_dtd * theta_d - st) / (td2 * theta_d);
    l = -st * dtheta_dtd / theta_d;
    // d theta / d k_i = -theta^(2i+1) / df.
    const T t1 = t, t2 = t1 * t, t3 = t2 * t, t4 = t3 * t;
    const Eigen::Matrix<T, 1, 4> dtheta_dk =
        Eigen::Matrix<T, 1, 4>(t1, t2, t3, t4) * (-theta * dtheta_dtd);
    ds_dk = dtheta_dk * (ct / theta_d);
    dc_dk = dtheta_dk * (-st);
  }
  ray(0) = s * m[0];
  ray(1) = s * m[1];
  ray(2) = c;

  if (detail::wants(d_ray_d_uv) || detail::wants(d_ray_d_params)) {
    Eigen::Matrix<T, 3, 2> d_ray_d_m;
    d_ray_d_m << s + k * m[0] * m[0], k * m[0] * m[1],  //
        k * m[0] * m[1], s + k * m[1] * m[1],           //
        l * m[0], l * m[1];
    if (detail::wants(d_ray_d_uv))
      detail::assign(d_ray_d_uv, detail::d_ray_d_uv_from_m(params_, d_ray_d_m));
    if (detail::wants(d_ray_d_params)) {
      Eigen::Matrix<T, 3, kNumParams> j;
      j.template leftCols<4>() = detail::d_ray_d_intrinsics(params_, m, d_ray_d_m);
      j.template block<1, 4>(0, 4) = ds_dk * m[0];
      j.template block<1, 4>(1, 4) = ds_dk * m[1];
      j.template block<1, 4>(2, 4) = dc_dk;
      detail::assign(d_ray_d_params, j);
    }
  }
  return ok;
}

}  // namespace fishproj
