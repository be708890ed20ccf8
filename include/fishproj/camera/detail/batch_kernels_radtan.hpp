// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// SIMD kernels of the pinhole with radial-tangential distortion (PinholeRadTan) and of Mei's
/// omnidirectional model (Omnidirectional), with the interface and the conventions of
/// batch_kernels.hpp, on RadTanPack: detail::RadTan (radtan.hpp) kSize points at a time.
///
/// The unprojections run detail::RadTan::undistort's Newton iteration lane by lane (each lane
/// until its own step is below an ulp, then one step more). A pixel whose radius first needs
/// undistort's solve in log r (where the radial factor at the pixel's own radius is above 4 or
/// below 1/4: far outside a real calibration's image) goes through the scalar model instead,
/// so that every lane equals the scalar function.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <limits>

#include "fishproj/camera/common.hpp"
#include "fishproj/camera/detail/batch_kernels.hpp"
#include "fishproj/camera/detail/radtan.hpp"
#include "fishproj/camera/detail/simd_pack.hpp"
#include "fishproj/camera/omnidirectional.hpp"
#include "fishproj/camera/pinhole_radtan.hpp"

namespace fishproj::detail::simd {

/// detail::RadTan on packs: the same operations in the same order.
template <class T>
struct RadTanPack {
  using P = Pack<T>;
  T k1, k2, p1, p2, k3, two_k2, two_p1, two_p2, six_p1, six_p2, three_k1, five_k2;
  T eps, eps_sq, residual_tol, max_r8;
  /// RadTan::monotone_to()'s turning points of the slope below r2 (constants of the model):
  /// up to two, each with whether the slope is positive there.
  int turning_points = 0;
  T turning[2] = {T(0), T(0)};
  bool turning_ok[2] = {true, true};

  explicit RadTanPack(const RadTan<T>& d)
      : k1(d.c[0]),
        k2(d.c[1]),
        p1(d.c[2]),
        p2(d.c[3]),
        k3(d.c[4]),
        two_k2(T(2) * k2),
        two_p1(T(2) * p1),
        two_p2(T(2) * p2),
        six_p1(T(6) * p1),
        six_p2(T(6) * p2),
        three_k1(T(3) * k1),
        five_k2(T(5) * k2),
        eps(epsilon<T>()),
        eps_sq(eps * eps),
        residual_tol(T(64) * eps),
        max_r8(T(std::numeric_limits<T>::max()) / max_focal_length<T>()) {
    using std::sqrt;
    const T qa = T(21) * k3, qb = T(10) * k2, qc = T(3) * k1;
    const auto add = [&](const T& s) {
      turning[turning_points] = s;
      turning_ok[turning_points] = d.slope(s) > eps;
      ++turning_points;
    };
    if (qa != T(0)) {
      const T disc = qb * qb - T(4) * qa * qc;
      if (!(disc < T(0))) {
        const T q = sqrt(disc);
        add((-qb + q) / (T(2) * qa));
        add((-qb - q) / (T(2) * qa));
      }
    } else if (qb != T(0)) {
      add(-qc / qb);
    }
  }

  P radial(const P& r2) const { return T(1) + r2 * (P(k1) + r2 * (P(k2) + r2 * P(k3))); }
  P radial_dr2(const P& r2) const { return P(k1) + r2 * (P(two_k2) + r2 * T(3) * P(k3)); }
  P slope(const P& r2) const {
    return T(1) + r2 * (P(three_k1) + r2 * (P(five_k2) + r2 * T(7) * P(k3)));
  }

  void distort(const P& x, const P& y, P& mx, P& my) const {
    const P xy = x * y, r2 = x * x + y * y;
    const P r = radial(r2);
    mx = x * r + P(two_p1) * xy + P(p2) * (r2 + T(2) * x * x);
    my = y * r + P(p1) * (r2 + T(2) * y * y) + P(two_p2) * xy;
  }
  /// d distort / d (x, y) = [j00 off; off j11].
  void d_point(const P& x, const P& y, P& j00, P& off, P& j11) const {
    const P r2 = x * x + y * y;
    const P r = radial(r2), dr = T(2) * radial_dr2(r2);
    off = x * y * dr + P(two_p1) * x + P(two_p2) * y;
    j00 = r + x * x * dr + P(two_p1) * y + P(six_p2) * x;
    j11 = r + y * y * dr + P(six_p1) * y + P(two_p2) * x;
  }

  /// RadTan::monotone_to(r2).
  Mask<T> monotone_to(const P& r2) const {
    Mask<T> ok = slope(r2) > P(eps);
    for (int i = 0; i < turning_points; ++i) {
      const P s(turning[i]);
      ok = ok & (~((s > P(T(0))) & (s < r2)) | Mask<T>::all(turning_ok[i]));
    }
    return ok;
  }
  /// RadTan::valid_at(p, d_point(p)).
  Mask<T> valid_at(const P& x, const P& y, const P& j00, const P& off, const P& j11) const {
    const P r2 = x * x + y * y;
    return (r2 * r2 * (r2 * r2) <= P(max_r8)) & monotone_to(r2) & (j00 * j11 - off * off > P(eps));
  }

  /// The start of both unprojections: m of the pixel and undistort(m); valid where m is in
  /// range and undistort() converged.
  Mask<T> undistort_pixel(const Intrinsics<T>& k, const P (&uv)[2], P& mx, P& my, P& x, P& y,
                          P& j00, P& off, P& j11) const {
    k.normalized(uv, mx, my);
    const Mask<T> in_range = image_norm2_in_range(mx * mx + my * my);
    return undistort(mx, my, x, y, j00, off, j11) & in_range;
  }

  /// The lanes for which RadTan::undistort starts with its solve in log r.
  Mask<T> needs_log_start(const P& dx, const P& dy) const {
    const P rd = sqrt(dx * dx + dy * dy);
    const P r_start = radial(rd * rd);
    return (r_start > P(T(4))) | ((r_start > P(T(0))) & (r_start < P(T(0.25))));
  }

  /// RadTan::undistort from p = d (the lanes without the log-r start): p, d_point(p) and
  /// whether it converged to a point where the distortion is one-to-one.
  Mask<T> undistort(const P& dx, const P& dy, P& x, P& y, P& j00, P& off, P& j11) const {
    const auto step = [&](const P& ax, const P& ay, P& sx, P& sy) {
      P a00, a01, a11, ex, ey;
      d_point(ax, ay, a00, a01, a11);
      distort(ax, ay, ex, ey);
      ex = ex - dx;
      ey = ey - dy;
      const P det = a00 * a11 - a01 * a01;
      sx = (a11 * ex - a01 * ey) / det;
      sy = (a00 * ey - a01 * ex) / det;
    };
    x = dx;
    y = dy;
    Mask<T> active = Mask<T>::all(true);
    P sx, sy;
    for (int i = 0; i < RadTan<T>::kMaxSteps; ++i) {
      step(x, y, sx, sy);
      x = select(active, x - sx, x);
      y = select(active, y - sy, y);
      const P s2 = sx * sx + sy * sy;
      active = active & (s2 > P(eps_sq) * (T(1) + (x * x + y * y)));  // false: converged, NaN
      if (!any(active)) break;
    }
    step(x, y, sx, sy);
    x = x - sx;
    y = y - sy;
    d_point(x, y, j00, off, j11);
    P ex, ey;
    distort(x, y, ex, ey);
    ex = ex - dx;
    ey = ey - dy;
    const P residual = sqrt(ex * ex + ey * ey);
    return isfinite(x) & isfinite(y) &
           (residual <= P(residual_tol) * (T(1) + sqrt(dx * dx + dy * dy))) &
           valid_at(x, y, j00, off, j11);
  }
};

/// The lanes of `lanes` through the scalar model's unproject: ray, Jacobian (3x2 column-major
/// packs, as the kernels write it) and validity replaced by the scalar function's.
template <bool kJac, class Model, class T>
void unproject_lanes_scalar(const Model& model, const Mask<T>& lanes, const Pack<T> (&uv)[2],
                            Pack<T> (&ray)[3], Pack<T>* j, Mask<T>& ok) {
  constexpr std::size_t N = std::size_t(Pack<T>::kSize);
  bool take[N], valid[N];
  store_mask(lanes, take, int(N));
  store_mask(ok, valid, int(N));
  alignas(64) T u[N], v[N], r[3][N], jj[6][N], flags[N];
  uv[0].store(u);
  uv[1].store(v);
  for (int c = 0; c < 3; ++c) ray[c].store(r[c]);
  if constexpr (kJac) {
    for (int c = 0; c < 6; ++c) j[c].store(jj[c]);
  }
  for (std::size_t l = 0; l < N; ++l) {
    if (take[l]) {
      Eigen::Matrix<T, 3, 1> out;
      Eigen::Matrix<T, 3, 2> d;
      valid[l] = kJac ? model.unproject(Eigen::Matrix<T, 2, 1>(u[l], v[l]), out, &d)
                      : model.unproject(Eigen::Matrix<T, 2, 1>(u[l], v[l]), out);
      for (int c = 0; c < 3; ++c) r[c][l] = out[c];
      if constexpr (kJac) {
        for (int c = 0; c < 6; ++c) jj[c][l] = d(c % 3, c / 3);  // column-major, as kernels
      }
    }
    flags[l] = valid[l] ? T(1) : T(0);
  }
  for (int c = 0; c < 3; ++c) ray[c] = Pack<T>::load(r[c]);
  if constexpr (kJac) {
    for (int c = 0; c < 6; ++c) j[c] = Pack<T>::load(jj[c]);
  }
  ok = Pack<T>::load(flags) == Pack<T>(T(1));
}

/// The Jacobian of p(m), the inverse of the distortion: [j00 off; off j11]^-1 as Eigen's 2x2
/// inverse() computes it, times d ray / d p (3x2, row by row), into d ray / d m.
template <class T>
inline void times_inverse(const Pack<T> (&d_ray_d_p)[6], const Pack<T>& j00, const Pack<T>& off,
                          const Pack<T>& j11, Pack<T> (&d_ray_d_m)[6]) {
  using P = Pack<T>;
  const P inv_det = T(1) / (j00 * j11 - off * off);
  const P i00 = j11 * inv_det, i01 = -off * inv_det, i11 = j00 * inv_det;
  for (int i = 0; i < 3; ++i) {
    d_ray_d_m[2 * i] = d_ray_d_p[2 * i] * i00 + d_ray_d_p[2 * i + 1] * i01;
    d_ray_d_m[2 * i + 1] = d_ray_d_p[2 * i] * i01 + d_ray_d_p[2 * i + 1] * i11;
  }
}

// ---------------------------------------------------------------------------------------------

template <class T>
struct Kernel<PinholeRadTan<T>> {
  using P = Pack<T>;
  Intrinsics<T> k;
  RadTanPack<T> dist;
  PinholeRadTan<T> model;
  T eps = epsilon<T>();

  explicit Kernel(const PinholeRadTan<T>& m) : k(m), dist(m.distortion()), model(m) {}

  template <bool kJac>
  Mask<T> project(const P (&point)[3], P (&uv)[2], P* j) const {
    const P &x = point[0], &y = point[1], &z = point[2];
    const P z_inv = T(1) / z;
    const P px = x * z_inv, py = y * z_inv;
    P mx, my, j00, off, j11;
    dist.distort(px, py, mx, my);
    k.pixel(mx, my, uv);
    dist.d_point(px, py, j00, off, j11);
    if constexpr (kJac) {
      const P a = -px * z_inv, b = -py * z_inv;
      k.d_uv_d_point(j00 * z_inv, off * z_inv, j00 * a + off * b,  //
                     off * z_inv, j11 * z_inv, off * a + j11 * b, j);
    }
    const P n2 = x * x + y * y + z * z;
    return point_norm2_in_range(n2) & (z > P(eps) * sqrt(n2)) &
           dist.valid_at(px, py, j00, off, j11) & image_norm2_in_range(mx * mx + my * my);
  }

  template <bool kJac>
  Mask<T> unproject(const P (&uv)[2], P (&ray)[3], P* j) const {
    P mx, my, px, py, j00, off, j11;
    Mask<T> ok = dist.undistort_pixel(k, uv, mx, my, px, py, j00, off, j11);
    const P norm_inv = T(1) / sqrt(T(1) + (px * px + py * py));
    ray[0] = px * norm_inv;
    ray[1] = py * norm_inv;
    ray[2] = norm_inv;
    if constexpr (kJac) {
      const P zero(T(0)), one(T(1));
      const P dv[6] = {one, zero, zero, one, zero, zero};
      P d_ray_d_p[6], d_ray_d_m[6];
      d_normalized_times(ray, norm_inv, dv, d_ray_d_p);
      times_inverse(d_ray_d_p, j00, off, j11, d_ray_d_m);
      k.d_ray_d_uv(d_ray_d_m[0], d_ray_d_m[1], d_ray_d_m[2], d_ray_d_m[3], d_ray_d_m[4],
                   d_ray_d_m[5], j);
    }
    const Mask<T> scalar = dist.needs_log_start(mx, my);
    if (any(scalar)) unproject_lanes_scalar<kJac>(model, scalar, uv, ray, j, ok);
    return ok;
  }
};

// ---------------------------------------------------------------------------------------------

template <class T>
struct Kernel<Omnidirectional<T>> {
  using P = Pack<T>;
  Intrinsics<T> k;
  RadTanPack<T> dist;
  Omnidirectional<T> model;
  T xi, xi_sq, minus_w, one_minus_xi_sq;
  bool xi_le_one;
  T eps = epsilon<T>();

  explicit Kernel(const Omnidirectional<T>& m)
      : k(m),
        dist(m.distortion()),
        model(m),
        xi(m.params()[4]),
        xi_sq(xi * xi),
        minus_w(-m.projection_bound()),
        one_minus_xi_sq(T(1) - xi * xi),
        xi_le_one(xi <= T(1)) {}

  template <bool kJac>
  Mask<T> project(const P (&point)[3], P (&uv)[2], P* j) const {
    const P &x = point[0], &y = point[1], &z = point[2];
    const P rho2 = x * x + y * y;
    const P n2 = rho2 + z * z;
    const P d = sqrt(n2);
    // As Omnidirectional::project: without the cancellation of z + xi d behind the camera (the
    // other form only where a lane is behind: in front it would cost a division per point).
    const Mask<T> back = z < P(T(0));
    const bool any_back = any(back);
    P den_num = z + P(xi) * d, den_den(T(1));
    if (any_back) {
      den_num = select(back, P(xi_sq) * rho2 + P(-one_minus_xi_sq) * z * z, den_num);
      den_den = select(back, P(xi) * d - z, den_den);
    }
    const P den_inv = den_den / den_num;
    const P px = x * den_inv, py = y * den_inv;
    P mx, my, j00, off, j11;
    dist.distort(px, py, mx, my);
    k.pixel(mx, my, uv);
    dist.d_point(px, py, j00, off, j11);
    if constexpr (kJac) {
      const P c = P(xi) / d * den_inv;
      P dden_dz = T(1) + P(xi) * z / d;
      if (any_back) {
        dden_dz =
            select(back, (rho2 + P(one_minus_xi_sq) * z * z) / (d * (d - P(xi) * z)), dden_dz);
      }
      const P e = dden_dz * den_inv;
      const P a00 = den_inv - px * x * c, a01 = -px * y * c, a02 = -px * e;
      const P a10 = -py * x * c, a11 = den_inv - py * y * c, a12 = -py * e;
      k.d_uv_d_point(j00 * a00 + off * a10, j00 * a01 + off * a11, j00 * a02 + off * a12,
                     off * a00 + j11 * a10, off * a01 + j11 * a11, off * a02 + j11 * a12, j);
    }
    return point_norm2_in_range(n2) & (z > P(minus_w) * d) & (den_num > P(eps) * d * den_den) &
           dist.valid_at(px, py, j00, off, j11) & image_norm2_in_range(mx * mx + my * my);
  }

  template <bool kJac>
  Mask<T> unproject(const P (&uv)[2], P (&ray)[3], P* j) const {
    P mx, my, px, py, j00, off, j11;
    Mask<T> ok = dist.undistort_pixel(k, uv, mx, my, px, py, j00, off, j11);
    const P r2 = px * px + py * py;
    const P q2 = T(1) + P(one_minus_xi_sq) * r2;
    const P q = sqrt(q2);
    const P den = T(1) + r2;
    const P f = (P(xi) + q) / den;
    ray[0] = f * px;
    ray[1] = f * py;
    ray[2] = (T(1) - P(xi_sq) * r2) / (q + P(xi) * r2);
    if constexpr (kJac) {
      const P df_dr2 = (P(one_minus_xi_sq) / (T(2) * q) - f) / den;
      const P g0 = T(2) * px * df_dr2, g1 = T(2) * py * df_dr2;
      const P d_ray_d_p[6] = {f + px * g0, px * g1, py * g0, f + py * g1, g0, g1};
      P d_ray_d_m[6];
      times_inverse(d_ray_d_p, j00, off, j11, d_ray_d_m);
      k.d_ray_d_uv(d_ray_d_m[0], d_ray_d_m[1], d_ray_d_m[2], d_ray_d_m[3], d_ray_d_m[4],
                   d_ray_d_m[5], j);
    }
    ok = ok & (Mask<T>::all(xi_le_one) | (q2 > P(eps))) & isfinite(ray[2]);
    const Mask<T> scalar = dist.needs_log_start(mx, my);
    if (any(scalar)) unproject_lanes_scalar<kJac>(model, scalar, uv, ray, j, ok);
    return ok;
  }
};

}  // namespace fishproj::detail::simd
