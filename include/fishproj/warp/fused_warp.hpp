// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The fused warp: samples the input image straight into a crop, row by row, without a map.
///
/// For each crop row the mapping (exact on a coarse grid, interpolated inside the tiles where
/// that is accurate, see MapOptions) is written into a row buffer and sampled at once; with the
/// AVX-512 sampler, rows made only of interpolated tiles skip the buffer: their cubics are
/// evaluated inside the sampler, 16 pixels at a time, with the arithmetic the mapped rows use
/// (and so are the rays of a zoomed-out pinhole crop of a DS input, see MapMode).
/// Either way the result equals make_warp_map() + remap() pixel for pixel while the geometry
/// costs a small share of the time.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <vector>

#include "fishproj/warp/crop_camera.hpp"
#include "fishproj/warp/image_view.hpp"
#include "fishproj/warp/warp_map.hpp"

namespace fishproj {

/// Anti-aliasing for crops that zoom out (more than one input pixel per crop pixel).
enum class AntiAlias {
  kNone,  ///< one bilinear sample per crop pixel
  /// k x k bilinear samples per crop pixel, averaged, with k = ceil(scale) limited to
  /// [1, WarpOptions::max_supersample], where scale = input pixels per crop pixel at the crop
  /// centre (sqrt |det J|).
  kSupersample,
  /// Sample pyramid level l = floor(log2(scale)) (limited to the levels at hand): a 2^l-times
  /// box-filtered input, as MeTRAbs does.
  kPyramid,
};

/// Options of warp_crop().
struct WarpOptions {
  MapOptions map;
  SampleOptions sample;
  AntiAlias anti_alias = AntiAlias::kNone;
  int max_supersample = 4;     ///< kSupersample: the largest k (>= 1)
  int max_pyramid_levels = 6;  ///< kPyramid from a plain image: levels built at most
};

/// \brief Warps `src`, seen by `input` (any model or AnyCamera), into `dst`, of the crop's size
/// and src's channel count: dst(u, v) = src at the input point of crop pixel (u, v), bilinear,
/// SampleOptions::border outside the image and where the models are invalid.
///
/// With AntiAlias::kNone the result equals remap(src, make_warp_map(crop, input, ...), dst)
/// for the same MapOptions. AntiAlias::kPyramid builds the pyramid level it needs from src on
/// each call, of the part of src the crop samples only (the result equals that of a pyramid of
/// the whole image); pass an ImagePyramid to reuse the levels across many crops of one image.
/// \throws std::invalid_argument for an unusable view (check_image()), a crop size < 1, a dst
/// that is not crop-sized or whose channel count differs from src's, or bad options.
template <class E, class T, class InputCamera>
void warp_crop(const ImageView<const detail::Same<E>>& src, const CropCamera<T>& crop,
               const InputCamera& input, const ImageView<E>& dst, const WarpOptions& options = {});

/// As above, sampling from the pyramid level that AntiAlias::kPyramid picks (level 0 with
/// the other modes).
template <class E, class T, class InputCamera>
void warp_crop(const ImagePyramid<E>& pyramid, const CropCamera<T>& crop, const InputCamera& input,
               const ImageView<E>& dst, const WarpOptions& options = {});

/// As above, into a new crop-sized image with src's channels.
template <class S, class T, class InputCamera>
Image<std::remove_const_t<S>> warp_crop(const ImageView<S>& src, const CropCamera<T>& crop,
                                        const InputCamera& input, const WarpOptions& options = {}) {
  detail::check_crop_size(crop, "warp_crop");
  check_image(src, "warp_crop source image");
  Image<std::remove_const_t<S>> out(crop.width, crop.height, src.channels);
  warp_crop(src, crop, input, out.view(), options);
  return out;
}

// ---------------------------------------------------------------------------------------------

namespace detail {

/// The pyramid level for a mapping scale (input pixels per crop pixel).
inline int pyramid_level_for(double scale, int levels) {
  if (!(scale > 1.0)) return 0;
  return std::clamp(int(std::floor(std::log2(scale))), 0, levels - 1);
}

/// The supersampling factor for a mapping scale.
inline int supersample_for(double scale, int max_k) {
  if (!(scale > 1.0)) return 1;
  return std::clamp(int(std::ceil(scale - 1e-9)), 1, max_k);
}

/// The part of a width x height image that a crop samples at pyramid `level`: {x0, y0, x1, y1}
/// (level-0 pixels, x1 and y1 exclusive), every mapped point with the taps of its bilinear
/// sample at that level (2^(level + 1) pixels around it), x0 and y0 multiples of 2^level so that
/// the level's pixels are those of a pyramid of the whole image.
template <class Mapper>
std::array<int, 4> sampled_region(const Mapper& mapper, int width, int height, int level) {
  const int step = 1 << level, margin = 2 * step;
  std::vector<float> x(std::size_t(mapper.width())), y(std::size_t(mapper.width()));
  float lo_x = float(width), lo_y = float(height), hi_x = -1.0f, hi_y = -1.0f;
  for (int v = 0; v < mapper.height(); ++v) {
    mapper.row(v, x.data(), y.data(), nullptr);
    for (std::size_t u = 0; u < x.size(); ++u) {
      // Points (and the invalid marker) farther than the margin outside sample only border.
      if (!(x[u] > -float(margin) && x[u] < float(width + margin) && y[u] > -float(margin) &&
            y[u] < float(height + margin)))
        continue;
      lo_x = std::min(lo_x, x[u]);
      hi_x = std::max(hi_x, x[u]);
      lo_y = std::min(lo_y, y[u]);
      hi_y = std::max(hi_y, y[u]);
    }
  }
  // Nothing inside: a corner of the image stands in (every point samples the border).
  const std::array<int, 4> corner{0, 0, std::min(width, step), std::min(height, step)};
  if (hi_x < lo_x || hi_y < lo_y) return corner;
  const auto down = [&](float v) {
    return std::max(0, (int(std::floor(v)) - margin) / step * step);
  };
  const int x0 = down(lo_x), y0 = down(lo_y);
  const int x1 = std::min(width, int(std::ceil(hi_x)) + margin + 1);
  const int y1 = std::min(height, int(std::ceil(hi_y)) + margin + 1);
  if (x1 <= x0 || y1 <= y0) return corner;
  return {x0, y0, x1, y1};
}

/// A pyramid level to sample and where its pixel (0, 0) starts in level-0 pixels (a multiple
/// of 2^level: the level was built from a part of the image).
template <class E>
struct LevelSource {
  ImageView<const E> view;
  int x0 = 0, y0 = 0;
};

template <class E, class Mapper>
void fused_rows(const Mapper& mapper, const LevelSource<E>& source, int level,
                const ImageView<E>& dst, const WarpOptions& options) {
  using T = typename Mapper::T;
  const ImageView<const E>& src = source.view;
  const int width = mapper.width();
  const std::array<E, 4> border = border_elements<E>(options.sample);
  std::vector<float> x(static_cast<std::size_t>(width)), y(static_cast<std::size_t>(width));
  // Level-l coordinates: (x + 0.5) / 2^l - 0.5, less the level image's origin (whole level
  // pixels: the subtraction is exact, so a part's samples equal the whole pyramid's); the
  // invalid marker stays far outside.
  const float level_scale = 1.0f / float(1 << level), level_shift = 0.5f * level_scale - 0.5f;
  const float origin_x = float(source.x0 >> level), origin_y = float(source.y0 >> level);
  const auto to_level = [&] {
    if (level == 0) return;
    for (std::size_t u = 0; u < x.size(); ++u) {
      x[u] = (x[u] * level_scale + level_shift) - origin_x;
      y[u] = (y[u] * level_scale + level_shift) - origin_y;
    }
  };
  int k = 1;
  if (options.anti_alias == AntiAlias::kSupersample) {
    k = supersample_for(double(mapper.scale_at_center()), options.max_supersample);
  }
  if (k == 1) {
    const SamplerPath path = sampler_path<E>(src.channels, options.sample.simd);
    // At level 0, rows of cubics are evaluated inside the sampler where it can.
    if (level == 0 &&
        sample_mapped_rows(src, mapper, x.data(), y.data(), border.data(), dst, path)) {
      return;
    }
    for (int v = 0; v < mapper.height(); ++v) {
      mapper.row(v, x.data(), y.data(), nullptr);
      to_level();
      sample_row(src, x.data(), y.data(), width, border.data(), dst.row(v), path);
    }
    return;
  }
  with_channels(src.channels, [&](auto channels) {
    constexpr int C = channels();
    std::vector<SampleSum<E>> acc(std::size_t(width) * C);
    for (int v = 0; v < mapper.height(); ++v) {
      std::fill(acc.begin(), acc.end(), SampleSum<E>(0));
      for (int sv = 0; sv < k; ++sv) {
        for (int su = 0; su < k; ++su) {
          // Sub-sample centres of a k x k split of the pixel [u - 0.5, u + 0.5].
          const T du = (T(su) + T(0.5)) / T(k) - T(0.5), dv = (T(sv) + T(0.5)) / T(k) - T(0.5);
          mapper.row(v, x.data(), y.data(), nullptr, du, dv);
          to_level();
          accumulate_span<C>(src, x.data(), y.data(), width, border.data(), acc.data());
        }
      }
      E* out = dst.row(v);
      for (std::size_t i = 0; i < acc.size(); ++i) out[i] = finish_sample<E>(acc[i], k * k);
    }
  });
}

template <class E, class T, class InputCamera, class Source>
void fused_warp(const Source& source, const CropCamera<T>& crop, const InputCamera& input,
                const ImageView<E>& dst, const WarpOptions& options) {
  if (options.max_supersample < 1 || options.max_pyramid_levels < 1) {
    throw std::invalid_argument(
        "fishproj: warp_crop: max_supersample and max_pyramid_levels "
        "must be >= 1");
  }
  const Eigen::Matrix<T, 3, 3> R_cam_crop = crop.R_crop_cam.transpose();
  visit_models(crop.camera, input, [&](const auto& out_model, const auto& in_model) {
    const GridMapper grid(out_model, R_cam_crop, in_model, crop.width, crop.height, options.map);
    // From here on nothing depends on the models: compiled once, not once per model pair.
    const GridCore<T>& mapper = grid;
    if (options.anti_alias != AntiAlias::kPyramid) {
      fused_rows(mapper, source(0, mapper), 0, dst, options);
      return;
    }
    const int level =
        pyramid_level_for(double(mapper.scale_at_center()), options.max_pyramid_levels);
    fused_rows(mapper, source(level, mapper), level, dst, options);
  });
}

}  // namespace detail

template <class E, class T, class InputCamera>
void warp_crop(const ImageView<const detail::Same<E>>& src, const CropCamera<T>& crop,
               const InputCamera& input, const ImageView<E>& dst, const WarpOptions& options) {
  detail::check_crop_size(crop, "warp_crop");
  detail::check_warp_images(src, dst, crop.width, crop.height, "warp_crop");
  std::optional<ImagePyramid<E>> built;  // only for kPyramid
  detail::fused_warp(
      [&](int level, const auto& mapper) -> detail::LevelSource<E> {
        if (level == 0) return {src, 0, 0};
        const std::array<int, 4> roi = detail::sampled_region(mapper, src.width, src.height, level);
        const ImageView<const E> part(src.row(roi[1]) + std::ptrdiff_t(roi[0]) * src.channels,
                                      roi[2] - roi[0], roi[3] - roi[1], src.channels, src.stride);
        built.emplace(part, level + 1);
        return {built->level(level), roi[0], roi[1]};
      },
      crop, input, dst, options);
}

template <class E, class T, class InputCamera>
void warp_crop(const ImagePyramid<E>& pyramid, const CropCamera<T>& crop, const InputCamera& input,
               const ImageView<E>& dst, const WarpOptions& options) {
  detail::check_crop_size(crop, "warp_crop");
  detail::check_warp_images(pyramid.level(0), dst, crop.width, crop.height, "warp_crop");
  WarpOptions o = options;
  o.max_pyramid_levels = std::min(o.max_pyramid_levels, pyramid.levels());
  detail::fused_warp(
      [&](int level, const auto&) {
        return detail::LevelSource<E>{pyramid.level(level), 0, 0};
      },
      crop, input, dst, o);
}

}  // namespace fishproj
