// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The virtual output camera of a person crop (the paper's "Our Pipeline"): pointed at the box
/// centre without roll, zoomed so that the box's side midpoints lie inside the crop, of one of
/// the five projections.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "fishproj/camera/any_camera.hpp"
#include "fishproj/geometry/look_at.hpp"

namespace fishproj {

/// The output projections of the paper.
enum class Projection {
  kPinhole,                 ///< PH
  kEquidistant,             ///< EF
  kDoubleSphere,            ///< DS
  kCentralCylindrical,      ///< CC
  kEquidistantCylindrical,  ///< EC
};

inline constexpr std::array<Projection, 5> kProjections{
    Projection::kPinhole, Projection::kEquidistant, Projection::kDoubleSphere,
    Projection::kCentralCylindrical, Projection::kEquidistantCylindrical};

/// The paper's short name: "PH", "EF", "DS", "CC", "EC".
constexpr std::string_view short_name(Projection p) {
  switch (p) {
    case Projection::kPinhole:
      return "PH";
    case Projection::kEquidistant:
      return "EF";
    case Projection::kDoubleSphere:
      return "DS";
    case Projection::kCentralCylindrical:
      return "CC";
    case Projection::kEquidistantCylindrical:
      return "EC";
  }
  return "?";
}

/// Parses "PH", "EF", "DS", "CC", "EC" (case-sensitive). \throws std::invalid_argument.
inline Projection parse_projection(std::string_view name) {
  for (Projection p : kProjections) {
    if (short_name(p) == name) return p;
  }
  throw std::invalid_argument("fishproj: unknown projection '" + std::string(name) +
                              "' (known: PH, EF, DS, CC, EC)");
}

/// An axis-aligned box in input-image pixels: top-left corner (x, y) and size. With pixel
/// centres at integer coordinates, a box around pixels 10..19 is x = 9.5, width = 10.
struct Box {
  double x = 0, y = 0, width = 0, height = 0;

  Eigen::Vector2d center() const { return {x + width / 2, y + height / 2}; }
  /// The side midpoints: left, right, top, bottom.
  std::array<Eigen::Vector2d, 4> side_midpoints() const {
    const Eigen::Vector2d c = center();
    return {{{x, c.y()}, {x + width, c.y()}, {c.x(), y}, {c.x(), y + height}}};
  }
  /// The corners: top-left, top-right, bottom-right, bottom-left.
  std::array<Eigen::Vector2d, 4> corners() const {
    return {{{x, y}, {x + width, y}, {x + width, y + height}, {x, y + height}}};
  }
};

/// Options of make_crop_camera().
struct CropOptions {
  int width = 256;   ///< output size in pixels
  int height = 256;  ///< output size in pixels
  /// Extra room around the box: the side midpoints land at 1 / (1 + margin) of the way from
  /// the crop centre to its border. 0 is the paper's tight rule.
  double margin = 0.0;
  /// The direction that is up in the crop, in the input camera's frame. Default: the input
  /// image's up (0, -1, 0); pass R_cam_world * world_up to keep people upright in the world.
  Eigen::Vector3d up = Eigen::Vector3d(0, -1, 0);
  /// DS output lens (xi, alpha). Default: the input's own when it is DS, else (0, 0.5), which
  /// covers the whole sphere but the point straight behind.
  std::optional<Eigen::Vector2d> ds_xi_alpha;
};

/// A virtual crop camera: the output model (focal length in pixels, principal point at the
/// crop centre) and the rotation from the input camera, `p_crop = R_crop_cam * p_cam`.
template <class T>
struct CropCamera {
  AnyCamera<T> camera;
  Eigen::Matrix<T, 3, 3> R_crop_cam = Eigen::Matrix<T, 3, 3>::Identity();
  int width = 0, height = 0;
  Projection projection = Projection::kPinhole;
};

/// \brief Builds the crop camera for `box` in an image of `image_size` seen by `input`.
///
/// 1. The box centre is unprojected with `input`; the crop looks along that ray
///    (look_at() with `options.up`).
/// 2. The four side midpoints are unprojected, rotated into the crop frame and projected by the
///    output model at unit focal length; the focal length f (fx = fy, square pixels) is the
///    largest for which all four land inside the crop, f = min(W / 2 / max|m_x|,
///    H / 2 / max|m_y|) / (1 + margin), so that at least one touches the border when
///    margin = 0. The principal point is the crop centre ((W - 1) / 2, (H - 1) / 2).
///
/// Works for boxes reaching beyond the image border and for boxes whose rays are more than 90°
/// off the input's axis, as far as `input` can unproject them.
///
/// \throws std::invalid_argument when the box is NaN, empty or entirely outside the image,
/// the output size is not positive, a box point cannot be unprojected by `input`, or the output
/// model cannot see a side midpoint (a pinhole crop of a box spanning 180° or more).
template <class InputCamera>
CropCamera<typename InputCamera::Scalar> make_crop_camera(const InputCamera& input,
                                                          const Eigen::Vector2i& image_size,
                                                          const Box& box, Projection projection,
                                                          const CropOptions& options = {});

/// Maps a crop pixel into the input image. False where either model is invalid there.
template <class T, class InputCamera, class D1, class D2>
bool crop_to_input(const CropCamera<T>& crop, const InputCamera& input,
                   const Eigen::MatrixBase<D1>& uv_crop, Eigen::MatrixBase<D2>& uv_input) {
  Eigen::Matrix<T, 3, 1> ray;
  return crop.camera.unproject(uv_crop, ray) &&
         input.project(crop.R_crop_cam.transpose() * ray, uv_input);
}

/// Maps an input pixel into the crop. False where either model is invalid there.
template <class T, class InputCamera, class D1, class D2>
bool input_to_crop(const CropCamera<T>& crop, const InputCamera& input,
                   const Eigen::MatrixBase<D1>& uv_input, Eigen::MatrixBase<D2>& uv_crop) {
  Eigen::Matrix<T, 3, 1> ray;
  return input.unproject(uv_input, ray) && crop.camera.project(crop.R_crop_cam * ray, uv_crop);
}

// ---------------------------------------------------------------------------------------------

namespace detail {

/// The output model at focal length f and principal point (cx, cy).
template <class T>
AnyCamera<T> crop_model(Projection projection, T f, T cx, T cy, const Eigen::Vector2d& xi_alpha) {
  const Eigen::Matrix<T, 4, 1> k(f, f, cx, cy);
  switch (projection) {
    case Projection::kPinhole:
      return Pinhole<T>(k);
    case Projection::kEquidistant:
      return Equidistant<T>(k);
    case Projection::kCentralCylindrical:
      return CentralCylindrical<T>(k);
    case Projection::kEquidistantCylindrical:
      return EquidistantCylindrical<T>(k);
    case Projection::kDoubleSphere:
      break;
  }
  typename DoubleSphere<T>::Params p;
  p << f, f, cx, cy, T(xi_alpha[0]), T(xi_alpha[1]);
  return DoubleSphere<T>(p);
}

template <class Camera>
Eigen::Vector2d default_xi_alpha(const Camera& input) {
  if constexpr (std::is_same_v<Camera, DoubleSphere<typename Camera::Scalar>>) {
    return Eigen::Vector2d(double(input.params()[4]), double(input.params()[5]));
  } else if constexpr (std::is_same_v<Camera, AnyCamera<typename Camera::Scalar>>) {
    if (const auto* ds = input.template get_if<DoubleSphere<typename Camera::Scalar>>()) {
      return default_xi_alpha(*ds);
    }
  }
  return Eigen::Vector2d(0.0, 0.5);
}

/// \brief The output model of a crop that looks through `R_crop_cam`: the largest focal length
/// (fx = fy) at which every one of `rays` (input camera frame) lands inside the crop,
/// f = min(W / 2 / max|m_x|, H / 2 / max|m_y|) / (1 + margin) over their projections m by the
/// output model at unit focal length, the principal point at the crop centre.
/// \throws std::invalid_argument naming `who` and `what` (the rays) when the output model
/// cannot see a ray, or none lies off the crop's centre.
template <class T, std::size_t N>
AnyCamera<T> fit_crop_model(const Eigen::Matrix<T, 3, 3>& R_crop_cam,
                            const std::array<Eigen::Matrix<T, 3, 1>, N>& rays,
                            Projection projection, const CropOptions& options,
                            const Eigen::Vector2d& xi_alpha, const char* who, const char* what) {
  using std::abs;
  const auto fail = [&](const std::string& why) {
    throw std::invalid_argument(std::string("fishproj::") + who + ": " + why);
  };
  const AnyCamera<T> unit = crop_model<T>(projection, T(1), T(0), T(0), xi_alpha);
  if (!unit.params_valid()) fail("the DS output parameters (xi, alpha) are out of range");
  T max_mx = T(0), max_my = T(0);
  for (const Eigen::Matrix<T, 3, 1>& ray : rays) {
    Eigen::Matrix<T, 2, 1> m;
    if (!unit.project(Eigen::Matrix<T, 3, 1>(R_crop_cam * ray), m)) {
      fail(std::string("the ") + std::string(short_name(projection)) + " output model cannot see " +
           what + " (the region is too wide for it)");
    }
    max_mx = std::max(max_mx, T(abs(m.x())));
    max_my = std::max(max_my, T(abs(m.y())));
  }
  const T half_w = T(options.width) / T(2), half_h = T(options.height) / T(2);
  // A ray at the centre in both axes would need infinite zoom.
  if (!(max_mx > T(0) || max_my > T(0))) fail("the region has no angular extent");
  T f = std::numeric_limits<T>::infinity();
  if (max_mx > T(0)) f = std::min(f, half_w / max_mx);
  if (max_my > T(0)) f = std::min(f, half_h / max_my);
  f /= T(1) + T(options.margin);
  return crop_model<T>(projection, f, (T(options.width) - T(1)) / T(2),
                       (T(options.height) - T(1)) / T(2), xi_alpha);
}

}  // namespace detail

template <class InputCamera>
CropCamera<typename InputCamera::Scalar> make_crop_camera(const InputCamera& input,
                                                          const Eigen::Vector2i& image_size,
                                                          const Box& box, Projection projection,
                                                          const CropOptions& options) {
  using T = typename InputCamera::Scalar;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("fishproj::make_crop_camera: " + what);
  };
  if (!std::isfinite(box.x) || !std::isfinite(box.y) || !std::isfinite(box.width) ||
      !std::isfinite(box.height) || !(box.width > 0) || !(box.height > 0)) {
    fail("the box must be finite with positive width and height");
  }
  if (options.width <= 0 || options.height <= 0) fail("the output size must be positive");
  if (image_size.x() <= 0 || image_size.y() <= 0) fail("the image size must be positive");
  // The image covers [-0.5, size - 0.5] (pixel centres at integers).
  if (box.x + box.width < -0.5 || box.y + box.height < -0.5 || box.x > image_size.x() - 0.5 ||
      box.y > image_size.y() - 0.5) {
    fail("the box lies entirely outside the image");
  }
  if (!(options.margin >= 0) || !std::isfinite(options.margin)) {
    fail("the margin must be finite and >= 0");
  }
  if (!options.up.allFinite() || options.up.norm() == 0) fail("the up vector must be non-zero");
  const Eigen::Vector2d xi_alpha = options.ds_xi_alpha.value_or(detail::default_xi_alpha(input));

  Vec3 center_ray;
  if (!input.unproject(box.center().cast<T>(), center_ray)) {
    fail("the input camera cannot unproject the box centre");
  }
  CropCamera<T> crop;
  crop.width = options.width;
  crop.height = options.height;
  crop.projection = projection;
  crop.R_crop_cam = look_at(center_ray, Vec3(options.up.cast<T>()));

  std::array<Vec3, 4> rays;
  const auto sides = box.side_midpoints();
  for (std::size_t k = 0; k < 4; ++k) {
    if (!input.unproject(sides[k].cast<T>(), rays[k])) {
      fail("the input camera cannot unproject a side midpoint of the box");
    }
  }
  crop.camera = detail::fit_crop_model(crop.R_crop_cam, rays, projection, options, xi_alpha,
                                       "make_crop_camera", "a side midpoint of the box");
  return crop;
}

}  // namespace fishproj
