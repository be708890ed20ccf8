// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Branch-free SIMD kernels of the pinhole, double-sphere and the two cylindrical models for
/// fishproj::project_points / unproject_points (fishproj/camera/batch.hpp); the equidistant
/// and Kannala-Brandt kernels are in batch_kernels_fisheye.hpp.
///
/// Kernel<Model> holds the model's constants and computes kSize points at once:
///   Mask project<kJac>(const P (&point)[3], P (&uv)[2], P* d_uv_d_point) const;
///   Mask unproject<kJac>(const P (&uv)[2], P (&ray)[3], P* d_ray_d_uv) const;
/// with the point Jacobians as 6 packs in column-major order (2x3 and 3x2). The returned mask
/// is the model's validity without the parameter check, which the caller adds once per batch.
///
/// Each kernel is the model's scalar project / unproject (the model headers are the
/// reference) with the same operations in the same order, so that results are bit-identical
/// to the scalar functions wherever the compiler contracts multiply-adds the same way, and the
/// branches of the scalar code (series near a singularity) become both sides plus a select.
/// Only atan2 / sin / cos differ from std's, by at most an ulp (simd_math.hpp).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>

#include "fishproj/camera/central_cylindrical.hpp"
#include "fishproj/camera/common.hpp"
#include "fishproj/camera/detail/simd_math.hpp"
#include "fishproj/camera/detail/simd_pack.hpp"
#include "fishproj/camera/double_sphere.hpp"
#include "fishproj/camera/equidistant_cylindrical.hpp"
#include "fishproj/camera/pinhole.hpp"

namespace fishproj::detail::simd {

/// No SIMD kernel for this model: the batch functions loop over the scalar model.
template <class Model>
struct Kernel;

/// The four intrinsics every model starts with, and the affine steps built on them (the
/// Pack versions of common.hpp's write_pixel, normalized, write_d_uv_d_point and
/// d_ray_d_uv_from_m).
template <class T>
struct Intrinsics {
  using P = Pack<T>;
  T fx, fy, cx, cy, inv_fx, inv_fy;
  bool params_valid;

  template <class Model>
  explicit Intrinsics(const Model& model)
      : fx(model.params()[0]),
        fy(model.params()[1]),
        cx(model.params()[2]),
        cy(model.params()[3]),
        inv_fx(T(1) / fx),
        inv_fy(T(1) / fy),
        params_valid(model.params_valid()) {}

  void pixel(const P& mx, const P& my, P (&uv)[2]) const {
    uv[0] = P(fx) * mx + P(cx);
    uv[1] = P(fy) * my + P(cy);
  }
  void normalized(const P (&uv)[2], P& mx, P& my) const {
    mx = (uv[0] - P(cx)) / P(fx);
    my = (uv[1] - P(cy)) / P(fy);
  }
  /// j = diag(fx, fy) * d_m, with d_m = [a b c; d e f] (2x3, row by row).
  void d_uv_d_point(const P& a, const P& b, const P& c, const P& d, const P& e, const P& f,
                    P* j) const {
    j[0] = P(fx) * a;
    j[1] = P(fy) * d;
    j[2] = P(fx) * b;
    j[3] = P(fy) * e;
    j[4] = P(fx) * c;
    j[5] = P(fy) * f;
  }
  /// j = d_ray_d_m * diag(1 / fx, 1 / fy), with d_ray_d_m = [a b; c d; e f] (3x2, row by row).
  void d_ray_d_uv(const P& a, const P& b, const P& c, const P& d, const P& e, const P& f,
                  P* j) const {
    j[0] = a * P(inv_fx);
    j[1] = c * P(inv_fx);
    j[2] = e * P(inv_fx);
    j[3] = b * P(inv_fy);
    j[4] = d * P(inv_fy);
    j[5] = f * P(inv_fy);
  }
};

/// The Jacobian of a unit ray r = v / |v| through v: d r / d m = (I - r r^T) / |v| * d v / d m,
/// with detail::d_normalized()'s entries; dv and the result are 3x2, row by row.
template <class T>
inline void d_normalized_times(const Pack<T> (&r)[3], const Pack<T>& norm_inv,
                               const Pack<T> (&dv)[6], Pack<T> (&out)[6]) {
  using P = Pack<T>;
  const P xx = r[0] * r[0], yy = r[1] * r[1], zz = r[2] * r[2];
  const P xy = -r[0] * r[1], xz = -r[0] * r[2], yz = -r[1] * r[2];
  const P p[3][3] = {{(yy + zz) * norm_inv, xy * norm_inv, xz * norm_inv},
                     {xy * norm_inv, (xx + zz) * norm_inv, yz * norm_inv},
                     {xz * norm_inv, yz * norm_inv, (xx + yy) * norm_inv}};
  for (int i = 0; i < 3; ++i) {
    for (int c = 0; c < 2; ++c) {
      out[2 * i + c] = p[i][0] * dv[c] + p[i][1] * dv[2 + c] + p[i][2] * dv[4 + c];
    }
  }
}

/// common.hpp's point_norm2_in_range(): min / eps^2 <= n2 <= max * eps (false for NaN).
template <class T>
inline Mask<T> point_norm2_in_range(const Pack<T>& n2) {
  const T eps = epsilon<T>();
  return (n2 >= Pack<T>(T(std::numeric_limits<T>::min()) / (eps * eps))) &
         (n2 <= Pack<T>(T(std::numeric_limits<T>::max()) * eps));
}

/// common.hpp's image_norm2_in_range(): r2 <= sqrt(max) (false for NaN).
template <class T>
inline Mask<T> image_norm2_in_range(const Pack<T>& r2) {
  using std::sqrt;
  return r2 <= Pack<T>(sqrt(T(std::numeric_limits<T>::max())));
}

// ---------------------------------------------------------------------------------------------

template <class T>
struct Kernel<Pinhole<T>> {
  using P = Pack<T>;
  Intrinsics<T> k;
  T eps = epsilon<T>();

  explicit Kernel(const Pinhole<T>& model) : k(model) {}

  template <bool kJac>
  Mask<T> project(const P (&point)[3], P (&uv)[2], P* j) const {
    const P &x = point[0], &y = point[1], &z = point[2];
    const P z_inv = T(1) / z;
    const P mx = x * z_inv, my = y * z_inv;
    k.pixel(mx, my, uv);
    if constexpr (kJac) {
      const P zero(T(0));
      k.d_uv_d_point(z_inv, zero, -mx * z_inv, zero, z_inv, -my * z_inv, j);
    }
    const P xx = x * x, yy = y * y, zz = z * z;
    const P d2 = xx + yy + zz;
    return point_norm2_in_range(d2) & (z > P(eps) * sqrt(d2));
  }

  template <bool kJac>
  Mask<T> unproject(const P (&uv)[2], P (&ray)[3], P* j) const {
    P mx, my;
    k.normalized(uv, mx, my);
    const P mxx = mx * mx, myy = my * my;
    const P r2 = mxx + myy;
    const P n = T(1) / sqrt(r2 + T(1));
    ray[0] = mx * n;
    ray[1] = my * n;
    ray[2] = n;
    if constexpr (kJac) {
      const P n2 = n * n;
      const P mxy = -n2 * mx * my;
      k.d_ray_d_uv(n * (n2 * (myy + T(1))), n * mxy, n * mxy, n * (n2 * (mxx + T(1))),
                   -n * (n2 * mx), -n * (n2 * my), j);
    }
    return image_norm2_in_range(r2);
  }
};

// ---------------------------------------------------------------------------------------------

template <class T>
struct Kernel<DoubleSphere<T>> {
  using P = Pack<T>;
  Intrinsics<T> k;
  T xi, alpha, one_minus_alpha, minus_w2, xi_one_minus_alpha, two_alpha_minus_one;
  T alpha_sq, minus_alpha_sq, one_minus_xi_sq;
  bool alpha_le_half;
  T eps = epsilon<T>();

  explicit Kernel(const DoubleSphere<T>& model)
      : k(model),
        xi(model.params()[4]),
        alpha(model.params()[5]),
        one_minus_alpha(T(1) - alpha),
        minus_w2(-model.projection_bound()),
        xi_one_minus_alpha((T(1) - alpha) * xi),
        two_alpha_minus_one(T(2) * alpha - T(1)),
        alpha_sq(alpha * alpha),
        minus_alpha_sq(-alpha * alpha),
        one_minus_xi_sq(T(1) - xi * xi),
        alpha_le_half(alpha <= T(0.5)) {}

  template <bool kJac>
  Mask<T> project(const P (&point)[3], P (&uv)[2], P* j) const {
    const P &x = point[0], &y = point[1], &z = point[2];
    const P xx = x * x, yy = y * y;
    const P rho2 = xx + yy;
    const P zz = z * z;
    const P d1 = sqrt(rho2 + zz);
    const P k_ = P(xi) * d1 + z;
    const P kk = k_ * k_;
    const P d2 = sqrt(rho2 + kk);
    const P ad2 = P(alpha) * d2;
    const P bk = P(one_minus_alpha) * k_;
    // n = num / den as DoubleSphere::project: without the cancellation where k < 0.
    const Mask<T> k_negative = k_ < P(T(0));
    const P num = select(k_negative, P(alpha_sq) * rho2 + P(two_alpha_minus_one) * kk, ad2 + bk);
    const P den = select(k_negative, ad2 - bk, P(T(1)));
    const P n_inv = den / num;
    const P mx = x * n_inv, my = y * n_inv;
    k.pixel(mx, my, uv);
    if constexpr (kJac) {
      const P c = P(alpha) * (T(1) + P(xi) * k_ / d1) / d2 + P(xi_one_minus_alpha) / d1;
      const P e = (P(xi) * z / d1 + T(1)) * (P(alpha) * k_ / d2 + T(1) - P(alpha));
      const P c_n = c * n_inv;
      k.d_uv_d_point(n_inv - mx * x * c_n, -mx * y * c_n, -mx * e * n_inv,  //
                     -my * x * c_n, n_inv - my * y * c_n, -my * e * n_inv, j);
    }
    return point_norm2_in_range(rho2 + zz) & (z > P(minus_w2) * d1) & (num > P(eps) * d1 * den);
  }

  template <bool kJac>
  Mask<T> unproject(const P (&uv)[2], P (&ray)[3], P* j) const {
    P mx, my;
    k.normalized(uv, mx, my);
    const P mxx = mx * mx, myy = my * my;
    const P r2 = mxx + myy;
    const P s2 = T(1) - P(two_alpha_minus_one) * r2;
    const P s = sqrt(s2);
    const P den = P(alpha) * s + T(1) - P(alpha);
    const P num_mz = T(1) - P(alpha_sq) * r2;
    const P mz = num_mz / den;
    const P mzz = mz * mz;
    const P q = sqrt(mzz + P(one_minus_xi_sq) * r2);
    const P num_k = mz * P(xi) + q;
    const P den_k = mz * mz + r2;
    const P k_ = num_k / den_k;
    ray[0] = k_ * mx;
    ray[1] = k_ * my;
    ray[2] = k_ * mz - P(xi);
    if constexpr (kJac) {
      const P dk_dmz = (P(xi) + mz / q - k_ * T(2) * mz) / den_k;
      const P dk_dr2_partial = (P(one_minus_xi_sq) / (T(2) * q) - k_) / den_k;
      const P ds_dr2 = P(-two_alpha_minus_one) / (T(2) * s);
      const P dmz_dr2 = (P(minus_alpha_sq) - mz * P(alpha) * ds_dr2) / den;
      const P dk_dr2 = dk_dr2_partial + dk_dmz * dmz_dr2;
      const P g0 = T(2) * mx, g1 = T(2) * my;
      const P dz_dr2 = dk_dr2 * mz + k_ * dmz_dr2;
      k.d_ray_d_uv(k_ + mx * dk_dr2 * g0, mx * dk_dr2 * g1,  //
                   my * dk_dr2 * g0, k_ + my * dk_dr2 * g1,  //
                   dz_dr2 * g0, dz_dr2 * g1, j);
    }
    return image_norm2_in_range(r2) & (Mask<T>::all(alpha_le_half) | (s2 > P(eps))) &
           (num_k > P(T(0))) & isfinite(ray[2]);
  }
};

// ---------------------------------------------------------------------------------------------

template <class T>
struct Kernel<CentralCylindrical<T>> {
  using P = Pack<T>;
  Intrinsics<T> k;
  T eps = epsilon<T>();

  explicit Kernel(const CentralCylindrical<T>& model) : k(model) {}

  template <bool kJac>
  Mask<T> project(const P (&point)[3], P (&uv)[2], P* j) const {
    const P &x = point[0], &y = point[1], &z = point[2];
    const P xx = x * x, zz = z * z;
    const P r2 = xx + zz;
    const P r = sqrt(r2);
    const P r_inv = T(1) / r;
    const P mx = atan2(x, z), my = y * r_inv;
    k.pixel(mx, my, uv);
    if constexpr (kJac) {
      const P ex = x * r_inv, ez = z * r_inv, my_r = my * r_inv;
      k.d_uv_d_point(ez * r_inv, P(T(0)), -ex * r_inv, -ex * my_r, r_inv, -ez * my_r, j);
    }
    const P yy = y * y;
    const P d2 = r2 + yy;
    return point_norm2_in_range(d2) & (r > P(eps) * sqrt(d2));
  }

  template <bool kJac>
  Mask<T> unproject(const P (&uv)[2], P (&ray)[3], P* j) const {
    P phi, h;
    k.normalized(uv, phi, h);
    const P hh = h * h;
    const P n = T(1) / sqrt(T(1) + hh);
    P sp, cp;
    sincos(phi, sp, cp);
    ray[0] = sp * n;
    ray[1] = h * n;
    ray[2] = cp * n;
    if constexpr (kJac) {
      const P n3 = n * n * n, n3h = n * (n * (n * h));
      k.d_ray_d_uv(cp * n, -sp * n3h, P(T(0)), n3, -sp * n, -cp * n3h, j);
    }
    return isfinite(phi) & image_norm2_in_range(hh) & (abs(phi) <= P(T(double(EIGEN_PI))));
  }
};

// ---------------------------------------------------------------------------------------------

template <class T>
struct Kernel<EquidistantCylindrical<T>> {
  using P = Pack<T>;
  Intrinsics<T> k;
  T eps = epsilon<T>();

  explicit Kernel(const EquidistantCylindrical<T>& model) : k(model) {}

  template <bool kJac>
  Mask<T> project(const P (&point)[3], P (&uv)[2], P* j) const {
    const P &x = point[0], &y = point[1], &z = point[2];
    const P xx = x * x, zz = z * z;
    const P r2 = xx + zz;
    const P r = sqrt(r2);
    const P yy = y * y;
    const P d2 = r2 + yy;
    const P mx = atan2(x, z), my = atan2(y, r);
    k.pixel(mx, my, uv);
    if constexpr (kJac) {
      const P r_inv = T(1) / r;
      const P ex = x * r_inv, ez = z * r_inv, c = -y / d2;
      k.d_uv_d_point(ez * r_inv, P(T(0)), -ex * r_inv, ex * c, r / d2, ez * c, j);
    }
    return point_norm2_in_range(d2) & (r > P(eps) * sqrt(d2));
  }

  template <bool kJac>
  Mask<T> unproject(const P (&uv)[2], P (&ray)[3], P* j) const {
    P phi, psi;
    k.normalized(uv, phi, psi);
    P sp, cp, ss, cs;
    sincos(phi, sp, cp);
    sincos(psi, ss, cs);
    ray[0] = sp * cs;
    ray[1] = ss;
    ray[2] = cp * cs;
    if constexpr (kJac) {
      k.d_ray_d_uv(cp * cs, -sp * ss, P(T(0)), cs, -sp * cs, -cp * ss, j);
    }
    return isfinite(phi) & isfinite(psi) & (abs(phi) <= P(T(double(EIGEN_PI)))) &
           (abs(psi) <= P(T(double(EIGEN_PI) / 2)));
  }
};

}  // namespace fishproj::detail::simd
