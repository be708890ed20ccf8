// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Branch-free SIMD kernels of the equidistant, Kannala-Brandt (KB4) and field-of-view (FOV)
/// models, with the interface and the conventions of batch_kernels.hpp.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "fishproj/camera/common.hpp"
#include "fishproj/camera/detail/batch_kernels.hpp"
#include "fishproj/camera/detail/simd_math.hpp"
#include "fishproj/camera/detail/simd_pack.hpp"
#include "fishproj/camera/equidistant.hpp"
#include "fishproj/camera/field_of_view.hpp"
#include "fishproj/camera/kannala_brandt4.hpp"

namespace fishproj::detail::simd {

/// The polar start of the equidistant, KB4 and FOV projections, common.hpp's off_axis() with
/// both of its branches and a select: g = theta / rho for theta = atan2(rho, z), w, q and
/// r = dtheta / drho for the Jacobian (radial_jacobian()), theta^2 and (g s)^2, from the on-axis
/// series where (rho / z)^2 < sqrt(eps) (`series`); rho2 = x^2 + y^2 and d2 = rho2 + z^2.
/// Returns the validity of the point as the models' project (magnitude in range, not within
/// eps |p| of the negative axis).
template <class T>
struct OffAxisPack {
  Pack<T> rho2, d2, g, theta2, w, q0, q1, gs2, r;
  Mask<T> series;
};

template <class T, bool kJac>
inline Mask<T> off_axis(const Pack<T> (&point)[3], OffAxisPack<T>& a) {
  using P = Pack<T>;
  const P &x = point[0], &y = point[1], &z = point[2];
  const P xx = x * x, yy = y * y;
  a.rho2 = xx + yy;
  const P z2 = z * z;
  a.d2 = a.rho2 + z2;
  a.series = (z > P(T(0))) & (a.rho2 < P(series_threshold_sq<T>()) * z2);
  const Mask<T>& series = a.series;
  const P t = a.rho2 / z2;
  const P z_inv = T(1) / z;
  const P g_series = z_inv * (T(1) + t * (P(T(-1) / T(3)) + t / T(5)));
  const P rho = sqrt(a.rho2);
  const P theta = atan2(rho, z);
  const P g_closed = theta / rho;
  a.g = select(series, g_series, g_closed);
  a.theta2 = select(series, g_series * g_series * a.rho2, theta * theta);
  if constexpr (kJac) {
    a.r = z / a.d2;
    a.w = select(series, z_inv * (P(T(-2) / T(3)) + t * T(4) / T(5)), a.r - g_closed);
    a.q0 = select(series, x * z_inv, x / rho);
    a.q1 = select(series, y * z_inv, y / rho);
    const P gz = g_series * z;
    a.gs2 = select(series, gz * gz, a.theta2);
  }
  const T eps = epsilon<T>();
  return point_norm2_in_range(a.d2) & ((z > P(T(0))) | (a.rho2 > P(eps * eps) * a.d2));
}

/// common.hpp's radial_jacobian(): d(G x, G y)/d(x, y) = [j00 j01; j01 j11] from off_axis()'s
/// q, G, W and the radial slope R, both forms and a select.
template <class T>
inline void radial_jacobian(const OffAxisPack<T>& a, const Pack<T>& big_g, const Pack<T>& big_w,
                            const Pack<T>& big_r, Pack<T>& j00, Pack<T>& j01, Pack<T>& j11) {
  using P = Pack<T>;
  const P wq0 = big_w * a.q0, wq1 = big_w * a.q1;
  const P q00 = a.q0 * a.q0, q01 = a.q0 * a.q1, q11 = a.q1 * a.q1;
  j00 = select(a.series, big_g + wq0 * a.q0, big_g * q11 + big_r * q00);
  j01 = select(a.series, wq0 * a.q1, (big_r - big_g) * q01);
  j11 = select(a.series, big_g + wq1 * a.q1, big_g * q00 + big_r * q11);
}

// ---------------------------------------------------------------------------------------------

template <class T>
struct Kernel<Equidistant<T>> {
  using P = Pack<T>;
  Intrinsics<T> k;

  explicit Kernel(const Equidistant<T>& model) : k(model) {}

  template <bool kJac>
  Mask<T> project(const P (&point)[3], P (&uv)[2], P* j) const {
    const P &x = point[0], &y = point[1];
    OffAxisPack<T> a;
    const Mask<T> ok = off_axis<T, kJac>(point, a);
    const P mx = a.g * x, my = a.g * y;
    k.pixel(mx, my, uv);
    if constexpr (kJac) {
      P j00, j01, j11;
      radial_jacobian(a, a.g, a.w, a.r, j00, j01, j11);
      k.d_uv_d_point(j00, j01, -x / a.d2, j01, j11, -y / a.d2, j);
    }
    return ok;
  }

  template <bool kJac>
  Mask<T> unproject(const P (&uv)[2], P (&ray)[3], P* j) const {
    P mx, my;
    k.normalized(uv, mx, my);
    const P mxx = mx * mx, myy = my * my;
    const P t = mxx + myy;  // theta^2
    const Mask<T> series = t < P(series_threshold_sq<T>());
    const P theta = sqrt(t);
    P sin_theta, cos_theta;
    sincos(theta, sin_theta, cos_theta);
    const P s_closed = sin_theta / theta;
    const P s = select(series, T(1) + t * (P(T(-1) / T(6)) + t / T(120)), s_closed);
    const P c = select(series, T(1) + t * (P(T(-1) / T(2)) + t / T(24)), cos_theta);
    ray[0] = s * mx;
    ray[1] = s * my;
    ray[2] = c;
    if constexpr (kJac) {
      const P kk = select(series, P(T(-1) / T(3)) + t / T(30), (cos_theta - s_closed) / t);
      const P kxy = kk * mx * my;
      k.d_ray_d_uv(s + kk * mx * mx, kxy, kxy, s + kk * my * my, -s * mx, -s * my, j);
    }
    const T pi = T(double(EIGEN_PI));
    return isfinite(t) & (t < P(pi * pi));
  }
};

// ---------------------------------------------------------------------------------------------

template <class T>
struct Kernel<KannalaBrandt4<T>> {
  using P = Pack<T>;
  static constexpr int kMaxNewtonSteps = KannalaBrandt4<T>::kMaxNewtonSteps;
  Intrinsics<T> k;
  T k1, k2, k3, k4, two_k2, three_k3, residual_tol;
  // The second-order series at the centre (KannalaBrandt4::unproject): S = 1 + s1 td2 +
  // s2 td2^2, C = 1 - td2 / 2 + c2 td2^2, K = 2 s1 + 4 s2 td2, L = -1 + 4 c2 td2.
  T s1, s2, c2, two_s1, four_s2, four_c2;

  explicit Kernel(const KannalaBrandt4<T>& model)
      : k(model),
        k1(model.params()[4]),
        k2(model.params()[5]),
        k3(model.params()[6]),
        k4(model.params()[7]),
        two_k2(T(2) * k2),
        three_k3(T(3) * k3),
        residual_tol(T(64) * epsilon<T>()),
        s1(-k1 - T(1) / T(6)),
        s2((T(3) * k1 * k1 - k2) - (-k1) / T(2) + T(1) / T(120)),
        c2(T(1) / T(24) - (-k1)),
        two_s1(T(2) * s1),
        four_s2(T(4) * s2),
        four_c2(T(4) * c2) {}

  /// P(t) = 1 + k1 t + k2 t^2 + k3 t^3 + k4 t^4 and dP/dt, as KannalaBrandt4.
  P poly(const P& t) const { return T(1) + t * (P(k1) + t * (P(k2) + t * (P(k3) + t * P(k4)))); }
  P poly_dt(const P& t) const {
    return P(k1) + t * (P(two_k2) + t * (P(three_k3) + t * T(4) * P(k4)));
  }

  template <bool kJac>
  Mask<T> project(const P (&point)[3], P (&uv)[2], P* j) const {
    const P &x = point[0], &y = point[1], &z = point[2];
    OffAxisPack<T> a;
    const Mask<T> ok = off_axis<T, kJac>(point, a);
    const P &g = a.g, &theta2 = a.theta2;
    const P p = poly(theta2);
    const P big_g = g * p;  // theta_d / rho
    const P mx = big_g * x, my = big_g * y;
    k.pixel(mx, my, uv);
    if constexpr (kJac) {
      const P dp = poly_dt(theta2);
      const P slope = p + T(2) * theta2 * dp;
      const P big_w = a.w * p + T(2) * a.gs2 * z * dp / a.d2;
      const P dg_dz = -slope / a.d2;
      P j00, j01, j11;
      radial_jacobian(a, big_g, big_w, slope * a.r, j00, j01, j11);
      k.d_uv_d_point(j00, j01, x * dg_dz, j01, j11, y * dg_dz, j);
    }
    return ok;
  }

  template <bool kJac>
  Mask<T> unproject(const P (&uv)[2], P (&ray)[3], P* j) const {
    P mx, my;
    k.normalized(uv, mx, my);
    const P mxx = mx * mx, myy = my * my;
    const P td2 = mxx + myy;  // theta_d^2
    const Mask<T> series = td2 < P(series_threshold_sq<T>());

    // Newton's iteration for theta_d(theta) = theta_d, as KannalaBrandt4::unproject: each
    // lane until its step is below one ulp (at most kMaxNewtonSteps), then one step more.
    const P theta_d = sqrt(td2);
    const auto newton_step = [&](const P& th) {
      const P t = th * th;
      const P pt = poly(t);
      return (th * pt - theta_d) / (pt + T(2) * t * poly_dt(t));
    };
    P theta = theta_d;
    Mask<T> active = Mask<T>::all(true);
    for (int i = 0; i < kMaxNewtonSteps; ++i) {
      const P step = newton_step(theta);
      theta = select(active, theta - step, theta);
      active = active & (abs(step) > P(epsilon<T>()) * theta);  // false when converged or NaN
      if (!any(active)) break;
    }
    theta = theta - newton_step(theta);
    const P t = theta * theta;
    const P pt = poly(t);
    const P df = pt + T(2) * t * poly_dt(t);
    const P residual = theta * pt - theta_d;
    const Mask<T> converged = (df > P(epsilon<T>())) & (theta >= P(T(0))) &
                              (theta < P(T(double(EIGEN_PI)))) &
                              (abs(residual) <= P(residual_tol) * (T(1) + theta_d));
    P st, ct;
    sincos(theta, st, ct);
    const P dtheta_dtd = T(1) / df;
    const P s = select(series, T(1) + td2 * (P(s1) + td2 * P(s2)), st / theta_d);
    const P c = select(series, T(1) + td2 * (P(T(-0.5)) + td2 * P(c2)), ct);
    ray[0] = s * mx;
    ray[1] = s * my;
    ray[2] = c;
    if constexpr (kJac) {
      const P kk = select(series, P(two_s1) + P(four_s2) * td2,
                          (ct * dtheta_dtd * theta_d - st) / (td2 * theta_d));
      const P l = select(series, T(-1) + P(four_c2) * td2, -st * dtheta_dtd / theta_d);
      const P kxy = kk * mx * my;
      k.d_ray_d_uv(s + kk * mx * mx, kxy, kxy, s + kk * my * my, l * mx, l * my, j);
    }
    return isfinite(td2) & (series | converged);
  }
};

// ---------------------------------------------------------------------------------------------

/// FieldOfView: the equidistant projection of (2 t x, 2 t y, z), t = tan(w / 2), scaled by 1 / w
/// (off_axis() on the scaled point, and its validity, as the scalar model).
template <class T>
struct Kernel<FieldOfView<T>> {
  using P = Pack<T>;
  Intrinsics<T> k;
  T w, t2, w_inv, t2_w_inv, w_cubed, minus_w_sq, pi_sq;

  explicit Kernel(const FieldOfView<T>& model)
      : k(model),
        w(model.params()[4]),
        t2(T(2) * std::tan(w / T(2))),
        w_inv(T(1) / w),
        t2_w_inv(t2 * w_inv),
        w_cubed(w * w * w),
        minus_w_sq(-w * w),
        pi_sq(T(double(EIGEN_PI)) * T(double(EIGEN_PI))) {}

  template <bool kJac>
  Mask<T> project(const P (&point)[3], P (&uv)[2], P* j) const {
    const P &x = point[0], &y = point[1], &z = point[2];
    const P scaled[3] = {P(t2) * x, P(t2) * y, z};
    const P &xs = scaled[0], &ys = scaled[1];
    OffAxisPack<T> a;
    const Mask<T> ok = off_axis<T, kJac>(scaled, a);
    const P gw = a.g * P(w_inv);
    const P mx = gw * xs, my = gw * ys;
    k.pixel(mx, my, uv);
    if constexpr (kJac) {
      P j00, j01, j11;
      radial_jacobian(a, a.g, a.w, a.r, j00, j01, j11);
      const P s(t2_w_inv);
      const P j01s = j01 * s;
      k.d_uv_d_point(j00 * s, j01s, -xs * P(w_inv) / a.d2, j01s, j11 * s, -ys * P(w_inv) / a.d2, j);
    }
    return ok;
  }

  template <bool kJac>
  Mask<T> unproject(const P (&uv)[2], P (&ray)[3], P* j) const {
    P mx, my;
    k.normalized(uv, mx, my);
    const P rd2 = mx * mx + my * my;
    const P a2 = P(w * w) * rd2;
    const Mask<T> series = a2 < P(series_threshold_sq<T>());
    const P a = sqrt(a2);
    P sa, ca_closed;
    sincos(a, sa, ca_closed);
    const P sinc = select(series, T(1) + a2 * (P(T(-1) / T(6)) + a2 / T(120)), sa / a);
    const P ca = select(series, T(1) + a2 * (P(T(-0.5)) + a2 / T(24)), ca_closed);
    const P s = P(w) * sinc / P(t2);
    const P v[3] = {s * mx, s * my, ca};
    const P norm_inv = T(1) / sqrt(s * s * rd2 + ca * ca);
    ray[0] = v[0] * norm_inv;
    ray[1] = v[1] * norm_inv;
    ray[2] = v[2] * norm_inv;
    if constexpr (kJac) {
      const P h = select(series, P(T(-1) / T(3)) + a2 * (P(T(1) / T(30)) - a2 / T(840)),
                         (a * ca_closed - sa) / (a2 * a));
      const P kk = P(w_cubed) * h / P(t2);
      const P l = P(minus_w_sq) * sinc;
      const P kxy = kk * mx * my;
      const P dv[6] = {s + kk * mx * mx, kxy, kxy, s + kk * my * my, l * mx, l * my};
      P d_ray_d_m[6];
      d_normalized_times(ray, norm_inv, dv, d_ray_d_m);
      k.d_ray_d_uv(d_ray_d_m[0], d_ray_d_m[1], d_ray_d_m[2], d_ray_d_m[3], d_ray_d_m[4],
                   d_ray_d_m[5], j);
    }
    return image_norm2_in_range(rd2) & (a2 < P(pi_sq));
  }
};

}  // namespace fishproj::detail::simd
