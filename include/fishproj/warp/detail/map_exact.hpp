// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The per-pixel geometry of every warp, in one place: the exact backward mapping from crop
/// pixels to input pixels through the batch projections, and the one model dispatch per crop.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <variant>

#include "fishproj/camera/any_camera.hpp"
#include "fishproj/camera/batch.hpp"

namespace fishproj {

/// The input-image coordinate written where a crop pixel has no valid mapping (either model
/// invalid there). Far outside any image, so every sampler returns the border value there.
inline constexpr float kInvalidCoordinate = -1.0e7f;

namespace detail {

/// The buffers of map_exact(), kept between calls by a caller that maps many batches (the grid
/// mapper): each call would otherwise allocate them anew. The two Jacobian buffers are the
/// exception: the batch projections resize them to each call's size.
template <class T>
struct MapExactScratch {
  Points2<T> uv, uv_in, d_uv_d_point;
  Points3<T> rays, rays_cam, d_ray_d_uv;
  ValidMask ok_out, ok_in;
};

/// \brief The exact backward mapping of n crop points (u[i], v[i]): unproject with `out`,
/// rotate by `R_cam_crop`, project with `in`. Writes input pixels to (x[i], y[i]) (float or T), or
/// kInvalidCoordinate and valid[i] = 0 where either model is invalid. With `jacobian`
/// non-null, also d(x, y)/d(u, v) of point i as jacobian[4 i ..] = (dx/du, dx/dv, dy/du,
/// dy/dv) (only where valid). `scratch` (may be null) holds the buffers between calls.
///
/// The one place where warps call the models, through the batch (SIMD) projections.
///
/// `jacobian` is a T* (which may be null) or nullptr_t: a call without Jacobians at compile time
/// has no Jacobian code in its per-point loop. The exact rows of MapMode::kExact are such calls
/// (GridCore::exact_span()); with a run-time null pointer there, the loop kept its Jacobian
/// branch and pointer updates, and the whole warp took 5-7 % longer.
template <class Out, class In, class T, class C, class J = std::nullptr_t>
void map_exact(const Out& out, const Eigen::Matrix<T, 3, 3>& R_cam_crop, const In& in, int n,
               const T* u, const T* v, C* x, C* y, std::uint8_t* valid, J jacobian = nullptr,
               MapExactScratch<T>* scratch = nullptr) {
  static_assert(std::is_same_v<J, std::nullptr_t> || std::is_same_v<J, T*>,
                "jacobian is a T* or nullptr");
  constexpr bool kJacobian = std::is_same_v<J, T*>;
  // In chunks, so that the batch buffers stay small (large heap blocks would be mapped and
  // unmapped by the allocator on every call).
  constexpr int kChunk = 256;
  const int m = std::min(n, kChunk);
  if (m <= 0) return;
  MapExactScratch<T> local;
  MapExactScratch<T>& s = scratch != nullptr ? *scratch : local;
  if (s.uv.cols() < m) {
    s.uv.resize(2, m);
    s.uv_in.resize(2, m);
    s.rays.resize(3, m);
    s.rays_cam.resize(3, m);
    s.ok_out.resize(m);
    s.ok_in.resize(m);
  }
  for (int start = 0; start < n; start += kChunk) {
    const int k = std::min(kChunk, n - start);
    auto uv = s.uv.leftCols(k);
    auto uv_in = s.uv_in.leftCols(k);
    auto rays = s.rays.leftCols(k);
    auto rays_cam = s.rays_cam.leftCols(k);
    auto ok_out = s.ok_out.head(k);
    auto ok_in = s.ok_in.head(k);
    for (int i = 0; i < k; ++i) uv.col(i) << u[start + i], v[start + i];
    if (!wants(jacobian)) {
      unproject_points(out, uv, rays, ok_out);
      rays_cam.noalias() = R_cam_crop.lazyProduct(rays);  // coefficient-wise: no GEMM
      project_points(in, rays_cam, uv_in, ok_in);
    } else {
      unproject_points(out, uv, rays, ok_out, &s.d_ray_d_uv);
      rays_cam.noalias() = R_cam_crop.lazyProduct(rays);
      project_points(in, rays_cam, uv_in, ok_in, &s.d_uv_d_point);
    }
    for (int i = 0; i < k; ++i) {
      bool ok = ok_out[i] && ok_in[i] && all_finite(uv_in.col(i));
      if constexpr (kJacobian) {
        if (jacobian != nullptr) {
          const Eigen::Matrix<T, 2, 2> d = s.d_uv_d_point.template middleCols<3>(3 * i) *
                                           R_cam_crop * s.d_ray_d_uv.template middleCols<2>(2 * i);
          ok = ok && all_finite(d);
          Eigen::Map<Eigen::Matrix<T, 2, 2, Eigen::RowMajor>>(jacobian + 4 * (start + i)) = d;
        }
      }
      x[start + i] = ok ? C(uv_in(0, i)) : C(kInvalidCoordinate);
      y[start + i] = ok ? C(uv_in(1, i)) : C(kInvalidCoordinate);
      valid[start + i] = ok ? 1 : 0;
    }
  }
}

/// Calls f(out_model, in_model) with the concrete model types of an AnyCamera output and an
/// input of any camera type (AnyCamera or a model): the one std::visit per crop.
template <class T, class InputCamera, class F>
decltype(auto) visit_models(const AnyCamera<T>& out, const InputCamera& in, F&& f) {
  return std::visit(
      [&](const auto& out_model) -> decltype(auto) {
        if constexpr (std::is_same_v<InputCamera, AnyCamera<typename InputCamera::Scalar>>) {
          return std::visit(
              [&](const auto& in_model) -> decltype(auto) { return f(out_model, in_model); },
              in.variant());
        } else {
          return f(out_model, in);
        }
      },
      out.variant());
}

}  // namespace detail
}  // namespace fishproj
