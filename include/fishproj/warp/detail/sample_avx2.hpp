// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The AVX2 path of the 8-bit bilinear sampler for 3- and 4-channel images: eight output
/// pixels per step, bit-identical to the portable bilinear_u8() (same rounding, same integer
/// weights, evaluated separably: (p (32 - ax) + p' ax)(32 - ay) + (q (32 - ax) + q' ax) ay).
///
/// Compiled with a function-level target attribute and chosen at run time
/// (__builtin_cpu_supports), so it needs no compiler flag and never runs on a CPU without
/// AVX2. Pixels whose 2x2 neighbourhood is not entirely inside the image go through the portable
/// path.
#pragma once

#include <cstddef>
#include <cstdint>

#include "fishproj/warp/detail/sample.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define FISHPROJ_HAVE_AVX2_SAMPLER 1
#include <immintrin.h>
#else
#define FISHPROJ_HAVE_AVX2_SAMPLER 0
#endif

namespace fishproj::detail {

#if FISHPROJ_HAVE_AVX2_SAMPLER

/// True when this CPU runs AVX2 code.
inline bool cpu_has_avx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}

#define FISHPROJ_AVX2 __attribute__((target("avx2")))

/// The tap pairs (8 bytes from each offset) of pixels [0 1 | 2 3] (a) and [4 5 | 6 7] (b)
/// of one image row, interleaved per channel by `shuffle`; lanes outside the 64-bit masks
/// load_a, load_b are not read (zero).
FISHPROJ_AVX2 inline void avx2_row_taps(const std::uint8_t* row, __m256i offset, __m256i load_a,
                                        __m256i load_b, __m256i shuffle, __m256i& a, __m256i& b) {
  const auto* base = reinterpret_cast<const long long*>(row);
  const __m256i zero = _mm256_setzero_si256();
  a = _mm256_mask_i32gather_epi64(zero, base, _mm256_castsi256_si128(offset), load_a, 1);
  b = _mm256_mask_i32gather_epi64(zero, base, _mm256_extracti128_si256(offset, 1), load_b, 1);
  a = _mm256_shuffle_epi8(a, shuffle);
  b = _mm256_shuffle_epi8(b, shuffle);
}

/// The rounded vertical blend (h_top (32 - ay) + h_bottom ay + 512) >> 10 of pixels P and
/// P + 2, held in the low (P even) or high (P odd) 64 bits of the two halves; wv holds
/// (32 - ay, ay) per pixel.
template <int P>
FISHPROJ_AVX2 inline __m256i avx2_vertical(__m256i top, __m256i bottom, __m256i wv) {
  const __m256i mixed =
      P % 2 == 0 ? _mm256_unpacklo_epi16(top, bottom) : _mm256_unpackhi_epi16(top, bottom);
  const __m256i w =
      _mm256_permutevar8x32_epi32(wv, _mm256_setr_epi32(P, P, P, P, P + 2, P + 2, P + 2, P + 2));
  return _mm256_srai_epi32(_mm256_add_epi32(_mm256_madd_epi16(mixed, w), _mm256_set1_epi32(512)),
                           10);
}

/// Stores eight packed pixels of C bytes (the first 8 C bytes of `pixels`).
template <int C>
FISHPROJ_AVX2 inline void avx2_store_pixels(std::uint8_t* dst, __m256i pixels) {
  if constexpr (C == 4) {
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(dst), pixels);
  } else {
    _mm_storeu_si128(reinterpret_cast<__m128i*>(dst), _mm256_castsi256_si128(pixels));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(dst + 16), _mm256_extracti128_si256(pixels, 1));
  }
}

/// Samples pixels [0, n) of a row as sample_span<C>() would, eight at a time.
/// \pre C is 3 or 4; src is a checked image of C channels.
template <int C>
FISHPROJ_AVX2 void sample_span_u8_avx2(const ImageView<const std::uint8_t>& src, const float* xs,
                                       const float* ys, int n, const std::uint8_t* border,
                                       std::uint8_t* out) {
  static_assert(C == 3 || C == 4, "the AVX2 sampler handles 3 and 4 channels");
  const std::uint8_t* base = src.data;
  const std::ptrdiff_t stride = src.stride;
  const __m256 k32 = _mm256_set1_ps(32.f);
  const __m256i max_x0 = _mm256_set1_epi32(simd_max_x0<C>(src));
  const __m256i max_y0 = _mm256_set1_epi32(src.height - 2);
  const __m256i mask31 = _mm256_set1_epi32(31);
  const __m256i k32i = _mm256_set1_epi32(32);
  const __m256i stride_v = _mm256_set1_epi32(int(stride));
  const bool simd_fits = simd_sampler_fits<C>(src);
  // Within each 8-byte tap pair (p0..p(C-1), p'0..p'(C-1)): interleave p and p' per channel.
  const __m256i pair_shuffle =
      C == 3 ? _mm256_setr_epi8(0, 3, 1, 4, 2, 5, -1, -1, 8, 11, 9, 12, 10, 13, -1, -1, 0, 3, 1, 4,
                                2, 5, -1, -1, 8, 11, 9, 12, 10, 13, -1, -1)
             : _mm256_setr_epi8(0, 4, 1, 5, 2, 6, 3, 7, 8, 12, 9, 13, 10, 14, 11, 15, 0, 4, 1, 5, 2,
                                6, 3, 7, 8, 12, 9, 13, 10, 14, 11, 15);
  const __m256i drop_pad = _mm256_setr_epi8(0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1,
                                            0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1);

  // Eight border pixels, for groups that lie wholly outside the image.
  std::uint32_t border_word = 0;
  for (int c = 0; c < C; ++c) border_word |= std::uint32_t(border[c]) << (8 * c);
  // Byte k of eight pixels is channel k % C.
  const __m256i border_pixels = _mm256_shuffle_epi8(
      _mm256_set1_epi32(int(border_word)),
      C == 3 ? _mm256_setr_epi8(0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1,
                                2, 0, 1, 2, 0, 1, 2, 0, 1)
             : _mm256_setr_epi8(0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2,
                                3, 0, 1, 2, 3, 0, 1, 2, 3));
  const __m256i minus_one = _mm256_set1_epi32(-1);
  const __m256i last_x = _mm256_set1_epi32(src.width - 1),
                last_y = _mm256_set1_epi32(src.height - 1);

  int i = 0;
  for (; simd_fits && i + 8 <= n; i += 8) {
    // No clamp needed: an out-of-range or NaN product converts to INT_MIN, which fails the
    // inside test (and its lane is then not loaded).
    const __m256i X = _mm256_cvtps_epi32(_mm256_mul_ps(_mm256_loadu_ps(xs + i), k32));
    const __m256i Y = _mm256_cvtps_epi32(_mm256_mul_ps(_mm256_loadu_ps(ys + i), k32));
    const __m256i x0 = _mm256_srai_epi32(X, 5), y0 = _mm256_srai_epi32(Y, 5);
    // (unsigned) x0 <= max_x0 and the same for y0: the lanes whose 2x2 neighbourhood (and
    // 8-byte loads) lie inside the image.
    const __m256i inside = _mm256_and_si256(_mm256_cmpeq_epi32(_mm256_min_epu32(x0, max_x0), x0),
                                            _mm256_cmpeq_epi32(_mm256_min_epu32(y0, max_y0), y0));
    const int inside_bits = _mm256_movemask_ps(_mm256_castsi256_ps(inside));
    if (inside_bits == 0) {
      // No lane inside. All border pixels when no tap is inside the image (the portable path's
      // border case, NaN included: x0 < -1, x0 > width - 1, y0 < -1 or y0 > height - 1).
      const __m256i outside = _mm256_or_si256(
          _mm256_or_si256(_mm256_cmpgt_epi32(minus_one, x0), _mm256_cmpgt_epi32(x0, last_x)),
          _mm256_or_si256(_mm256_cmpgt_epi32(minus_one, y0), _mm256_cmpgt_epi32(y0, last_y)));
      if (_mm256_movemask_epi8(outside) == -1) {
        avx2_store_pixels<C>(out + std::ptrdiff_t(i) * C, border_pixels);
        continue;
      }
    }
    const __m256i ax = _mm256_and_si256(X, mask31), ay = _mm256_and_si256(Y, mask31);
    const __m256i x0_bytes =
        C == 4 ? _mm256_slli_epi32(x0, 2) : _mm256_add_epi32(x0, _mm256_slli_epi32(x0, 1));
    const __m256i off = _mm256_add_epi32(_mm256_mullo_epi32(y0, stride_v), x0_bytes);
    // Pixel order [0 1 | 2 3] and [4 5 | 6 7]; only inside lanes load.
    const __m256i load_a = _mm256_cvtepi32_epi64(_mm256_castsi256_si128(inside));
    const __m256i load_b = _mm256_cvtepi32_epi64(_mm256_extracti128_si256(inside, 1));
    __m256i top_a, top_b, bottom_a, bottom_b;
    avx2_row_taps(base, off, load_a, load_b, pair_shuffle, top_a, top_b);
    avx2_row_taps(base + stride, off, load_a, load_b, pair_shuffle, bottom_a, bottom_b);

    // Horizontal weights as byte pairs (32 - ax, ax), one 64-bit group per pixel.
    __m256i wh = _mm256_or_si256(_mm256_slli_epi32(ax, 8), _mm256_sub_epi32(k32i, ax));
    wh = _mm256_or_si256(wh, _mm256_slli_epi32(wh, 16));
    const __m256i wh_a = _mm256_permutevar8x32_epi32(wh, _mm256_setr_epi32(0, 0, 1, 1, 2, 2, 3, 3));
    const __m256i wh_b = _mm256_permutevar8x32_epi32(wh, _mm256_setr_epi32(4, 4, 5, 5, 6, 6, 7, 7));
    const __m256i h0a = _mm256_maddubs_epi16(top_a, wh_a), h0b = _mm256_maddubs_epi16(top_b, wh_b);
    const __m256i h1a = _mm256_maddubs_epi16(bottom_a, wh_a);
    const __m256i h1b = _mm256_maddubs_epi16(bottom_b, wh_b);

    // Vertical weights as 16-bit pairs (32 - ay, ay), one 128-bit group per pixel.
    const __m256i wv = _mm256_or_si256(_mm256_slli_epi32(ay, 16), _mm256_sub_epi32(k32i, ay));
    const __m256i q0 = avx2_vertical<0>(h0a, h1a, wv), q1 = avx2_vertical<1>(h0a, h1a, wv);
    const __m256i q2 = avx2_vertical<4>(h0b, h1b, wv), q3 = avx2_vertical<5>(h0b, h1b, wv);
    // 16-bit [0 1 | 2 3] and [4 5 | 6 7], regrouped by halves so that the byte pack gives pixel
    // order 0..7, four bytes per pixel.
    const __m256i w03 = _mm256_packs_epi32(q0, q1), w47 = _mm256_packs_epi32(q2, q3);
    __m256i packed = _mm256_packus_epi16(_mm256_permute2x128_si256(w03, w47, 0x20),
                                         _mm256_permute2x128_si256(w03, w47, 0x31));
    if constexpr (C == 3) {
      packed = _mm256_shuffle_epi8(packed, drop_pad);
      packed = _mm256_permutevar8x32_epi32(packed, _mm256_setr_epi32(0, 1, 2, 4, 5, 6, 7, 7));
    }
    avx2_store_pixels<C>(out + std::ptrdiff_t(i) * C, packed);
    // The other lanes (border or image edge): the portable path.
    for (unsigned rest = 0xFFu & ~unsigned(inside_bits); rest != 0; rest &= rest - 1) {
      const int at = i + __builtin_ctz(rest);
      sample_span<C>(src, xs, ys, at, at + 1, border, out);
    }
  }
  sample_span<C>(src, xs, ys, i, n, border, out);
}

#undef FISHPROJ_AVX2

#endif  // FISHPROJ_HAVE_AVX2_SAMPLER

}  // namespace fishproj::detail
