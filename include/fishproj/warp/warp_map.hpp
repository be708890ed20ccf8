// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Warp maps: for every pixel of a crop, the input-image point it samples (the backward warp
/// of DESIGN.md, "Crops", step 4) and a validity mask; and remap(), which samples an image
/// through such a map. fishproj/interop/opencv.hpp exports the maps in cv::remap's formats.
///
/// Pixel convention: pixel centres at integer coordinates (OpenCV's), in the crop and in the
/// input image alike.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "fishproj/warp/crop_camera.hpp"
#include "fishproj/warp/detail/grid_mapper.hpp"
#include "fishproj/warp/detail/sample_row.hpp"
#include "fishproj/warp/image_view.hpp"

namespace fishproj {

/// Options of the bilinear sampling (remap() and warp_crop()).
struct SampleOptions {
  /// The value of every channel outside the input image and outside the models' valid domain
  /// (rounded and saturated to [0, 255] for 8-bit images).
  std::array<double, 4> border{{0, 0, 0, 0}};
  /// Use the AVX-512 or AVX2 sampler where the CPU has it (8-bit, 3 or 4 channels). The
  /// result is the same bit for bit; false forces the portable path.
  bool simd = true;
};

/// \brief The backward map of a crop: crop pixel (u, v) samples the input image at
/// (x[i], y[i]), i = v * width + u.
///
/// Where the mapping is invalid (the output model cannot unproject the pixel or the input
/// model cannot project the ray) x = y = kInvalidCoordinate, which every sampler (and
/// cv::remap) treats as outside the image. `valid` is 255 where the mapping is valid and the
/// point lies on the input image, [-0.5, W - 0.5] x [-0.5, H - 0.5]; 0 elsewhere.
struct WarpMap {
  int width = 0, height = 0;
  std::vector<float> x, y;
  std::vector<std::uint8_t> valid;
};

/// \brief The warp map of `crop` for an input image of `image_size` seen by `input` (any model
/// or AnyCamera). The model pair is dispatched once; the per-pixel loop is typed.
/// \throws std::invalid_argument when the crop or image size is not positive.
template <class T, class InputCamera>
WarpMap make_warp_map(const CropCamera<T>& crop, const InputCamera& input,
                      const Eigen::Vector2i& image_size, const MapOptions& options = {});

/// As make_warp_map(), into `map`, reusing its storage (for maps made over and over).
template <class T, class InputCamera>
void fill_warp_map(WarpMap& map, const CropCamera<T>& crop, const InputCamera& input,
                   const Eigen::Vector2i& image_size, const MapOptions& options = {});

/// \brief dst(u, v) = src sampled bilinearly at map (u, v), border value where the map is
/// invalid or the point is off the image (see detail/sample.hpp for the exact arithmetic, which
/// for 8-bit images is cv::remap's INTER_LINEAR + BORDER_CONSTANT).
/// \throws std::invalid_argument for an unusable view (check_image()), a map whose arrays do
/// not match its size, a dst whose size differs from the map's, or differing channel counts.
template <class E>
void remap(const ImageView<const detail::Same<E>>& src, const WarpMap& map, const ImageView<E>& dst,
           const SampleOptions& options = {});

// ---------------------------------------------------------------------------------------------

namespace detail {

/// The border value per channel in the element type.
template <class E>
std::array<E, 4> border_elements(const SampleOptions& options) {
  std::array<E, 4> b{};
  for (int c = 0; c < 4; ++c) {
    const double v = options.border[std::size_t(c)];
    if constexpr (std::is_same_v<E, std::uint8_t>) {
      b[std::size_t(c)] = std::uint8_t(std::isnan(v) ? 0.0 : std::clamp(std::round(v), 0.0, 255.0));
    } else {
      b[std::size_t(c)] = float(v);
    }
  }
  return b;
}

/// Throws std::invalid_argument unless src and dst are usable, of equal channel count, and
/// dst is width x height.
template <class E>
void check_warp_images(const ImageView<const E>& src, const ImageView<E>& dst, int width,
                       int height, const char* what) {
  check_image(src, (std::string(what) + " source image").c_str());
  check_image(dst, (std::string(what) + " destination image").c_str());
  constexpr int kMaxSide = 1 << 24;  // keeps 32 * coordinate within an int
  if (src.width > kMaxSide || src.height > kMaxSide) {
    throw std::invalid_argument(std::string("fishproj: ") + what +
                                ": source images up to 2^24 pixels per side are supported");
  }
  if (dst.width != width || dst.height != height) {
    throw std::invalid_argument(std::string("fishproj: ") + what + ": the destination is " +
                                std::to_string(dst.width) + "x" + std::to_string(dst.height) +
                                ", the crop " + std::to_string(width) + "x" +
                                std::to_string(height));
  }
  if (dst.channels != src.channels) {
    throw std::invalid_argument(std::string("fishproj: ") + what + ": the source has " +
                                std::to_string(src.channels) + " channels, the destination " +
                                std::to_string(dst.channels));
  }
}

template <class T>
void check_crop_size(const CropCamera<T>& crop, const char* what) {
  if (crop.width < 1 || crop.height < 1) {
    throw std::invalid_argument(std::string("fishproj: ") + what + ": the crop size must be " +
                                "positive, got " + std::to_string(crop.width) + "x" +
                                std::to_string(crop.height));
  }
}

/// valid[u] = 255 where valid[u] is set and (x[u], y[u]) lies in [-0.5, max_x] x [-0.5, max_y],
/// else 0 (NaN included). Restrict pointers and & instead of &&, so that the loop vectorises.
inline void mark_on_image(const float* __restrict x, const float* __restrict y,
                          std::uint8_t* __restrict valid, int n, float max_x, float max_y) {
  for (int u = 0; u < n; ++u) {
    const bool on_image = (x[u] >= -0.5f) & (x[u] <= max_x) & (y[u] >= -0.5f) & (y[u] <= max_y);
    valid[u] = ((valid[u] != 0) & on_image) ? 255 : 0;
  }
}

}  // namespace detail

template <class T, class InputCamera>
WarpMap make_warp_map(const CropCamera<T>& crop, const InputCamera& input,
                      const Eigen::Vector2i& image_size, const MapOptions& options) {
  WarpMap map;
  fill_warp_map(map, crop, input, image_size, options);
  return map;
}

template <class T, class InputCamera>
void fill_warp_map(WarpMap& map, const CropCamera<T>& crop, const InputCamera& input,
                   const Eigen::Vector2i& image_size, const MapOptions& options) {
  detail::check_crop_size(crop, "make_warp_map");
  if (image_size.x() < 1 || image_size.y() < 1) {
    throw std::invalid_argument("fishproj: make_warp_map: the image size must be positive");
  }
  map.width = crop.width;
  map.height = crop.height;
  const std::size_t n = std::size_t(crop.width) * std::size_t(crop.height);
  map.x.resize(n);
  map.y.resize(n);
  map.valid.resize(n);
  const Eigen::Matrix<T, 3, 3> R_cam_crop = crop.R_crop_cam.transpose();
  detail::visit_models(crop.camera, input, [&](const auto& out_model, const auto& in_model) {
    const detail::GridMapper mapper(out_model, R_cam_crop, in_model, crop.width, crop.height,
                                    options);
    const float max_x = float(image_size.x()) - 0.5f, max_y = float(image_size.y()) - 0.5f;
    for (int v = 0; v < crop.height; ++v) {
      const std::size_t at = std::size_t(v) * std::size_t(crop.width);
      float* x = map.x.data() + at;
      float* y = map.y.data() + at;
      std::uint8_t* ok = map.valid.data() + at;
      mapper.row(v, x, y, ok);
      detail::mark_on_image(x, y, ok, crop.width, max_x, max_y);
    }
  });
}

template <class E>
void remap(const ImageView<const detail::Same<E>>& src, const WarpMap& map, const ImageView<E>& dst,
           const SampleOptions& options) {
  const std::size_t n = std::size_t(std::max(map.width, 0)) * std::size_t(std::max(map.height, 0));
  if (map.width < 1 || map.height < 1 || map.x.size() != n || map.y.size() != n) {
    throw std::invalid_argument(
        "fishproj: remap: the map is empty or its arrays do not match "
        "its size");
  }
  detail::check_warp_images(src, dst, map.width, map.height, "remap");
  const std::array<E, 4> border = detail::border_elements<E>(options);
  const detail::SamplerPath path = detail::sampler_path<E>(src.channels, options.simd);
  if (detail::sample_map_rows(src, map.x.data(), map.y.data(), border.data(), dst, path)) return;
  for (int v = 0; v < map.height; ++v) {
    const std::size_t at = std::size_t(v) * std::size_t(map.width);
    detail::sample_row(src, map.x.data() + at, map.y.data() + at, map.width, border.data(),
                       dst.row(v), path);
  }
}

}  // namespace fishproj
