// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Bilinear sampling of one image row at given input coordinates (the portable path).
///
/// 8-bit images follow cv::remap(INTER_LINEAR, BORDER_CONSTANT) bit for bit: the coordinate is
/// rounded to 1/32 pixel (round half to even, as cvRound), the weights are products of 5-bit
/// fractions (sum 1024), the result is rounded (+512, >> 10); taps outside the image take the
/// border value, and a point whose 2x2 neighbourhood lies entirely outside gets the border
/// value. Float images use the exact fractional weights instead.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "fishproj/warp/image_view.hpp"

#if defined(__SSE2__) || defined(_M_X64)
#include <emmintrin.h>
#endif

namespace fishproj::detail {

/// Accumulator of one channel: an 8-bit sample is an int scaled by 1024, a float sample a float.
template <class E>
using SampleSum = std::conditional_t<std::is_same_v<E, std::uint8_t>, std::int32_t, float>;

/// Nearest integer, ties to even (the default floating-point rounding mode, like cvRound).
inline int round_to_int(float v) {
#if defined(__SSE2__) || defined(_M_X64)
  return _mm_cvtss_si32(_mm_set_ss(v));
#else
  return int(std::lrint(v));
#endif
}

/// x limited to [lo, hi]; NaN gives lo (as _mm_max_ps(x, lo) does), so it lands outside.
inline float clamp_coordinate(float x, float lo, float hi) {
  x = x >= lo ? x : lo;
  return x <= hi ? x : hi;
}

/// The C elements of pixel (xi, yi) of src, or `border` where the pixel is outside the image.
template <int C, class E>
inline const E* pixel_or_border(const ImageView<const E>& src, int xi, int yi, const E* border) {
  return xi >= 0 && xi < src.width && yi >= 0 && yi < src.height ? src.row(yi) + xi * C : border;
}

/// The bilinear sample of an 8-bit image at (x, y), per channel scaled by 1024 (unrounded).
template <int C>
inline void bilinear_u8(const ImageView<const std::uint8_t>& src, float x, float y,
                        const std::uint8_t* border, std::int32_t* sum) {
  // Clamp first: far-away (and NaN) coordinates stay outside and the products fit an int.
  const int X = round_to_int(clamp_coordinate(x, -4.f, float(src.width) + 4.f) * 32.f);
  const int Y = round_to_int(clamp_coordinate(y, -4.f, float(src.height) + 4.f) * 32.f);
  const int x0 = X >> 5, y0 = Y >> 5;  // arithmetic shift: floor for negative values
  const int ax = X & 31, ay = Y & 31;
  if (x0 >= 0 && x0 + 1 < src.width && y0 >= 0 && y0 + 1 < src.height) {
    const std::uint8_t* p = src.row(y0) + x0 * C;
    const std::uint8_t* q = src.row(y0 + 1) + x0 * C;
    for (int c = 0; c < C; ++c) {
      const int h0 = p[c] * (32 - ax) + p[c + C] * ax;
      const int h1 = q[c] * (32 - ax) + q[c + C] * ax;
      sum[c] = h0 * (32 - ay) + h1 * ay;
    }
    return;
  }
  if (x0 >= src.width || x0 + 1 < 0 || y0 >= src.height || y0 + 1 < 0) {
    for (int c = 0; c < C; ++c) sum[c] = border[c] * 1024;
    return;
  }
  // Partly inside: each tap's pixel from the image or the border.
  const std::uint8_t* t00 = pixel_or_border<C>(src, x0, y0, border);
  const std::uint8_t* t10 = pixel_or_border<C>(src, x0 + 1, y0, border);
  const std::uint8_t* t01 = pixel_or_border<C>(src, x0, y0 + 1, border);
  const std::uint8_t* t11 = pixel_or_border<C>(src, x0 + 1, y0 + 1, border);
  for (int c = 0; c < C; ++c) {
    const int h0 = t00[c] * (32 - ax) + t10[c] * ax;
    const int h1 = t01[c] * (32 - ax) + t11[c] * ax;
    sum[c] = h0 * (32 - ay) + h1 * ay;
  }
}

/// The bilinear sample of a float image at (x, y) with exact fractional weights.
template <int C>
inline void bilinear_f32(const ImageView<const float>& src, float x, float y, const float* border,
                         float* sum) {
  using std::floor;
  // Outside [-1, size]: no tap inside (this also catches NaN and kInvalidCoordinate).
  if (!(x > -1.f && x < float(src.width) && y > -1.f && y < float(src.height))) {
    for (int c = 0; c < C; ++c) sum[c] = border[c];
    return;
  }
  const float xf = floor(x), yf = floor(y);
  const int x0 = int(xf), y0 = int(yf);
  const float fx = x - xf, fy = y - yf;
  const float* t00 = pixel_or_border<C>(src, x0, y0, border);
  const float* t10 = pixel_or_border<C>(src, x0 + 1, y0, border);
  const float* t01 = pixel_or_border<C>(src, x0, y0 + 1, border);
  const float* t11 = pixel_or_border<C>(src, x0 + 1, y0 + 1, border);
  for (int c = 0; c < C; ++c) {
    const float h0 = t00[c] + fx * (t10[c] - t00[c]);
    const float h1 = t01[c] + fx * (t11[c] - t01[c]);
    sum[c] = h0 + fy * (h1 - h0);
  }
}

/// One sample, unrounded, into sum[0 .. C).
template <int C, class E>
inline void bilinear(const ImageView<const E>& src, float x, float y, const E* border,
                     SampleSum<E>* sum) {
  if constexpr (std::is_same_v<E, std::uint8_t>) {
    bilinear_u8<C>(src, x, y, border, sum);
  } else {
    bilinear_f32<C>(src, x, y, border, sum);
  }
}

/// The output element of `count` accumulated samples: rounded mean for 8-bit, mean for float.
template <class E>
inline E finish_sample(SampleSum<E> sum, int count) {
  if constexpr (std::is_same_v<E, std::uint8_t>) {
    const std::int32_t scale = 1024 * count;
    return std::uint8_t((sum + scale / 2) / scale);
  } else {
    return count == 1 ? sum : sum / float(count);
  }
}

/// out[i * C + c] = sample at (x[i], y[i]), i in [begin, end): the portable path.
template <int C, class E>
void sample_span(const ImageView<const E>& src, const float* x, const float* y, int begin, int end,
                 const E* border, E* out) {
  for (int i = begin; i < end; ++i) {
    SampleSum<E> sum[std::size_t(C)];
    bilinear<C>(src, x[i], y[i], border, sum);
    for (int c = 0; c < C; ++c) out[i * C + c] = finish_sample<E>(sum[c], 1);
  }
}

/// acc[i * C + c] += unrounded sample at (x[i], y[i]) (supersampling).
template <int C, class E>
void accumulate_span(const ImageView<const E>& src, const float* x, const float* y, int n,
                     const E* border, SampleSum<E>* acc) {
  for (int i = 0; i < n; ++i) {
    SampleSum<E> sum[std::size_t(C)];
    bilinear<C>(src, x[i], y[i], border, sum);
    for (int c = 0; c < C; ++c) acc[i * C + c] += sum[c];
  }
}

/// The largest x0 whose 2x2 neighbourhood the SIMD samplers load with 8-byte loads from a row
/// of C-channel pixels: taps (x0, x0 + 1) plus 8 - 2C bytes beyond, so with C = 3 the last
/// column is left to the portable path and no load leaves the row.
template <int C>
int simd_max_x0(const ImageView<const std::uint8_t>& src) {
  return src.width - (C == 3 ? 3 : 2);
}

/// True when the SIMD samplers can run on src: 32-bit byte offsets reach every row, and some
/// 2x2 neighbourhood fits their loads (smaller images, where the bounds of simd_max_x0() or
/// height - 2 would be negative, go through the portable path).
template <int C>
bool simd_sampler_fits(const ImageView<const std::uint8_t>& src) {
  return src.stride * std::ptrdiff_t(src.height) < (std::ptrdiff_t(1) << 31) &&
         simd_max_x0<C>(src) >= 0 && src.height >= 2;
}

/// Calls f(std::integral_constant<int, C>) for the image's channel count (1, 3 or 4).
template <class F>
decltype(auto) with_channels(int channels, F&& f) {
  switch (channels) {
    case 1:
      return f(std::integral_constant<int, 1>());
    case 3:
      return f(std::integral_constant<int, 3>());
    default:
      return f(std::integral_constant<int, 4>());
  }
}

}  // namespace fishproj::detail
