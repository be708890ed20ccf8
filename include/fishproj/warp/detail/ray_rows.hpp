// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Rows of a pinhole crop of a double-sphere input, mapped exactly per pixel: a pinhole crop's
/// rays are linear along a crop row, p(u) = a + u b in the input camera's frame (not unit
/// length: the DS projection does not depend on a ray's length), so each pixel costs three fused
/// multiply-adds for its ray and the DS projection (two square roots, one division), in float,
/// with no grid. On CPUs that run the AVX-512 sampler both the mapped rows and the fused sampler
/// evaluate it with one fixed sequence of AVX-512 operations (the same coordinates to the last
/// bit); elsewhere by plain arithmetic.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include "fishproj/warp/detail/cubic_rows.hpp"
#include "fishproj/warp/detail/map_exact.hpp"

namespace fishproj::detail {

/// One crop row: the ray of column u is (a + u b), and the input DS lens in float.
struct DsRayRow {
  float a[3] = {0, 0, 0}, b[3] = {0, 0, 0};
  float fx = 0, fy = 0, cx = 0, cy = 0, xi = 0, alpha = 0;
  float bound = 0;  ///< DoubleSphere::projection_bound(): projectable iff z > -bound |p|
};

#if FISHPROJ_HAVE_AVX512_SAMPLER

FISHPROJ_AVX512_BEGIN

/// The input points of the sixteen columns u0 .. u0 + 15 of row r into X, Y, and the lanes
/// whose rays the lens projects into ok (NaN in the others, which the sampler takes as outside
/// the image, like kInvalidCoordinate). The validity test is DoubleSphere::project()'s, in
/// float.
FISHPROJ_AVX512 __attribute__((always_inline)) inline void avx512_ds_rays(const DsRayRow& r, int u0,
                                                                          __m512& X, __m512& Y,
                                                                          __mmask16& ok) {
  const __m512 u = _mm512_cvtepi32_ps(_mm512_add_epi32(_mm512_set1_epi32(u0), avx512_iota()));
  const __m512 px = _mm512_fmadd_ps(u, _mm512_set1_ps(r.b[0]), _mm512_set1_ps(r.a[0]));
  const __m512 py = _mm512_fmadd_ps(u, _mm512_set1_ps(r.b[1]), _mm512_set1_ps(r.a[1]));
  const __m512 pz = _mm512_fmadd_ps(u, _mm512_set1_ps(r.b[2]), _mm512_set1_ps(r.a[2]));
  const __m512 rho2 = _mm512_fmadd_ps(py, py, _mm512_mul_ps(px, px));
  const __m512 d1 = _mm512_sqrt_ps(_mm512_fmadd_ps(pz, pz, rho2));
  const __m512 k = _mm512_fmadd_ps(_mm512_set1_ps(r.xi), d1, pz);
  const __m512 d2 = _mm512_sqrt_ps(_mm512_fmadd_ps(k, k, rho2));
  const __m512 n =
      _mm512_fmadd_ps(_mm512_set1_ps(r.alpha), d2, _mm512_mul_ps(_mm512_set1_ps(1.f - r.alpha), k));
  ok = _mm512_cmp_ps_mask(pz, _mm512_mul_ps(_mm512_set1_ps(-r.bound), d1), _CMP_GT_OQ) &
       _mm512_cmp_ps_mask(n, _mm512_mul_ps(_mm512_set1_ps(epsilon<float>()), d1), _CMP_GT_OQ);
  const __m512 inv = _mm512_mask_div_ps(_mm512_set1_ps(std::numeric_limits<float>::quiet_NaN()), ok,
                                        _mm512_set1_ps(1.f), n);
  X = _mm512_fmadd_ps(_mm512_mul_ps(px, _mm512_set1_ps(r.fx)), inv, _mm512_set1_ps(r.cx));
  Y = _mm512_fmadd_ps(_mm512_mul_ps(py, _mm512_set1_ps(r.fy)), inv, _mm512_set1_ps(r.cy));
}

/// ds_ray_row() with AVX-512.
FISHPROJ_AVX512 inline void ds_ray_row_avx512(const DsRayRow& r, int n, float* x, float* y,
                                              std::uint8_t* valid) {
  for (int u = 0; u < n; u += 16) {
    const __mmask16 m = __mmask16(n - u >= 16 ? 0xFFFFu : (1u << (n - u)) - 1);
    __m512 xs, ys;
    __mmask16 ok;
    avx512_ds_rays(r, u, xs, ys, ok);
    const __m512 invalid = _mm512_set1_ps(kInvalidCoordinate);
    _mm512_mask_storeu_ps(x + u, m, _mm512_mask_blend_ps(ok, invalid, xs));
    _mm512_mask_storeu_ps(y + u, m, _mm512_mask_blend_ps(ok, invalid, ys));
    if (valid != nullptr) {  // bytes 0/1 of the lanes, the step's first 16 bytes
      _mm512_mask_storeu_epi8(valid + u, __mmask64(m),
                              _mm512_maskz_mov_epi8(__mmask64(ok), _mm512_set1_epi8(1)));
    }
  }
}

/// Crop coordinates of a fused-warp row computed from its rays, as ds_ray_row_avx512() computes
/// them (a RowPoints functor of the AVX-512 sampler).
struct Avx512DsRays {
  DsRayRow row;  ///< by value, so that its constants stay in registers across the row
  FISHPROJ_AVX512 __attribute__((always_inline)) inline void operator()(int i, __mmask16, __m512& X,
                                                                        __m512& Y) const {
    __mmask16 ok;
    avx512_ds_rays(row, i, X, Y, ok);
  }
};

FISHPROJ_AVX512_END

#endif  // FISHPROJ_HAVE_AVX512_SAMPLER

/// ds_ray_row() by plain arithmetic, in the order of avx512_ds_rays().
inline void ds_ray_row_portable(const DsRayRow& r, int n, float* __restrict x, float* __restrict y,
                                std::uint8_t* valid) {
  const float eps = epsilon<float>();
  for (int u = 0; u < n; ++u) {
    const float uf = float(u);
    const float px = uf * r.b[0] + r.a[0], py = uf * r.b[1] + r.a[1], pz = uf * r.b[2] + r.a[2];
    const float rho2 = px * px + py * py;
    const float d1 = std::sqrt(rho2 + pz * pz);
    const float k = r.xi * d1 + pz;
    const float d2 = std::sqrt(rho2 + k * k);
    const float den = r.alpha * d2 + (1.f - r.alpha) * k;
    const bool ok = (pz > -r.bound * d1) & (den > eps * d1);
    const float inv = ok ? 1.f / den : 0.f;
    x[u] = ok ? px * r.fx * inv + r.cx : kInvalidCoordinate;
    y[u] = ok ? py * r.fy * inv + r.cy : kInvalidCoordinate;
    if (valid != nullptr) valid[u] = ok ? 1 : 0;
  }
}

/// \brief x[u], y[u] for the columns u in [0, n) of row r: the DS projection of a + u b, or
/// kInvalidCoordinate (and valid[u] = 0; valid may be null) where the lens cannot project it.
inline void ds_ray_row(const DsRayRow& r, int n, float* x, float* y, std::uint8_t* valid) {
#if FISHPROJ_HAVE_AVX512_SAMPLER
  if (cpu_has_avx512_sampler()) return ds_ray_row_avx512(r, n, x, y, valid);
#endif
  ds_ray_row_portable(r, n, x, y, valid);
}

}  // namespace fishproj::detail
