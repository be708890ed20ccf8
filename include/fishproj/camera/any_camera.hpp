// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// AnyCamera<T>: a camera whose model is chosen at run time (a std::variant of the models),
/// with the same project / unproject contract as the models themselves.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>

#include "fishproj/camera/central_cylindrical.hpp"
#include "fishproj/camera/common.hpp"
#include "fishproj/camera/double_sphere.hpp"
#include "fishproj/camera/equidistant.hpp"
#include "fishproj/camera/equidistant_cylindrical.hpp"
#include "fishproj/camera/extended_unified.hpp"
#include "fishproj/camera/field_of_view.hpp"
#include "fishproj/camera/kannala_brandt4.hpp"
#include "fishproj/camera/omnidirectional.hpp"
#include "fishproj/camera/pinhole.hpp"
#include "fishproj/camera/pinhole_radtan.hpp"
#include "fishproj/camera/unified.hpp"

namespace fishproj {

/// A camera of any of fishproj's models, chosen at run time.
///
/// Point Jacobians have the fixed shapes of the models (2x3, 3x2); parameter Jacobians are
/// dynamic (2 x num_params(), 3 x num_params()) and are resized when they point to a resizable
/// matrix; a map or block of another shape throws std::invalid_argument.
template <class T>
class AnyCamera {
 public:
  using Scalar = T;
  using Variant =
      std::variant<Pinhole<T>, Equidistant<T>, DoubleSphere<T>, CentralCylindrical<T>,
                   EquidistantCylindrical<T>, KannalaBrandt4<T>, UnifiedCamera<T>,
                   ExtendedUnifiedCamera<T>, FieldOfView<T>, PinholeRadTan<T>, Omnidirectional<T>>;
  using ParamsX = Eigen::Matrix<T, Eigen::Dynamic, 1>;

  /// A unit pinhole.
  AnyCamera() = default;
  /// Wraps a model: AnyCamera<double> cam = DoubleSphere<double>(params);
  template <class Model, class = std::enable_if_t<std::is_constructible_v<Variant, Model>>>
  AnyCamera(Model model) : camera_(std::move(model)) {}  // NOLINT: implicit on purpose

  /// Builds a camera from a model name ("pinhole", "equidistant", "ds", "cc", "ec", "kb4",
  /// "ucm", "eucm", "fov", "radtan", "omni")
  /// and its parameters in the model's storage order.
  /// \throws std::invalid_argument on an unknown name or a wrong parameter count.
  static AnyCamera from_name(std::string_view name, const ParamsX& params);

  /// The model's name, as accepted by from_name().
  std::string_view name() const {
    return std::visit([](const auto& c) { return std::string_view(c.kName); }, camera_);
  }
  int num_params() const {
    return std::visit([](const auto& c) { return int(c.kNumParams); }, camera_);
  }
  ParamsX params() const {
    return std::visit([](const auto& c) { return ParamsX(c.params()); }, camera_);
  }
  bool params_valid() const {
    return std::visit([](const auto& c) { return c.params_valid(); }, camera_);
  }

  const Variant& variant() const { return camera_; }
  /// The wrapped model, or nullptr when it is of another type.
  template <class Model>
  const Model* get_if() const {
    return std::get_if<Model>(&camera_);
  }

  /// As the models' project(); d_uv_d_params is 2 x num_params().
  template <class D1, class D2, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  bool project(const Eigen::MatrixBase<D1>& point, Eigen::MatrixBase<D2>& uv,
               J1 d_uv_d_point = nullptr, J2 d_uv_d_params = nullptr) const;

  /// As the models' unproject(); d_ray_d_params is 3 x num_params().
  template <class D1, class D2, class J1 = std::nullptr_t, class J2 = std::nullptr_t>
  bool unproject(const Eigen::MatrixBase<D1>& uv, Eigen::MatrixBase<D2>& ray,
                 J1 d_ray_d_uv = nullptr, J2 d_ray_d_params = nullptr) const;

 private:
  Variant camera_;
};

// ---------------------------------------------------------------------------------------------

namespace detail {

template <class Variant, class ParamsX, std::size_t I = 0>
bool any_camera_make(std::string_view name, const ParamsX& params, Variant& out) {
  if constexpr (I == std::variant_size_v<Variant>) {
    return false;
  } else {
    using Model = std::variant_alternative_t<I, Variant>;
    if (name != Model::kName) return any_camera_make<Variant, ParamsX, I + 1>(name, params, out);
    if (params.size() != Model::kNumParams) {
      throw std::invalid_argument("fishproj::AnyCamera: model '" + std::string(name) + "' takes " +
                                  std::to_string(Model::kNumParams) + " parameters, got " +
                                  std::to_string(params.size()));
    }
    out = Model(typename Model::Params(params));
    return true;
  }
}

template <class Variant, std::size_t I = 0>
std::string any_camera_names() {
  if constexpr (I == std::variant_size_v<Variant>) {
    return std::string();
  } else {
    const std::string rest = any_camera_names<Variant, I + 1>();
    return std::string("'") + std::variant_alternative_t<I, Variant>::kName + "'" +
           (rest.empty() ? "" : ", " + rest);
  }
}

/// Runs a model's function with a fixed-size parameter Jacobian, then copies it out into the
/// caller's dynamic one: resized when it is a matrix, checked when it is a map or a block.
/// \throws std::invalid_argument when a map or block has the wrong shape.
template <int Rows, class Model, class J2, class F>
bool with_param_jacobian(J2 out, F&& f) {
  if (!wants(out)) return f(nullptr);
  using Out = std::remove_cv_t<std::remove_pointer_t<J2>>;
  if constexpr (!std::is_base_of_v<Eigen::PlainObjectBase<Out>, Out>) {
    if (out->rows() != Rows || out->cols() != Model::kNumParams) {
      throw std::invalid_argument("fishproj::AnyCamera: the parameter Jacobian is " +
                                  std::to_string(out->rows()) + "x" + std::to_string(out->cols()) +
                                  ", model '" + Model::kName + "' needs " + std::to_string(Rows) +
                                  "x" + std::to_string(Model::kNumParams));
    }
  }
  Eigen::Matrix<typename Model::Scalar, Rows, Model::kNumParams> j;
  const bool ok = f(&j);
  *out = j;
  return ok;
}

}  // namespace detail

template <class T>
AnyCamera<T> AnyCamera<T>::from_name(std::string_view name, const ParamsX& params) {
  AnyCamera camera;
  if (!detail::any_camera_make(name, params, camera.camera_)) {
    throw std::invalid_argument("fishproj::AnyCamera: unknown camera model '" + std::string(name) +
                                "' (known: " + detail::any_camera_names<Variant>() + ")");
  }
  return camera;
}

template <class T>
template <class D1, class D2, class J1, class J2>
bool AnyCamera<T>::project(const Eigen::MatrixBase<D1>& point, Eigen::MatrixBase<D2>& uv,
                           J1 d_uv_d_point, J2 d_uv_d_params) const {
  detail::check_jacobian_shape<2, 3, J1>();
  return std::visit(
      [&](const auto& camera) {
        using Model = std::decay_t<decltype(camera)>;
        if constexpr (detail::kJacobianType<J2>) {
          return detail::with_param_jacobian<2, Model>(
              d_uv_d_params, [&](auto j) { return camera.project(point, uv, d_uv_d_point, j); });
        } else {
          return camera.project(point, uv, d_uv_d_point);
        }
      },
      camera_);
}

template <class T>
template <class D1, class D2, class J1, class J2>
bool AnyCamera<T>::unproject(const Eigen::MatrixBase<D1>& uv, Eigen::MatrixBase<D2>& ray,
                             J1 d_ray_d_uv, J2 d_ray_d_params) const {
  detail::check_jacobian_shape<3, 2, J1>();
  return std::visit(
      [&](const auto& camera) {
        using Model = std::decay_t<decltype(camera)>;
        if constexpr (detail::kJacobianType<J2>) {
          return detail::with_param_jacobian<3, Model>(
              d_ray_d_params, [&](auto j) { return camera.unproject(uv, ray, d_ray_d_uv, j); });
        } else {
          return camera.unproject(uv, ray, d_ray_d_uv);
        }
      },
      camera_);
}

}  // namespace fishproj
