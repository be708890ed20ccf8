// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// sample_row(): one row of bilinear samples through the fastest sampler this CPU runs (all
/// give the same values).
#pragma once

#include <cstddef>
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

/// \brief Samples every row v of dst at the points rows(v) gives (a RowPoints) where the path
/// can: the AVX-512 one, 8-bit 3- and 4-channel images. False, with nothing written and rows
/// not called, for the other paths.
template <class E, class Rows>
bool sample_rows(const ImageView<const E>& src, const Rows& rows, const E* border,
                 const ImageView<E>& dst, SamplerPath path) {
#if FISHPROJ_HAVE_AVX512_SAMPLER
  if constexpr (std::is_same_v<E, std::uint8_t>) {
    if (path == SamplerPath::kAvx512 && (src.channels == 3 || src.channels == 4)) {
      if (src.channels == 3) {
        sample_rows_u8_avx512<3>(src, rows, border, dst);
      } else {
        sample_rows_u8_avx512<4>(src, rows, border, dst);
      }
      return true;
    }
  }
#endif
  (void)src, (void)rows, (void)border, (void)dst, (void)path;
  return false;
}

/// As sample_rows(), at the points of mapper.row_cubics(v) or mapper.row_rays(v), evaluated
/// inside the sampler, where the mapper has them, else at those of mapper.row(v, x, y) (x, y:
/// dst.width floats each).
template <class E, class Mapper>
bool sample_mapped_rows(const ImageView<const E>& src, const Mapper& mapper, float* x, float* y,
                        const E* border, const ImageView<E>& dst, SamplerPath path) {
  return sample_rows(
      src,
      [&](int v) {
        RowPoints row{mapper.row_cubics(v), x, y, nullptr};
        if (row.cubics.coefficients == nullptr) {
          row.rays = mapper.row_rays(v);
          if (row.rays == nullptr) mapper.row(v, x, y, nullptr);
        }
        return row;
      },
      border, dst, path);
}

/// As sample_rows(), for the points of a map: row v at x + v * dst.width and y + v * dst.width.
template <class E>
bool sample_map_rows(const ImageView<const E>& src, const float* x, const float* y, const E* border,
                     const ImageView<E>& dst, SamplerPath path) {
  return sample_rows(
      src,
      [&](int v) {
        const std::ptrdiff_t at = std::ptrdiff_t(v) * dst.width;
        return RowPoints{RowCubics{}, x + at, y + at, nullptr};
      },
      border, dst, path);
}

}  // namespace fishproj::detail
