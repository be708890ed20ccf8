// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The AVX-512 (F, BW, VBMI) path of the 8-bit bilinear sampler for 3- and 4-channel images:
/// sixteen output pixels per step, with the integer weights of sample_avx2.hpp (the vertical ones
/// scaled by 64, which moves the rounded result to a byte boundary; bit-identical to the portable
/// bilinear_u8()). Chosen at run time like the AVX2 path. The points come from two
/// arrays (Avx512Points) or, in the fused warp, from a row's cubics evaluated in the sampler
/// (Avx512Cubics). Steps are software-pipelined: the points of a step are computed two steps,
/// and its gather offsets one step, before its gathers issue; rows sampled together
/// (sample_rows_u8_avx512()) prefetch the input two rows ahead. In the fused warp of a pinhole
/// crop of a DS input the points come from the row's rays instead (Avx512DsRays).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "fishproj/warp/detail/cubic_rows.hpp"
#include "fishproj/warp/detail/ray_rows.hpp"
#include "fishproj/warp/detail/sample.hpp"

namespace fishproj::detail {

#if FISHPROJ_HAVE_AVX512_SAMPLER

FISHPROJ_AVX512_BEGIN

/// A 64-byte table of elements V: element k is f(k).
template <class V, class F>
constexpr std::array<V, 64 / sizeof(V)> avx512_table(F f) {
  std::array<V, 64 / sizeof(V)> t{};
  for (std::size_t k = 0; k < t.size(); ++k) t[k] = V(f(int(k)));
  return t;
}

/// 32-bit lane indices: lane k gets a + (k / b) * step (groups of b equal indices).
constexpr std::array<std::int32_t, 16> avx512_lanes(int a, int b, int step) {
  return avx512_table<std::int32_t>([=](int k) { return a + (k / b) * step; });
}

/// The AVX-512 sampler's constant tables for C channels, built at compile time.
template <int C>
struct Avx512Tables {
  // Weights, a = 0 .. 31: horizontal byte pairs (32 - a, a) twice, vertical 16-bit pairs
  // 64 (32 - a, a) (the factor 64 puts the rounded result in the third byte of each sum).
  static constexpr auto weights_h_lo = avx512_table<std::int32_t>(
      [](int a) { return std::int32_t(std::uint32_t((a << 8) | (32 - a)) * 0x10001u); });
  static constexpr auto weights_h_hi = avx512_table<std::int32_t>(
      [](int a) { return std::int32_t(std::uint32_t(((a + 16) << 8) | (16 - a)) * 0x10001u); });
  static constexpr auto weights_v_lo = avx512_table<std::int32_t>(
      [](int a) { return std::int32_t((std::uint32_t(a) << 22) | (std::uint32_t(32 - a) << 6)); });
  static constexpr auto weights_v_hi = avx512_table<std::int32_t>([](int a) {
    return std::int32_t((std::uint32_t(a + 16) << 22) | (std::uint32_t(16 - a) << 6));
  });
  /// Within each 8-byte tap pair, the two taps interleaved per channel (padding zeroed).
  static constexpr auto pair_shuffle = avx512_table<std::int8_t>([](int k) {
    const int in_pair = k % 8, c = in_pair / 2, tap = in_pair % 2;
    return c < C ? (k / 8) % 2 * 8 + tap * C + c : -1;
  });
  /// Output byte k (pixel p = k / C, channel c = k % C) from the two vertical blends of p's half
  /// (pixels 0 .. 7 or 8 .. 15): the even pixels' sums in the first, the odd ones' in the
  /// second (index + 64), pixel 2 m's channel c in 32-bit lane 4 m + c, its value in byte 2.
  static constexpr auto out_pick = avx512_table<std::int8_t>([](int k) {
    const int p = k / C, c = k % C, q = p % 8;
    return p < 16 ? ((q / 2) * 4 + c) * 4 + 2 + 64 * (q % 2) : 0;
  });
  /// Output byte k of a 16-pixel store belongs to pixel k / C (a lane mask widened to bytes).
  static constexpr auto lane_to_bytes =
      avx512_table<std::int8_t>([](int k) { return k < 16 * C ? (k / C) * 4 : 0; });
  /// Byte k of sixteen pixels is channel k % C.
  static constexpr auto channel_of_byte = avx512_table<std::int8_t>([](int k) { return k % C; });
  static constexpr auto dup_a = avx512_lanes(0, 2, 1), dup_b = avx512_lanes(8, 2, 1);
  static constexpr auto wv_a0 = avx512_lanes(0, 4, 2), wv_a1 = avx512_lanes(1, 4, 2);
  static constexpr auto wv_b0 = avx512_lanes(8, 4, 2), wv_b1 = avx512_lanes(9, 4, 2);
};

/// A constant table as a vector.
template <class V, std::size_t N>
FISHPROJ_AVX512 inline __m512i avx512_load(const std::array<V, N>& table) {
  static_assert(sizeof(V) * N == 64, "a table fills one vector");
  return _mm512_loadu_si512(table.data());
}

/// The 8 bytes at row + offset for the lanes in `load` (zero elsewhere, not read), interleaved
/// per channel by `shuffle`.
/// (Without optimisation GCC's gather is a macro that passes the __mmask8 on as a char, which
/// -Wsign-conversion would report in the consumer's code.)
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wsign-conversion"
#endif
FISHPROJ_AVX512 inline __m512i avx512_taps(const std::uint8_t* row, __m256i offset, __mmask8 load,
                                           __m512i shuffle) {
  return _mm512_shuffle_epi8(
      _mm512_mask_i32gather_epi64(_mm512_setzero_si512(), load, offset, row, 1), shuffle);
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

/// The vertical blend of the pixels in the low (odd = false) or high 64 bits of each 128-bit
/// lane, rounded, in byte 2 of each 32-bit lane (upper byte zero); `w` holds 64 (32 - ay, ay)
/// per 32-bit lane, arranged to match. (64 s + 2^15) >> 16 is (s + 512) >> 10 exactly, and the
/// sums stay below 2^24.
FISHPROJ_AVX512 inline __m512i avx512_vertical(__m512i top, __m512i bottom, bool odd, __m512i w) {
  const __m512i mixed =
      odd ? _mm512_unpackhi_epi16(top, bottom) : _mm512_unpacklo_epi16(top, bottom);
  return _mm512_add_epi32(_mm512_madd_epi16(mixed, w), _mm512_set1_epi32(1 << 15));
}

/// Crop coordinates read from two arrays (the remap of a map, or a mapped row).
struct Avx512Points {
  const float* x;
  const float* y;
  /// Lanes `m` of points [i, i + 16) into X, Y (zero elsewhere).
  FISHPROJ_AVX512 void operator()(int i, __mmask16 m, __m512& X, __m512& Y) const {
    X = _mm512_maskz_loadu_ps(m, x + i);
    Y = _mm512_maskz_loadu_ps(m, y + i);
  }
};

/// Crop coordinates computed from a row's cubics, as eval_cubics_avx512() computes them.
struct Avx512Cubics {
  RowCubics row;

  /// \pre i is a multiple of 16.
  FISHPROJ_AVX512 void operator()(int i, __mmask16, __m512& X, __m512& Y) const {
    const int tile = row.tile[i / 16];
    // The shift of eval_cubics() with du = 0.
    avx512_tile_cubics(row.coefficients + tile, row.stride, i, 0.f - float(row.node[tile]), X, Y);
  }
};

/// The tap offsets of the previous crop row, per 16-pixel step, for
/// Avx512Sampler::prefetch_below().
class Avx512RowMemory {
 public:
  explicit Avx512RowMemory(int width) : offsets_(std::size_t(std::max(width, 0) + 15) / 16 * 16) {}
  /// The offsets of the step at pixel i (a multiple of 16).
  std::int32_t* step(int i) { return offsets_.data() + i; }
  /// False until a row has been recorded.
  bool filled = false;

 private:
  std::vector<std::int32_t> offsets_;
};

/// The AVX-512 sampler of one image: its constants, and one step of sixteen pixels.
template <int C>
class Avx512Sampler {
 public:
  static_assert(C == 3 || C == 4, "the AVX-512 sampler handles 3 and 4 channels");

  /// \pre src is a checked image of C channels.
  FISHPROJ_AVX512 Avx512Sampler(const ImageView<const std::uint8_t>& src,
                                const std::uint8_t* border)
      : src_(src), border_(border) {
    using Tables = Avx512Tables<C>;
    max_x0_ = _mm512_set1_epi32(simd_max_x0<C>(src));
    max_y0_ = _mm512_set1_epi32(src.height - 2);
    stride_v_ = _mm512_set1_epi32(int(src.stride));
    width_v_ = _mm512_set1_epi32(src.width);
    height_v_ = _mm512_set1_epi32(src.height);
    th_lo_ = avx512_load(Tables::weights_h_lo);
    th_hi_ = avx512_load(Tables::weights_h_hi);
    tv_lo_ = avx512_load(Tables::weights_v_lo);
    tv_hi_ = avx512_load(Tables::weights_v_hi);
    pair_shuffle_ = avx512_load(Tables::pair_shuffle);
    out_pick_ = avx512_load(Tables::out_pick);
    lane_to_bytes_ = avx512_load(Tables::lane_to_bytes);
    dup_a_ = avx512_load(Tables::dup_a);
    dup_b_ = avx512_load(Tables::dup_b);
    wv_a0_ = avx512_load(Tables::wv_a0);
    wv_a1_ = avx512_load(Tables::wv_a1);
    wv_b0_ = avx512_load(Tables::wv_b0);
    wv_b1_ = avx512_load(Tables::wv_b1);
    // Sixteen border pixels, for the lanes outside the image.
    std::uint32_t border_word = 0;
    for (int c = 0; c < C; ++c) border_word |= std::uint32_t(border[c]) << (8 * c);
    border_pixels_ = _mm512_permutexvar_epi8(avx512_load(Tables::channel_of_byte),
                                             _mm512_set1_epi32(int(border_word)));
    // Too small an image: every lane counts as outside the SIMD bounds (and goes portable).
    fits_ = simd_sampler_fits<C>(src) ? 0xFFFF : 0;
  }

  /// One step's points converted into what its loads need.
  struct Step {
    __m512 xf, yf;        ///< the points (for the lanes on the image edge)
    __m512i off, ax, ay;  ///< byte offsets of the top-left taps, 5-bit fractions
    __mmask16 active, inside, outside;
  };

  /// The step of output pixels [0, lanes) at the points (xf, yf); lanes is 16 when kFull.
  /// Prepared one step before its loads are issued: a gather waits for its offsets, and
  /// computing them a step ahead keeps that wait off the critical path.
  template <bool kFull>
  FISHPROJ_AVX512 __attribute__((always_inline)) inline Step prepare(__m512 xf, __m512 yf,
                                                                     int lanes) const {
    Step s;
    s.xf = xf;
    s.yf = yf;
    s.active = kFull ? 0xFFFF : __mmask16((1u << lanes) - 1);
    // No clamp needed: an out-of-range or NaN product converts to INT_MIN, which fails the
    // inside test (and its lane is then not loaded).
    const __m512 k32 = _mm512_set1_ps(32.f);
    const __m512i X = _mm512_cvtps_epi32(_mm512_mul_ps(xf, k32));
    const __m512i Y = _mm512_cvtps_epi32(_mm512_mul_ps(yf, k32));
    const __m512i x0 = _mm512_srai_epi32(X, 5), y0 = _mm512_srai_epi32(Y, 5);
    // Lanes whose 2x2 neighbourhood (and 8-byte loads) lie inside the image.
    s.inside = fits_ & s.active & _mm512_cmple_epu32_mask(x0, max_x0_) &
               _mm512_cmple_epu32_mask(y0, max_y0_);
    s.outside = 0;
    if (s.inside != s.active) {
      // No tap of the pixel inside the image (the portable path's border case, NaN included):
      // x0 < -1, x0 >= width, y0 < -1 or y0 >= height.
      const __m512i minus_one = _mm512_set1_epi32(-1);
      s.outside = s.active &
                  (_mm512_cmplt_epi32_mask(x0, minus_one) | _mm512_cmpge_epi32_mask(x0, width_v_) |
                   _mm512_cmplt_epi32_mask(y0, minus_one) | _mm512_cmpge_epi32_mask(y0, height_v_));
    }
    const __m512i mask31 = _mm512_set1_epi32(31);
    s.ax = _mm512_and_si512(X, mask31);
    s.ay = _mm512_and_si512(Y, mask31);
    const __m512i x0_bytes =
        C == 4 ? _mm512_slli_epi32(x0, 2) : _mm512_add_epi32(x0, _mm512_slli_epi32(x0, 1));
    s.off = _mm512_add_epi32(_mm512_mullo_epi32(y0, stride_v_), x0_bytes);
    return s;
  }

  /// Loads, blends and stores the pixels of a prepared step (prepare<kFull>()) into out.
  template <bool kFull>
  FISHPROJ_AVX512 __attribute__((always_inline)) inline void finish(const Step& s,
                                                                    std::uint8_t* out) const {
    const __mmask64 full_store = C == 4 ? ~__mmask64(0) : (__mmask64(1) << 48) - 1;
    const __mmask64 store_mask = kFull ? full_store : full_store & bytes_of_lanes(s.active);
    if (s.outside == s.active) {
      _mm512_mask_storeu_epi8(out, store_mask, border_pixels_);
      return;
    }
    const __m256i off_a = _mm512_castsi512_si256(s.off);
    const __m256i off_b = _mm512_extracti64x4_epi64(s.off, 1);
    // Tap pairs, pixels 0..7 (a) and 8..15 (b), two per 128-bit lane; only inside lanes load.
    const std::uint8_t* base = src_.data;
    const std::uint8_t* below = base + src_.stride;
    const __mmask8 in_a = __mmask8(s.inside), in_b = __mmask8(s.inside >> 8);
    const __m512i top_a = avx512_taps(base, off_a, in_a, pair_shuffle_);
    const __m512i top_b = avx512_taps(base, off_b, in_b, pair_shuffle_);
    const __m512i bottom_a = avx512_taps(below, off_a, in_a, pair_shuffle_);
    const __m512i bottom_b = avx512_taps(below, off_b, in_b, pair_shuffle_);

    const __m512i wh = _mm512_permutex2var_epi32(th_lo_, s.ax, th_hi_);
    const __m512i wh_a = _mm512_permutexvar_epi32(dup_a_, wh);
    const __m512i wh_b = _mm512_permutexvar_epi32(dup_b_, wh);
    const __m512i h0a = _mm512_maddubs_epi16(top_a, wh_a), h0b = _mm512_maddubs_epi16(top_b, wh_b);
    const __m512i h1a = _mm512_maddubs_epi16(bottom_a, wh_a);
    const __m512i h1b = _mm512_maddubs_epi16(bottom_b, wh_b);

    const __m512i wv = _mm512_permutex2var_epi32(tv_lo_, s.ay, tv_hi_);
    // Even pixels of a (0 2 4 6), odd (1 3 5 7), and the same for b (8 .. 15).
    const __m512i qa0 = avx512_vertical(h0a, h1a, false, _mm512_permutexvar_epi32(wv_a0_, wv));
    const __m512i qa1 = avx512_vertical(h0a, h1a, true, _mm512_permutexvar_epi32(wv_a1_, wv));
    const __m512i qb0 = avx512_vertical(h0b, h1b, false, _mm512_permutexvar_epi32(wv_b0_, wv));
    const __m512i qb1 = avx512_vertical(h0b, h1b, true, _mm512_permutexvar_epi32(wv_b1_, wv));
    // Pixels 0 .. 7 from qa0, qa1 and 8 .. 15 from qb0, qb1.
    const __mmask64 second_half = ~__mmask64(0) << (8 * C);
    __m512i pixels =
        _mm512_mask_mov_epi8(_mm512_permutex2var_epi8(qa0, out_pick_, qa1), second_half,
                             _mm512_permutex2var_epi8(qb0, out_pick_, qb1));
    if (s.outside != 0)
      pixels = _mm512_mask_blend_epi8(bytes_of_lanes(s.outside), pixels, border_pixels_);
    _mm512_mask_storeu_epi8(out, store_mask, pixels);
    // Lanes on the image edge (some taps inside, some outside): the portable path.
    const unsigned edge = s.active & ~unsigned(s.inside | s.outside);
    if (edge != 0) {
      alignas(64) float xs[16], ys[16];
      _mm512_store_ps(xs, s.xf);
      _mm512_store_ps(ys, s.yf);
      for (unsigned e = edge; e != 0; e &= e - 1) {
        const int lane = __builtin_ctz(e);
        sample_span<C>(src_, xs, ys, lane, lane + 1, border_, out);
      }
    }
  }

  /// \brief Prefetches the cache lines that the taps of step s (at pixel i) will reach two crop
  /// rows further down, extrapolated from the same step one row up, whose offsets `memory`
  /// holds (and then holds s's): a zoomed-out crop reads its input rows from beyond L2, and the
  /// hardware prefetchers miss these scattered taps. Null memory: no prefetching.
  FISHPROJ_AVX512 __attribute__((always_inline)) inline void prefetch_below(const Step& s,
                                                                            Avx512RowMemory* memory,
                                                                            int i) const {
    if (memory == nullptr) return;
    std::int32_t* previous = memory->step(i);
    const __m512i above = _mm512_loadu_si512(previous);
    _mm512_storeu_si512(previous, s.off);
    if (!memory->filled) return;
    // off + 2 (off - above), lanes 0, 4, 8 and 12 (about a cache line apart when zoomed out).
    const __m512i ahead = _mm512_sub_epi32(_mm512_add_epi32(s.off, _mm512_slli_epi32(s.off, 1)),
                                           _mm512_slli_epi32(above, 1));
    alignas(64) std::int32_t at[16];
    _mm512_store_si512(at, ahead);
    // Integer arithmetic: the lanes outside the image give arbitrary addresses, harmless to a
    // prefetch.
    const std::uintptr_t top = reinterpret_cast<std::uintptr_t>(src_.data);
    const std::uintptr_t bottom = top + std::uintptr_t(src_.stride);
    for (int lane = 0; lane < 16; lane += 4) {
      const std::uintptr_t o = std::uintptr_t(std::intptr_t(at[lane]));
      _mm_prefetch(reinterpret_cast<const char*>(top + o), _MM_HINT_T0);
      _mm_prefetch(reinterpret_cast<const char*>(bottom + o), _MM_HINT_T0);
    }
  }

  /// prefetch_below() and finish() of the step at pixel i of the row at out.
  template <bool kFull>
  FISHPROJ_AVX512 __attribute__((always_inline)) inline void complete(const Step& s,
                                                                      Avx512RowMemory* memory,
                                                                      int i,
                                                                      std::uint8_t* out) const {
    prefetch_below(s, memory, i);
    finish<kFull>(s, out + std::ptrdiff_t(i) * C);
  }

 private:
  /// The output bytes of the pixels (lanes) in m.
  FISHPROJ_AVX512 __mmask64 bytes_of_lanes(__mmask16 m) const {
    return _mm512_movepi8_mask(
        _mm512_permutexvar_epi8(lane_to_bytes_, _mm512_maskz_mov_epi32(m, _mm512_set1_epi32(-1))));
  }

  ImageView<const std::uint8_t> src_;
  const std::uint8_t* border_;
  __m512i max_x0_, max_y0_, stride_v_, width_v_, height_v_;
  __m512i th_lo_, th_hi_, tv_lo_, tv_hi_;
  __m512i pair_shuffle_, out_pick_, lane_to_bytes_, dup_a_, dup_b_;
  __m512i wv_a0_, wv_a1_, wv_b0_, wv_b1_, border_pixels_;
  __mmask16 fits_;
};

/// Samples pixels [0, n) of a row with `sampler`, at the points `points` gives, as
/// sample_span<C>() would, sixteen at a time; `memory` (null: no prefetching) holds the previous
/// row's tap offsets and receives this row's.
template <int C, class Points>
FISHPROJ_AVX512 __attribute__((always_inline)) inline void sample_points_with(
    const Avx512Sampler<C>& sampler, const Points& points, int n, std::uint8_t* out,
    Avx512RowMemory* memory = nullptr) {
  if (n <= 0) return;
  const auto lanes = [n](int i) { return __mmask16(n - i >= 16 ? 0xFFFFu : (1u << (n - i)) - 1); };
  __m512 x, y;
  points(0, lanes(0), x, y);
  if (n == 16) {
    sampler.template complete<true>(sampler.template prepare<true>(x, y, 16), memory, 0, out);
  } else if (n < 16) {
    sampler.template complete<false>(sampler.template prepare<false>(x, y, n), memory, 0, out);
  } else {
    // Three steps in flight: the points of step i + 2 are computed, step i + 1 is prepared,
    // and step i loads and blends, so that each step's arithmetic overlaps earlier steps'
    // loads (measured: gathers whose offsets are computed right before them stall the loop).
    auto current = sampler.template prepare<true>(x, y, 16);
    points(16, lanes(16), x, y);
    int i = 0;
    for (; i + 32 < n; i += 16) {
      const auto next = sampler.template prepare<true>(x, y, 16);
      points(i + 32, lanes(i + 32), x, y);
      sampler.template complete<true>(current, memory, i, out);
      current = next;
    }
    // current is step i (full); (x, y) are the points of the last step, i + 16.
    if (n - i == 32) {
      const auto last = sampler.template prepare<true>(x, y, 16);
      sampler.template complete<true>(current, memory, i, out);
      sampler.template complete<true>(last, memory, i + 16, out);
    } else {
      const auto last = sampler.template prepare<false>(x, y, n - i - 16);
      sampler.template complete<true>(current, memory, i, out);
      sampler.template complete<false>(last, memory, i + 16, out);
    }
  }
  if (memory != nullptr) memory->filled = true;
}

/// \brief Samples every row v of dst (dst.width pixels) with one sampler at the points of
/// rows(v) (a RowPoints), prefetching each row's input two rows ahead.
/// \pre C is 3 or 4; src and dst are checked images of C channels.
template <int C, class Rows>
FISHPROJ_AVX512 void sample_rows_u8_avx512(const ImageView<const std::uint8_t>& src,
                                           const Rows& rows, const std::uint8_t* border,
                                           const ImageView<std::uint8_t>& dst) {
  const Avx512Sampler<C> sampler(src, border);
  Avx512RowMemory memory(dst.width);
  for (int v = 0; v < dst.height; ++v) {
    const RowPoints row = rows(v);
    if (row.cubics.coefficients != nullptr) {
      sample_points_with(sampler, Avx512Cubics{row.cubics}, dst.width, dst.row(v), &memory);
    } else if (row.rays != nullptr) {
      sample_points_with(sampler, Avx512DsRays{*row.rays}, dst.width, dst.row(v), &memory);
    } else {
      sample_points_with(sampler, Avx512Points{row.x, row.y}, dst.width, dst.row(v), &memory);
    }
  }
}

/// Samples pixels [0, n) of a row as sample_span<C>() would, sixteen at a time.
template <int C>
FISHPROJ_AVX512 void sample_span_u8_avx512(const ImageView<const std::uint8_t>& src,
                                           const float* xs, const float* ys, int n,
                                           const std::uint8_t* border, std::uint8_t* out) {
  sample_points_with(Avx512Sampler<C>(src, border), Avx512Points{xs, ys}, n, out);
}

FISHPROJ_AVX512_END

#endif  // FISHPROJ_HAVE_AVX512_SAMPLER

}  // namespace fishproj::detail
