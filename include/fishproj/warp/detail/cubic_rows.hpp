// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The cubics of a mapped crop row (GridMapper): x = c0 + k (c1 + k (c2 + k c3)) and y likewise
/// with c4 .. c7, at k = u + shift, for the crop columns u of one tile. On CPUs that run the
/// AVX-512 sampler they are evaluated with one fixed sequence of fused multiply-adds, the one
/// the fused AVX-512 sampler repeats per 16 pixels, so that a mapped row and the fused warp
/// give the same coordinates to the last bit; elsewhere by plain arithmetic.
#pragma once

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define FISHPROJ_HAVE_AVX512_SAMPLER 1
#include <immintrin.h>
#else
#define FISHPROJ_HAVE_AVX512_SAMPLER 0
#endif

#include <cstddef>

namespace fishproj::detail {

/// \brief A mapped crop row as one cubic per 16-column group (GridMapper::row_cubics()):
/// group g (columns 16 g .. 16 g + 15) lies in tile i = tile[g] and maps to
/// x = c0 + k (c1 + k (c2 + k c3)), y likewise with c4 .. c7, at k = u - node[i], where
/// c_q = coefficients[q * stride + i].
struct RowCubics {
  const float* coefficients = nullptr;  ///< null: the row is not all cubics
  std::size_t stride = 0;
  const int* tile = nullptr;
  const int* node = nullptr;
};

struct DsRayRow;  // detail/ray_rows.hpp

/// The points of one crop row for a row sampler: its cubics where they have coefficients, else
/// its rays where it has them, else two arrays of x and y.
struct RowPoints {
  RowCubics cubics;
  const float* x = nullptr;
  const float* y = nullptr;
  const DsRayRow* rays = nullptr;
};

#if FISHPROJ_HAVE_AVX512_SAMPLER

// GCC 12 warns inside its own AVX-512 intrinsics (_mm512_undefined_*) once they are inlined:
// the AVX-512 code sits between these two.
#if defined(__GNUC__) && !defined(__clang__)
#define FISHPROJ_AVX512_BEGIN                                                                \
  _Pragma("GCC diagnostic push") _Pragma("GCC diagnostic ignored \"-Wmaybe-uninitialized\"") \
      _Pragma("GCC diagnostic ignored \"-Wuninitialized\"")
#define FISHPROJ_AVX512_END _Pragma("GCC diagnostic pop")
#else
#define FISHPROJ_AVX512_BEGIN
#define FISHPROJ_AVX512_END
#endif

FISHPROJ_AVX512_BEGIN

/// The target of every AVX-512 function (a function attribute: no compiler flag needed; the
/// functions run only where cpu_has_avx512_sampler()).
#define FISHPROJ_AVX512 __attribute__((target("avx512f,avx512bw,avx512vbmi")))

/// True when this CPU runs the AVX-512 sampler.
inline bool cpu_has_avx512_sampler() {
  static const bool has = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                          __builtin_cpu_supports("avx512vbmi");
  return has;
}

/// Lane indices 0 .. 15.
FISHPROJ_AVX512 inline __m512i avx512_iota() {
  return _mm512_set_epi32(15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
}

/// c0 + k (c1 + k (c2 + k c3)) by three fused multiply-adds.
FISHPROJ_AVX512 inline __m512 avx512_cubic(__m512 k, float c0, float c1, float c2, float c3) {
  const __m512 r = _mm512_fmadd_ps(k, _mm512_set1_ps(c3), _mm512_set1_ps(c2));
  return _mm512_fmadd_ps(k, _mm512_fmadd_ps(k, r, _mm512_set1_ps(c1)), _mm512_set1_ps(c0));
}

/// k = u + shift for the sixteen columns u0 .. u0 + 15.
FISHPROJ_AVX512 inline __m512 avx512_columns(int u0, float shift) {
  return _mm512_add_ps(_mm512_cvtepi32_ps(_mm512_add_epi32(_mm512_set1_epi32(u0), avx512_iota())),
                       _mm512_set1_ps(shift));
}

/// The cubics c_q = c[q * stride] (x: q = 0 .. 3, y: 4 .. 7) at k = u + shift for the sixteen
/// columns u0 .. u0 + 15: the one evaluation of both the mapped rows and the fused sampler.
FISHPROJ_AVX512 inline void avx512_tile_cubics(const float* c, std::size_t stride, int u0,
                                               float shift, __m512& x, __m512& y) {
  const __m512 k = avx512_columns(u0, shift);
  x = avx512_cubic(k, c[0], c[stride], c[2 * stride], c[3 * stride]);
  y = avx512_cubic(k, c[4 * stride], c[5 * stride], c[6 * stride], c[7 * stride]);
}

/// eval_cubics() with AVX-512.
FISHPROJ_AVX512 inline void eval_cubics_avx512(const float* c, std::size_t tiles, const int* begin,
                                               const int* end, const int* node, float du, float* x,
                                               float* y) {
  for (std::size_t i = 0; i < tiles; ++i) {
    const float shift = du - float(node[i]);
    for (int u = begin[i]; u < end[i]; u += 16) {
      const __mmask16 m = __mmask16(end[i] - u >= 16 ? 0xFFFFu : (1u << (end[i] - u)) - 1);
      __m512 xs, ys;
      avx512_tile_cubics(c + i, tiles, u, shift, xs, ys);
      _mm512_mask_storeu_ps(x + u, m, xs);
      _mm512_mask_storeu_ps(y + u, m, ys);
    }
  }
}

/// tile_cubics_at() with AVX-512.
FISHPROJ_AVX512 inline void tile_cubics_at_avx512(const float* P, std::size_t tiles, float t,
                                                  float* b) {
  const __m512 tv = _mm512_set1_ps(t);
  for (std::size_t i = 0; i < tiles; i += 16) {
    const __mmask16 m = __mmask16(tiles - i >= 16 ? 0xFFFFu : (1u << (tiles - i)) - 1);
    for (std::size_t q = 0; q < 8; ++q) {
      const float* p = P + 4 * q * tiles + i;
      __m512 r = _mm512_maskz_loadu_ps(m, p + 3 * tiles);
      r = _mm512_fmadd_ps(r, tv, _mm512_maskz_loadu_ps(m, p + 2 * tiles));
      r = _mm512_fmadd_ps(r, tv, _mm512_maskz_loadu_ps(m, p + tiles));
      r = _mm512_fmadd_ps(r, tv, _mm512_maskz_loadu_ps(m, p));
      _mm512_mask_storeu_ps(b + q * tiles + i, m, r);
    }
  }
}

FISHPROJ_AVX512_END

#endif  // FISHPROJ_HAVE_AVX512_SAMPLER

/// \brief x[u], y[u] for the columns u in [begin[i], end[i]) of every tile i < tiles, from the
/// tile's cubics c_q = c[q * tiles + i] (x: q = 0 .. 3, y: 4 .. 7) at k = u + du - node[i].
inline void eval_cubics(const float* c, std::size_t tiles, const int* begin, const int* end,
                        const int* node, float du, float* __restrict x, float* __restrict y) {
#if FISHPROJ_HAVE_AVX512_SAMPLER
  if (cpu_has_avx512_sampler()) return eval_cubics_avx512(c, tiles, begin, end, node, du, x, y);
#endif
  for (std::size_t i = 0; i < tiles; ++i) {
    const float shift = du - float(node[i]);
    const float* ci = c + i;
    const float x0 = ci[0], x1 = ci[tiles], x2 = ci[2 * tiles], x3 = ci[3 * tiles];
    const float y0 = ci[4 * tiles], y1 = ci[5 * tiles], y2 = ci[6 * tiles], y3 = ci[7 * tiles];
    for (int u = begin[i]; u < end[i]; ++u) {
      const float k = float(u) + shift;
      x[u] = x0 + k * (x1 + k * (x2 + k * x3));
      y[u] = y0 + k * (y1 + k * (y2 + k * y3));
    }
  }
}

/// \brief The cubics of every tile of a tile row along one crop row (at t = v - v_j): coefficient
/// q = 0 .. 7 of tile i, b[q * tiles + i] = P0 + t (P1 + t (P2 + t P3)) with
/// Pn = P[(4 q + n) * tiles + i], the tile's coefficient q as a cubic in t.
inline void tile_cubics_at(const float* __restrict P, std::size_t tiles, float t,
                           float* __restrict b) {
#if FISHPROJ_HAVE_AVX512_SAMPLER
  if (cpu_has_avx512_sampler()) return tile_cubics_at_avx512(P, tiles, t, b);
#endif
  for (std::size_t q = 0; q < 8; ++q) {
    const float* p0 = P + 4 * q * tiles;
    const float *p1 = p0 + tiles, *p2 = p1 + tiles, *p3 = p2 + tiles;
    float* bq = b + q * tiles;
    for (std::size_t i = 0; i < tiles; ++i) bq[i] = p0[i] + t * (p1[i] + t * (p2[i] + t * p3[i]));
  }
}

}  // namespace fishproj::detail
