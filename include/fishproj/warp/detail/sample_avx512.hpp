// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The AVX-512 (F, BW, VBMI) path of the 8-bit bilinear sampler for 3- and 4-channel images:
/// sixteen output pixels per step, with the arithmetic of sample_avx2.hpp (bit-identical to the
/// portable bilinear_u8()). Chosen at run time like the AVX2 path.
#pragma once

#include <cstddef>
#include <cstdint>

#include "fishproj/warp/detail/sample.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define FISHPROJ_HAVE_AVX512_SAMPLER 1
#include <immintrin.h>
#else
#define FISHPROJ_HAVE_AVX512_SAMPLER 0
#endif

namespace fishproj::detail {

#if FISHPROJ_HAVE_AVX512_SAMPLER

#define FISHPROJ_AVX512 __attribute__((target("avx512f,avx512bw,avx512vbmi")))

// GCC 12 warns inside its own AVX-512 intrinsics (_mm512_undefined_*) once they are inlined.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

/// True when this CPU runs the AVX-512 sampler.
inline bool cpu_has_avx512_sampler() {
  static const bool has = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                          __builtin_cpu_supports("avx512vbmi");
  return has;
}

/// 32-bit lane indices as a constant vector.
FISHPROJ_AVX512 inline __m512i avx512_lanes(int a, int b, int step) {
  // Lane k gets a + (k / b) * step: groups of b equal indices.
  alignas(64) std::int32_t idx[16];
  for (int k = 0; k < 16; ++k) idx[k] = a + (k / b) * step;
  return _mm512_load_si512(idx);
}

/// The rounded vertical blend of the pixels in the low (odd = false) or high 64 bits of each
/// 128-bit lane; `w` holds (32 - ay, ay) per 32-bit lane, arranged to match.
FISHPROJ_AVX512 inline __m512i avx512_vertical(__m512i top, __m512i bottom, bool odd, __m512i w) {
  const __m512i mixed =
      odd ? _mm512_unpackhi_epi16(top, bottom) : _mm512_unpacklo_epi16(top, bottom);
  return _mm512_srai_epi32(_mm512_add_epi32(_mm512_madd_epi16(mixed, w), _mm512_set1_epi32(512)),
                           10);
}

/// Samples pixels [0, n) of a row as sample_span<C>() would, sixteen at a time.
/// \pre C is 3 or 4; src is a checked image of C channels.
template <int C>
FISHPROJ_AVX512 void sample_span_u8_avx512(const ImageView<const std::uint8_t>& src,
                                           const float* xs, const float* ys, int n,
                                           const std::uint8_t* border, std::uint8_t* out) {
  static_assert(C == 3 || C == 4, "the AVX-512 sampler handles 3 and 4 channels");
  const std::uint8_t* base = src.data;
  const std::ptrdiff_t stride = src.stride;
  const __m512 k32 = _mm512_set1_ps(32.f);
  // As in the AVX2 path: the 8-byte loads must stay inside the row.
  const __m512i max_x0 = _mm512_set1_epi32(src.width - (C == 3 ? 3 : 2));
  const __m512i max_y0 = _mm512_set1_epi32(src.height - 2);
  const __m512i mask31 = _mm512_set1_epi32(31);
  const __m512i stride_v = _mm512_set1_epi32(int(stride));
  // Weights by table, a = 0 .. 31: horizontal byte pairs (32 - a, a) twice, vertical 16-bit
  // pairs (32 - a, a).
  alignas(64) std::int32_t table_h[32], table_v[32];
  for (int a = 0; a < 32; ++a) {
    table_h[a] = std::int32_t(std::uint32_t((a << 8) | (32 - a)) * 0x10001u);
    table_v[a] = std::int32_t((std::uint32_t(a) << 16) | std::uint32_t(32 - a));
  }
  const __m512i th_lo = _mm512_load_si512(table_h), th_hi = _mm512_load_si512(table_h + 16);
  const __m512i tv_lo = _mm512_load_si512(table_v), tv_hi = _mm512_load_si512(table_v + 16);
  const bool offsets_fit = stride * std::ptrdiff_t(src.height) < (std::ptrdiff_t(1) << 31);
  alignas(64) std::int8_t pair_bytes[64], out_bytes[64];
  for (int k = 0; k < 64; ++k) {
    // Within each 8-byte tap pair, interleave the two taps per channel (zero the padding).
    const int in_pair = k % 8, c = in_pair / 2, tap = in_pair % 2;
    pair_bytes[k] = std::int8_t(c < C ? (k / 8) % 2 * 8 + tap * C + c : -1);
  }
  // After the byte pack, 32-bit group g holds pixel (g / 4) * 2 + g % 2 + (g % 4 >= 2 ? 8 : 0)
  // (packus interleaves its operands per 128-bit lane); gather pixel p's C bytes in order.
  for (int k = 0; k < 64; ++k) {
    const int p = k / C, c = k % C;
    const int g = (p % 8) / 2 * 4 + p % 2 + (p >= 8 ? 2 : 0);
    out_bytes[k] = std::int8_t(p < 16 ? g * 4 + c : 0);
  }
  const __m512i pair_shuffle = _mm512_load_si512(pair_bytes);
  const __m512i out_permute = _mm512_load_si512(out_bytes);
  const __m512i dup_a = avx512_lanes(0, 2, 1), dup_b = avx512_lanes(8, 2, 1);
  const __m512i wv_a0 = avx512_lanes(0, 4, 2), wv_a1 = avx512_lanes(1, 4, 2);
  const __m512i wv_b0 = avx512_lanes(8, 4, 2), wv_b1 = avx512_lanes(9, 4, 2);
  const __mmask64 store_mask = C == 4 ? ~__mmask64(0) : (__mmask64(1) << 48) - 1;
  // Sixteen border pixels, for groups that lie wholly outside the image.
  alignas(64) std::uint8_t border_bytes[64];
  for (int k = 0; k < 64; ++k) border_bytes[k] = border[k % C];
  const __m512i border_pixels = _mm512_load_si512(border_bytes);
  const __m512i minus_one = _mm512_set1_epi32(-1);
  const __m512i width_v = _mm512_set1_epi32(src.width), height_v = _mm512_set1_epi32(src.height);

  int i = 0;
  for (; offsets_fit && i + 16 <= n; i += 16) {
    // No clamp needed: an out-of-range or NaN product converts to INT_MIN, which fails the
    // inside test, and the portable path clamps.
    const __m512i X = _mm512_cvtps_epi32(_mm512_mul_ps(_mm512_loadu_ps(xs + i), k32));
    const __m512i Y = _mm512_cvtps_epi32(_mm512_mul_ps(_mm512_loadu_ps(ys + i), k32));
    const __m512i x0 = _mm512_srai_epi32(X, 5), y0 = _mm512_srai_epi32(Y, 5);
    const __mmask16 inside =
        _mm512_cmple_epu32_mask(x0, max_x0) & _mm512_cmple_epu32_mask(y0, max_y0);
    if (inside != 0xFFFF) {
      // No tap of a pixel inside the image (the portable path's border case, NaN included):
      // x0 < -1, x0 >= width, y0 < -1 or y0 >= height.
      const __mmask16 outside =
          _mm512_cmplt_epi32_mask(x0, minus_one) | _mm512_cmpge_epi32_mask(x0, width_v) |
          _mm512_cmplt_epi32_mask(y0, minus_one) | _mm512_cmpge_epi32_mask(y0, height_v);
      if (outside == 0xFFFF) {
        _mm512_mask_storeu_epi8(out + std::ptrdiff_t(i) * C, store_mask, border_pixels);
      } else {
        sample_span<C>(src, xs, ys, i, i + 16, border, out);
      }
      continue;
    }
    const __m512i ax = _mm512_and_si512(X, mask31), ay = _mm512_and_si512(Y, mask31);
    const __m512i x0_bytes =
        C == 4 ? _mm512_slli_epi32(x0, 2) : _mm512_add_epi32(x0, _mm512_slli_epi32(x0, 1));
    const __m512i off = _mm512_add_epi32(_mm512_mullo_epi32(y0, stride_v), x0_bytes);
    const __m256i off_a = _mm512_castsi512_si256(off), off_b = _mm512_extracti64x4_epi64(off, 1);
    // Tap pairs, pixels 0..7 (a) and 8..15 (b), two per 128-bit lane.
    const __m512i top_a = _mm512_shuffle_epi8(_mm512_i32gather_epi64(off_a, base, 1), pair_shuffle);
    const __m512i top_b = _mm512_shuffle_epi8(_mm512_i32gather_epi64(off_b, base, 1), pair_shuffle);
    const __m512i bottom_a =
        _mm512_shuffle_epi8(_mm512_i32gather_epi64(off_a, base + stride, 1), pair_shuffle);
    const __m512i bottom_b =
        _mm512_shuffle_epi8(_mm512_i32gather_epi64(off_b, base + stride, 1), pair_shuffle);

    const __m512i wh = _mm512_permutex2var_epi32(th_lo, ax, th_hi);
    const __m512i wh_a = _mm512_permutexvar_epi32(dup_a, wh);
    const __m512i wh_b = _mm512_permutexvar_epi32(dup_b, wh);
    const __m512i h0a = _mm512_maddubs_epi16(top_a, wh_a), h0b = _mm512_maddubs_epi16(top_b, wh_b);
    const __m512i h1a = _mm512_maddubs_epi16(bottom_a, wh_a);
    const __m512i h1b = _mm512_maddubs_epi16(bottom_b, wh_b);

    const __m512i wv = _mm512_permutex2var_epi32(tv_lo, ay, tv_hi);
    // Even pixels of a (0 2 4 6), odd (1 3 5 7), and the same for b (8 .. 15).
    const __m512i qa0 = avx512_vertical(h0a, h1a, false, _mm512_permutexvar_epi32(wv_a0, wv));
    const __m512i qa1 = avx512_vertical(h0a, h1a, true, _mm512_permutexvar_epi32(wv_a1, wv));
    const __m512i qb0 = avx512_vertical(h0b, h1b, false, _mm512_permutexvar_epi32(wv_b0, wv));
    const __m512i qb1 = avx512_vertical(h0b, h1b, true, _mm512_permutexvar_epi32(wv_b1, wv));
    const __m512i packed =
        _mm512_packus_epi16(_mm512_packs_epi32(qa0, qa1), _mm512_packs_epi32(qb0, qb1));
    _mm512_mask_storeu_epi8(out + std::ptrdiff_t(i) * C, store_mask,
                            _mm512_permutexvar_epi8(out_permute, packed));
  }
  sample_span<C>(src, xs, ys, i, n, border, out);
}

#undef FISHPROJ_AVX512

#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

#endif  // FISHPROJ_HAVE_AVX512_SAMPLER

}  // namespace fishproj::detail
