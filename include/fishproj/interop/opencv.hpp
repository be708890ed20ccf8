// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// OpenCV interop (include only where OpenCV is found): cv::Mat <-> ImageView without copies,
/// and warp maps in cv::remap's formats.
///
/// Pixel convention: the same as OpenCV's (pixel centres at integer coordinates), so exported
/// maps need no shift. Images are taken as they are: fishproj does not reorder BGR and RGB.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include "fishproj/warp/image_view.hpp"
#include "fishproj/warp/warp_map.hpp"

namespace fishproj::interop {

/// \brief A view of a cv::Mat's pixels (no copy; the Mat must outlive the view). E is
/// std::uint8_t (CV_8U) or float (CV_32F), const or not.
/// \throws std::invalid_argument for an empty Mat, a depth other than E's, a channel count
/// other than 1, 3 or 4, or a Mat that is not 2-D.
template <class E>
ImageView<E> view(const cv::Mat& mat);

/// A cv::Mat header over a view's pixels (no copy; the pixels must outlive the Mat).
/// \throws std::invalid_argument for an unusable view (check_image()).
template <class E>
cv::Mat to_mat(const ImageView<E>& image);

/// The map as one CV_32FC2 Mat (x, y per pixel) for cv::remap(src, dst, map, cv::noArray(),
/// cv::INTER_LINEAR, cv::BORDER_CONSTANT). Invalid pixels keep kInvalidCoordinate, outside.
cv::Mat to_cv_map_32fc2(const WarpMap& map);

/// \brief The map in OpenCV's fixed-point pair: CV_16SC2 (integer x, y) and CV_16UC1 (the
/// 1/32-pixel fractions, y * 32 + x, as cv::convertMaps writes them), for
/// cv::remap(src, dst, first, second, cv::INTER_LINEAR, ...).
///
/// Coordinates are rounded to 1/32 pixel with ties to even, as cv::remap does with float maps,
/// and saturated to the int16 range (every point outside [-32768, 32767] is off the image
/// anyway), so remap gives the same pixels from either format.
std::pair<cv::Mat, cv::Mat> to_cv_map_16sc2(const WarpMap& map);

/// The validity mask as a CV_8UC1 Mat (255 valid, 0 not), copied.
cv::Mat to_cv_mask(const WarpMap& map);

// ---------------------------------------------------------------------------------------------

namespace detail {

inline void check_map(const WarpMap& map, const char* what) {
  const std::size_t n = std::size_t(std::max(map.width, 0)) * std::size_t(std::max(map.height, 0));
  if (map.width < 1 || map.height < 1 || map.x.size() != n || map.y.size() != n) {
    throw std::invalid_argument(std::string("fishproj::interop::") + what +
                                ": the map is empty or its arrays do not match its size");
  }
}

/// round(32 v) with ties to even, saturated to int: what cv::remap does with a float map.
inline int fixed_point_coordinate(float v) {
  const float scaled = v * 32.f;
  if (!(scaled > float(std::numeric_limits<int>::min()))) return std::numeric_limits<int>::min();
  if (!(scaled < float(std::numeric_limits<int>::max()))) return std::numeric_limits<int>::max();
  return fishproj::detail::round_to_int(scaled);
}

inline std::int16_t saturate_int16(int v) {
  return std::int16_t(std::clamp(v, int(std::numeric_limits<std::int16_t>::min()),
                                 int(std::numeric_limits<std::int16_t>::max())));
}

}  // namespace detail

template <class E>
ImageView<E> view(const cv::Mat& mat) {
  using Element = std::remove_const_t<E>;
  constexpr int kDepth = std::is_same_v<Element, float> ? CV_32F : CV_8U;
  if (mat.empty() || mat.dims != 2) {
    throw std::invalid_argument("fishproj::interop::view: the Mat must be 2-D and not empty");
  }
  if (mat.depth() != kDepth) {
    throw std::invalid_argument(std::string("fishproj::interop::view: the Mat's depth must be ") +
                                (kDepth == CV_32F ? "CV_32F" : "CV_8U"));
  }
  const int channels = mat.channels();
  if (channels != 1 && channels != 3 && channels != 4) {
    throw std::invalid_argument("fishproj::interop::view: 1, 3 or 4 channels are supported, got " +
                                std::to_string(channels));
  }
  ImageView<E> v(reinterpret_cast<E*>(mat.data), mat.cols, mat.rows, channels,
                 std::ptrdiff_t(mat.step[0]));
  check_image(v, "interop::view");
  return v;
}

template <class E>
cv::Mat to_mat(const ImageView<E>& image) {
  using Element = std::remove_const_t<E>;
  check_image(image, "interop::to_mat");
  constexpr int kDepth = std::is_same_v<Element, float> ? CV_32F : CV_8U;
  const int type = CV_MAKETYPE(kDepth, image.channels);
  return cv::Mat(image.height, image.width, type,
                 const_cast<void*>(static_cast<const void*>(image.data)),
                 std::size_t(image.stride));
}

inline cv::Mat to_cv_map_32fc2(const WarpMap& map) {
  detail::check_map(map, "to_cv_map_32fc2");
  cv::Mat out(map.height, map.width, CV_32FC2);
  for (int v = 0; v < map.height; ++v) {
    float* row = out.ptr<float>(v);
    for (int u = 0; u < map.width; ++u) {
      const std::size_t i = std::size_t(v) * std::size_t(map.width) + std::size_t(u);
      row[2 * u] = map.x[i];
      row[2 * u + 1] = map.y[i];
    }
  }
  return out;
}

inline std::pair<cv::Mat, cv::Mat> to_cv_map_16sc2(const WarpMap& map) {
  detail::check_map(map, "to_cv_map_16sc2");
  cv::Mat xy(map.height, map.width, CV_16SC2), fraction(map.height, map.width, CV_16UC1);
  for (int v = 0; v < map.height; ++v) {
    std::int16_t* xy_row = xy.ptr<std::int16_t>(v);
    std::uint16_t* f_row = fraction.ptr<std::uint16_t>(v);
    for (int u = 0; u < map.width; ++u) {
      const std::size_t i = std::size_t(v) * std::size_t(map.width) + std::size_t(u);
      const int X = detail::fixed_point_coordinate(map.x[i]);
      const int Y = detail::fixed_point_coordinate(map.y[i]);
      xy_row[2 * u] = detail::saturate_int16(X >> 5);
      xy_row[2 * u + 1] = detail::saturate_int16(Y >> 5);
      f_row[u] = std::uint16_t((Y & 31) * 32 + (X & 31));
    }
  }
  return {xy, fraction};
}

inline cv::Mat to_cv_mask(const WarpMap& map) {
  detail::check_map(map, "to_cv_mask");
  if (map.valid.size() != map.x.size()) {
    throw std::invalid_argument("fishproj::interop::to_cv_mask: the mask does not match the map");
  }
  cv::Mat out(map.height, map.width, CV_8UC1);
  std::copy(map.valid.begin(), map.valid.end(), out.ptr<std::uint8_t>(0));
  return out;
}

}  // namespace fishproj::interop
