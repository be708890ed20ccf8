// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Branch-free SIMD kernels of the extended unified (EUCM) and unified (UCM) models, with the
/// interface and the conventions of batch_kernels.hpp. UnifiedCamera is computed as
/// ExtendedUnifiedCamera with beta = 1, in its scalar functions and here alike.
#pragma once

#include <Eigen/Core>

#include "fishproj/camera/common.hpp"
#include "fishproj/camera/detail/batch_kernels.hpp"
#include "fishproj/camera/detail/simd_pack.hpp"
#include "fishproj/camera/extended_unified.hpp"
#include "fishproj/camera/unified.hpp"

namespace fishproj::detail::simd {

template <class T>
struct Kernel<ExtendedUnifiedCamera<T>> {
  using P = Pack<T>;
  Intrinsics<T> k;
  T alpha, beta, one_minus_alpha, two_alpha_minus_one, alpha_sq, alpha_sq_beta, alpha_beta;
  T h_linear;  // alpha (2 - 4 alpha + alpha^2), b's coefficient in h's numerator
  T minus_w;
  bool alpha_le_half;
  T eps = epsilon<T>();

  explicit Kernel(const ExtendedUnifiedCamera<T>& model)
      : k(model),
        alpha(model.params()[4]),
        beta(model.params()[5]),
        one_minus_alpha(T(1) - alpha),
        two_alpha_minus_one(T(2) * alpha - T(1)),
        alpha_sq(alpha * alpha),
        alpha_sq_beta(alpha * alpha * beta),
        alpha_beta(alpha * beta),
        h_linear(alpha * (T(2) - T(4) * alpha + alpha * alpha)),
        minus_w(-model.projection_bound()),
        alpha_le_half(alpha <= T(0.5)) {}

  template <bool kJac>
  Mask<T> project(const P (&point)[3], P (&uv)[2], P* j) const {
    const P &x = point[0], &y = point[1], &z = point[2];
    const P xx = x * x, yy = y * y;
    const P rho2 = xx + yy;
    const P zz = z * z;
    const P d = sqrt(P(beta) * rho2 + zz);
    // n as ExtendedUnifiedCamera::project: the other form, without the cancellation, where
    // z < 0.
    const P n_front = P(alpha) * d + P(one_minus_alpha) * z;
    const P n_back = (P(alpha_sq_beta) * rho2 + P(two_alpha_minus_one) * z * z) /
                     (P(alpha) * d - P(one_minus_alpha) * z);
    const P n = select(z >= P(T(0)), n_front, n_back);
    const P n_inv = T(1) / n;
    const P mx = x * n_inv, my = y * n_inv;
    k.pixel(mx, my, uv);
    if constexpr (kJac) {
      const P c_n = P(alpha_beta) / d * n_inv;
      const P e = (P(alpha) * z / d + T(1) - P(alpha)) * n_inv;
      k.d_uv_d_point(n_inv - mx * x * c_n, -mx * y * c_n, -mx * e,  //
                     -my * x * c_n, n_inv - my * y * c_n, -my * e, j);
    }
    return point_norm2_in_range(rho2 + zz) & (z > P(minus_w) * d) & (n > P(eps) * d);
  }

  template <bool kJac>
  Mask<T> unproject(const P (&uv)[2], P (&ray)[3], P* j) const {
    P mx, my;
    k.normalized(uv, mx, my);
    const P mxx = mx * mx, myy = my * my;
    const P r2 = mxx + myy;
    const P br2 = P(beta) * r2;
    const P s2 = T(1) - P(two_alpha_minus_one) * br2;
    const P s = sqrt(s2);
    const P den = P(alpha) * s + T(1) - P(alpha);
    const P mz = (T(1) - P(alpha_sq) * br2) / den;
    const P norm_inv = T(1) / sqrt(r2 + mz * mz);
    ray[0] = mx * norm_inv;
    ray[1] = my * norm_inv;
    ray[2] = mz * norm_inv;
    if constexpr (kJac) {
      // As ExtendedUnifiedCamera::unproject: h = mz - g r2 in closed form.
      const P ds_db = P(-two_alpha_minus_one) / (T(2) * s);
      const P dmz_db = (P(-alpha_sq) - mz * P(alpha) * ds_db) / den;
      const P g = T(2) * P(beta) * dmz_db;
      const P nu =
          P(alpha) + br2 * P(h_linear) + P(one_minus_alpha) * (T(1) + P(alpha_sq) * br2) * s;
      const P h = nu / (s * den * den) * norm_inv;
      const P q = T(1) + mz * g;
      const P qxy = -q * ray[0] * ray[1];
      k.d_ray_d_uv((q * ray[1] * ray[1] + ray[2] * h) * norm_inv, qxy * norm_inv, qxy * norm_inv,
                   (q * ray[0] * ray[0] + ray[2] * h) * norm_inv, -h * ray[0] * norm_inv,
                   -h * ray[1] * norm_inv, j);
    }
    return image_norm2_in_range(r2) & image_norm2_in_range(br2) &
           (Mask<T>::all(alpha_le_half) | (s2 > P(eps))) & isfinite(ray[2]);
  }
};

/// ExtendedUnifiedCamera's kernel with beta = 1, as UnifiedCamera's scalar functions compute.
template <class T>
struct Kernel<UnifiedCamera<T>> : Kernel<ExtendedUnifiedCamera<T>> {
  explicit Kernel(const UnifiedCamera<T>& model)
      : Kernel<ExtendedUnifiedCamera<T>>(extended(model)) {}

 private:
  static ExtendedUnifiedCamera<T> extended(const UnifiedCamera<T>& model) {
    typename ExtendedUnifiedCamera<T>::Params p;
    p << model.params(), T(1);
    return ExtendedUnifiedCamera<T>(p);
  }
};

}  // namespace fishproj::detail::simd
