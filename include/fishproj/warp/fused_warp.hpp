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
/// for the same MapOptions. AntiAlias::kPyramid builds the pyramid levels it needs from src
/// on each call; pass an ImagePyramid to reuse them across crops.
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

template <class E, class Mapper>
void fused_rows(const Mapper& mapper, const ImageView<const E>& src, int level,
                const ImageView<E>& dst, const WarpOptions& options) {
  using T = typename Mapper::T;
  const int width = mapper.width();
  const std::array<E, 4> border = border_elements<E>(options.sample);
  std::vector<float> x(static_cast<std::size_t>(width)), y(static_cast<std::size_t>(width));
  // Level-l coordinates: (x + 0.5) / 2^l - 0.5; the invalid marker stays far outside.
  const float level_scale = 1.0f / float(1 << level), level_shift = 0.5f * level_scale - 0.5f;
  const auto to_level = [&] {
    if (level == 0) return;
    for (std::size_t u = 0; u < x.size(); ++u) {
      x[u] = x[u] * level_scale + level_shift;
      y[u] = y[u] * level_scale + level_shift;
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
    const GridMapper mapper(out_model, R_cam_crop, in_model, crop.width, crop.height, options.map);
    if (options.anti_alias != AntiAlias::kPyramid) {
      fused_rows(mapper, source(0), 0, dst, options);
      return;
    }
    const int level =
        pyramid_level_for(double(mapper.scale_at_center()), options.max_pyramid_levels);
    fused_rows(mapper, source(level), level, dst, options);
  });
}

}  // namespace detail

template <class E, class T, class InputCamera>
void warp_crop(const ImageView<const detail::Same<E>>& src, const CropCamera<T>& crop,
               const InputCamera& input, const ImageView<E>& dst, const WarpOptions& options) {
  detail::check_crop_size(crop, "warp_crop");
  detail::check_warp_images(src, dst, crop.width, crop.height, "warp_crop");
  std::vector<ImagePyramid<E>> built;  // only for kPyramid
  detail::fused_warp(
      [&](int level) -> ImageView<const E> {
        if (level == 0) return src;
        built.emplace_back(src, level + 1);
        return built.back().level(level);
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
  detail::fused_warp([&](int level) { return pyramid.level(level); }, crop, input, dst, o);
}

}  // namespace fishproj
