// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Non-owning views of interleaved images (8-bit or float, 1, 3 or 4 channels) and a small
/// owning image, so that the warps need no image library. cv::Mat converts to and from these
/// views in fishproj/interop/opencv.hpp.
///
/// Layout: row r starts at `data + r * stride` bytes; within a row, pixel c's channel k is
/// element `c * channels + k`. Pixel centres are at integer coordinates (OpenCV convention):
/// pixel (c, r) covers [c - 0.5, c + 0.5] x [r - 0.5, r + 0.5].
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace fishproj {
namespace detail {
/// E in a non-deduced context: a function's element type is taken from its other arguments.
template <class E>
struct SameType {
  using type = E;
};
template <class E>
using Same = typename SameType<E>::type;
}  // namespace detail

/// A view of an interleaved image of element type `P` (`std::uint8_t`, `float`, or their const
/// versions). The stride is in bytes, as cv::Mat::step.
template <class P>
struct ImageView {
  using Element = std::remove_const_t<P>;
  static_assert(std::is_same_v<Element, std::uint8_t> || std::is_same_v<Element, float>,
                "fishproj images hold std::uint8_t or float elements");

  P* data = nullptr;
  int width = 0;
  int height = 0;
  int channels = 0;
  std::ptrdiff_t stride = 0;  ///< bytes from one row to the next

  ImageView() = default;
  ImageView(P* data_, int width_, int height_, int channels_, std::ptrdiff_t stride_)
      : data(data_), width(width_), height(height_), channels(channels_), stride(stride_) {}
  /// A tightly packed image: stride = width * channels * sizeof(P).
  ImageView(P* data_, int width_, int height_, int channels_)
      : ImageView(data_, width_, height_, channels_,
                  std::ptrdiff_t(width_) * channels_ * std::ptrdiff_t(sizeof(Element))) {}
  /// A mutable view converts to a read-only one.
  template <class Q, class = std::enable_if_t<std::is_same_v<const Q, P> && !std::is_same_v<Q, P>>>
  ImageView(const ImageView<Q>& other)  // NOLINT: implicit on purpose, like T* -> const T*
      : ImageView(other.data, other.width, other.height, other.channels, other.stride) {}

  /// Start of row r (no bounds check).
  P* row(int r) const {
    using Byte = std::conditional_t<std::is_const_v<P>, const char, char>;
    return reinterpret_cast<P*>(reinterpret_cast<Byte*>(data) + std::ptrdiff_t(r) * stride);
  }
};

/// \brief Checks a view and throws std::invalid_argument naming `what` when it is unusable:
/// null data, width or height < 1, channels not 1, 3 or 4, a stride smaller than one row
/// (width * channels elements) or not a multiple of the element size, or a size whose byte
/// count overflows.
template <class P>
void check_image(const ImageView<P>& image, const char* what);

/// A tightly packed image that owns its pixels (rows of width * channels elements).
template <class P>
class Image {
 public:
  static_assert(!std::is_const_v<P>, "Image owns mutable pixels");

  Image() = default;
  /// \throws std::invalid_argument for a non-positive size or channels not 1, 3 or 4.
  Image(int width, int height, int channels, P fill = P(0));

  int width() const { return width_; }
  int height() const { return height_; }
  int channels() const { return channels_; }
  bool empty() const { return pixels_.empty(); }
  P* data() { return pixels_.data(); }
  const P* data() const { return pixels_.data(); }
  ImageView<P> view() { return {pixels_.data(), width_, height_, channels_}; }
  ImageView<const P> view() const { return {pixels_.data(), width_, height_, channels_}; }
  /// Channel k of pixel (c, r) (no bounds check).
  P& at(int c, int r, int k = 0) { return pixels_[index(c, r, k)]; }
  const P& at(int c, int r, int k = 0) const { return pixels_[index(c, r, k)]; }

 private:
  std::size_t index(int c, int r, int k) const {
    return (std::size_t(r) * std::size_t(width_) + std::size_t(c)) * std::size_t(channels_) +
           std::size_t(k);
  }
  int width_ = 0, height_ = 0, channels_ = 0;
  std::vector<P> pixels_;
};

/// \brief An image pyramid for anti-aliased crops (MeTRAbs picks a level by the zoom): level 0
/// is a view of the original, level l + 1 the 2x2 box-filtered level l (size halved, rounded
/// down, at least 1; 8-bit means rounded to nearest). Level-l pixel i covers original pixels
/// [2^l i, 2^l (i + 1)), so an original coordinate x is (x + 0.5) / 2^l - 0.5 there.
template <class E>
class ImagePyramid {
 public:
  /// Builds `levels` levels (>= 1) from `base`, which must outlive the pyramid.
  /// \throws std::invalid_argument for an unusable base (check_image()) or levels < 1.
  ImagePyramid(const ImageView<const E>& base, int levels);

  int levels() const { return int(owned_.size()) + 1; }
  ImageView<const E> level(int l) const {
    return l == 0 ? base_ : owned_[std::size_t(l - 1)].view();
  }

 private:
  ImageView<const E> base_;
  std::vector<Image<E>> owned_;
};

// ---------------------------------------------------------------------------------------------

template <class P>
void check_image(const ImageView<P>& image, const char* what) {
  using Element = typename ImageView<P>::Element;
  const auto fail = [what](const std::string& why) {
    throw std::invalid_argument(std::string("fishproj: ") + what + ": " + why);
  };
  if (image.width < 1 || image.height < 1) {
    fail("the size must be positive, got " + std::to_string(image.width) + "x" +
         std::to_string(image.height));
  }
  if (image.channels != 1 && image.channels != 3 && image.channels != 4) {
    fail("1, 3 or 4 channels are supported, got " + std::to_string(image.channels));
  }
  if (image.data == nullptr) fail("the data pointer is null");
  const std::ptrdiff_t max = std::numeric_limits<std::ptrdiff_t>::max();
  const std::ptrdiff_t row_elements = std::ptrdiff_t(image.width) * image.channels;
  if (row_elements > max / std::ptrdiff_t(sizeof(Element))) fail("the row size overflows");
  const std::ptrdiff_t row_bytes = row_elements * std::ptrdiff_t(sizeof(Element));
  if (image.stride < row_bytes) {
    fail("the stride (" + std::to_string(image.stride) + " bytes) is smaller than a row (" +
         std::to_string(row_bytes) + " bytes)");
  }
  if (image.stride % std::ptrdiff_t(sizeof(Element)) != 0) {
    fail("the stride must be a multiple of the element size");
  }
  if (image.stride > (max - row_bytes) / std::ptrdiff_t(image.height)) {
    fail("the image's byte size overflows");
  }
}

template <class P>
Image<P>::Image(int width, int height, int channels, P fill)
    : width_(width), height_(height), channels_(channels) {
  if (width < 1 || height < 1) throw std::invalid_argument("fishproj::Image: size must be > 0");
  if (channels != 1 && channels != 3 && channels != 4) {
    throw std::invalid_argument("fishproj::Image: 1, 3 or 4 channels are supported");
  }
  pixels_.assign(std::size_t(width) * std::size_t(height) * std::size_t(channels), fill);
}

template <class E>
ImagePyramid<E>::ImagePyramid(const ImageView<const E>& base, int levels) : base_(base) {
  check_image(base, "ImagePyramid base");
  if (levels < 1) throw std::invalid_argument("fishproj::ImagePyramid: levels must be >= 1");
  ImageView<const E> prev = base;
  for (int l = 1; l < levels; ++l) {
    const int w = std::max(prev.width / 2, 1), h = std::max(prev.height / 2, 1);
    const int ch = prev.channels;
    Image<E> next(w, h, ch);
    for (int r = 0; r < h; ++r) {
      // Two source rows and columns, repeated where the source is only 1 pixel thick.
      const E* a = prev.row(std::min(2 * r, prev.height - 1));
      const E* b = prev.row(std::min(2 * r + 1, prev.height - 1));
      for (int c = 0; c < w; ++c) {
        const int c0 = std::min(2 * c, prev.width - 1) * ch;
        const int c1 = std::min(2 * c + 1, prev.width - 1) * ch;
        for (int k = 0; k < ch; ++k) {
          if constexpr (std::is_same_v<E, std::uint8_t>) {
            next.at(c, r, k) = E((a[c0 + k] + a[c1 + k] + b[c0 + k] + b[c1 + k] + 2) / 4);
          } else {
            next.at(c, r, k) = (a[c0 + k] + a[c1 + k] + b[c0 + k] + b[c1 + k]) * 0.25f;
          }
        }
      }
    }
    owned_.push_back(std::move(next));
    prev = owned_.back().view();
  }
}

}  // namespace fishproj
