// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// sample_row(): one row of bilinear samples through the fastest sampler this CPU runs (all
/// give the same values).
#pragma once

#include <cstdint>
#include <type_traits>

#include "fishproj/warp/detail/sample.hpp"
#include "fishproj/warp/detail/sample_avx2.hpp"
#include "fishproj/warp/detail/sample_avx512.hpp"

namespace fishproj::detail {

/// Which sampler sample_row() uses.
enum class SamplerPath { kPortable, kAvx2, kAvx512 };

/// The path sample_row() takes for an image of this element type and channel count.
template <class E>
SamplerPath sampler_path(int channels, bool allow_simd) {
  if (!std::is_same_v<E, std::uint8_t> || !allow_simd || (channels != 3 && channels != 4)) {
    return SamplerPath::kPortable;
  }
#if FISHPROJ_HAVE_AVX512_SAMPLER
  if (cpu_has_avx512_sampler()) return SamplerPath::kAvx512;
#endif
#if FISHPROJ_HAVE_AVX2_SAMPLER
  if (cpu_has_avx2()) return SamplerPath::kAvx2;
#endif
  return SamplerPath::kPortable;
}

/// out[i * C + c] = sample at (x[i], y[i]) for i in [0, n).
template <class E>
void sample_row(const ImageView<const E>& src, const float* x, const float* y, int n,
                const E* border, E* out, SamplerPath path) {
  if constexpr (std::is_same_v<E, std::uint8_t>) {
    switch (path) {
#if FISHPROJ_HAVE_AVX512_SAMPLER
      case SamplerPath::kAvx512:
        if (src.channels == 3) return sample_span_u8_avx512<3>(src, x, y, n, border, out);
        if (src.channels == 4) return sample_span_u8_avx512<4>(src, x, y, n, border, out);
        break;
#endif
#if FISHPROJ_HAVE_AVX2_SAMPLER
      case SamplerPath::kAvx2:
        if (src.channels == 3) return sample_span_u8_avx2<3>(src, x, y, n, border, out);
        if (src.channels == 4) return sample_span_u8_avx2<4>(src, x, y, n, border, out);
        break;
#endif
      default:
        break;
    }
  }
  with_channels(src.channels, [&](auto c) { sample_span<c()>(src, x, y, 0, n, border, out); });
}

/// out[i * C + c] = sample at the points of `row` (a RowCubics with coefficients) for i in
/// [0, n), computed inside the sampler, for the paths that can (the AVX-512 one, 8-bit 3- and
/// 4-channel images); false, with nothing written, for the others.
template <class E>
bool sample_row_cubics(const ImageView<const E>& src, const RowCubics& row, int n, const E* border,
                       E* out, SamplerPath path) {
#if FISHPROJ_HAVE_AVX512_SAMPLER
  if constexpr (std::is_same_v<E, std::uint8_t>) {
    if (path == SamplerPath::kAvx512 && row.coefficients != nullptr) {
      if (src.channels == 3) {
        sample_points_u8_avx512<3>(src, Avx512Cubics{row}, n, border, out);
        return true;
      }
      if (src.channels == 4) {
        sample_points_u8_avx512<4>(src, Avx512Cubics{row}, n, border, out);
        return true;
      }
    }
  }
#endif
  (void)src, (void)row, (void)n, (void)border, (void)out, (void)path;
  return false;
}

}  // namespace fishproj::detail
