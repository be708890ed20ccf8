// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Batch projection: project_points / unproject_points for every camera model, vectorised
/// with the consumer's own target (SSE2, AVX2, AVX-512, NEON; no -ffast-math needed).
///
/// \code
///   Eigen::Matrix3Xf points(3, n);  Eigen::Matrix2Xf uv(2, n);
///   Eigen::Array<bool, 1, Eigen::Dynamic> valid(n);
///   fishproj::project_points(cam, points, uv, valid);    // cam: any model, float or double
///   fishproj::unproject_points(cam, uv, rays, valid);    // rays: Eigen::Matrix3Xf, unit length
///   Eigen::Matrix2Xf d_uv_d_point;                       // resized to 2 x 3n
///   fishproj::project_points(cam, points, uv, valid, &d_uv_d_point);
///   fishproj::project_points(cam, points, uv, valid, fishproj::Parallel{0});  // all cores
/// \endcode
///
/// Contract, for every column i:
///  - uv.col(i) and valid(i) are what `camera.project(points.col(i), uv_i)` gives (and the
///    same for unproject), to a few ulps: the SIMD kernels (detail/batch_kernels*.hpp) do the
///    scalar model's operations in the same order and differ only where the scalar model calls
///    std::atan2 / sin / cos (fishproj's vectorisable versions are within an ulp of std's,
///    detail/simd_math.hpp). The validity flags are the scalar model's: the same comparisons
///    on the same values. (Where the compiler contracts multiply-adds into FMAs, -march with
///    FMA, scalar and batch code may be contracted differently; a point within an ulp of the
///    domain boundary may then get the other flag.)
///  - Invalid points (NaN, Inf, the origin, outside the domain, bad parameters) get
///    valid(i) = false and unspecified (possibly non-finite) outputs, exactly as the scalar
///    functions document; nothing throws or crashes for them.
///  - Point Jacobians, when asked for: d_uv_d_point is 2 x 3n, its block
///    `d_uv_d_point.middleCols<3>(3 * i)` is d uv_i / d point_i; d_ray_d_uv is 3 x 2n, block
///    `middleCols<2>(2 * i)` is d ray_i / d uv_i. Pass a matrix (resized to that size) or an
///    `Eigen::Map` of one over memory of the caller's, which must already have that size.
///  - Inputs and outputs may be any Eigen expression with unit inner stride (blocks, Maps of
///    other memory, e.g. `Eigen::Matrix4Xf::topRows<3>()`); the fast path is for compact
///    columns (outer stride 3 and 2). Sizes must agree: std::invalid_argument otherwise.
///  - Returns the number of valid points.
///  - Models without a SIMD kernel (other scalar types such as ceres::Jet, or builds where
///    Eigen does not vectorise) run the scalar model point by point, same contract.
///
/// Parallel{threads}: split the batch over that many std::threads (0: one per hardware
/// thread), at least min_points_per_thread points each, so small batches stay on the calling
/// thread. Results do not depend on the split.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <type_traits>
#include <vector>

#include "fishproj/camera/any_camera.hpp"
#include "fishproj/camera/detail/batch_kernels.hpp"
#include "fishproj/camera/detail/batch_kernels_fisheye.hpp"
#include "fishproj/camera/detail/batch_kernels_radtan.hpp"
#include "fishproj/camera/detail/batch_kernels_unified.hpp"
#include "fishproj/camera/detail/simd_pack.hpp"

namespace fishproj {

/// How a batch call uses threads; the default is the calling thread only.
struct Parallel {
  int threads = 1;  ///< 0: std::thread::hardware_concurrency()
  Eigen::Index min_points_per_thread = Eigen::Index(1) << 16;
};

template <class T>
using Points3 = Eigen::Matrix<T, 3, Eigen::Dynamic>;
template <class T>
using Points2 = Eigen::Matrix<T, 2, Eigen::Dynamic>;
using ValidMask = Eigen::Array<bool, 1, Eigen::Dynamic>;

namespace detail {
template <class J, class M>
inline constexpr bool kBatchJacobian =
    std::is_same_v<J, std::nullptr_t> || std::is_same_v<J, M*> || std::is_same_v<J, Eigen::Map<M>*>;
}  // namespace detail

/// Projects every column of `points` (3 x n) into `uv` (2 x n); `valid` (n) gets the
/// validity flags. Optionally the point Jacobians: a Points2 (resized to 2 x 3n) or an
/// Eigen::Map<Points2> of that size. Returns the number of valid points.
/// \throws std::invalid_argument when the sizes do not agree.
template <class Camera, class J = std::nullptr_t,
          class = std::enable_if_t<detail::kBatchJacobian<J, Points2<typename Camera::Scalar>>>>
Eigen::Index project_points(const Camera& camera,
                            const Eigen::Ref<const Points3<typename Camera::Scalar>>& points,
                            Eigen::Ref<Points2<typename Camera::Scalar>> uv,
                            Eigen::Ref<ValidMask> valid, J d_uv_d_point = nullptr,
                            const Parallel& parallel = Parallel());

/// Unprojects every column of `uv` (2 x n) to a unit ray in `rays` (3 x n); `valid` (n) gets
/// the validity flags. Optionally the point Jacobians: a Points3 (resized to 3 x 2n) or an
/// Eigen::Map<Points3> of that size. Returns the number of valid points.
/// \throws std::invalid_argument when the sizes do not agree.
template <class Camera, class J = std::nullptr_t,
          class = std::enable_if_t<detail::kBatchJacobian<J, Points3<typename Camera::Scalar>>>>
Eigen::Index unproject_points(const Camera& camera,
                              const Eigen::Ref<const Points2<typename Camera::Scalar>>& uv,
                              Eigen::Ref<Points3<typename Camera::Scalar>> rays,
                              Eigen::Ref<ValidMask> valid, J d_ray_d_uv = nullptr,
                              const Parallel& parallel = Parallel());

/// project_points without Jacobians, on several threads.
template <class Camera>
Eigen::Index project_points(const Camera& camera,
                            const Eigen::Ref<const Points3<typename Camera::Scalar>>& points,
                            Eigen::Ref<Points2<typename Camera::Scalar>> uv,
                            Eigen::Ref<ValidMask> valid, const Parallel& parallel) {
  return project_points(camera, points, uv, valid, nullptr, parallel);
}

/// unproject_points without Jacobians, on several threads.
template <class Camera>
Eigen::Index unproject_points(const Camera& camera,
                              const Eigen::Ref<const Points2<typename Camera::Scalar>>& uv,
                              Eigen::Ref<Points3<typename Camera::Scalar>> rays,
                              Eigen::Ref<ValidMask> valid, const Parallel& parallel) {
  return unproject_points(camera, uv, rays, valid, nullptr, parallel);
}

// ---------------------------------------------------------------------------------------------

namespace detail {

/// Where one batch call reads and writes: K_in coordinates per input point, K_out per output
/// point, column i at data + i * stride; the Jacobian (K_out x K_in per point) is compact.
template <class T>
struct BatchIo {
  const T* in;
  Eigen::Index in_stride;
  T* out;
  Eigen::Index out_stride;
  bool* valid;
  T* jacobian;  // nullptr: not asked for
};

template <class Model, class = void>
struct HasKernel : std::false_type {};
template <class Model>
struct HasKernel<Model, std::void_t<decltype(sizeof(simd::Kernel<Model>))>> : std::true_type {};

template <class Model>
inline constexpr bool kSimdModel =
    std::conjunction_v<std::bool_constant<simd::kVectorized<typename Model::Scalar>>,
                       HasKernel<Model>>;

/// Points [begin, end) through the scalar model (models without a SIMD kernel).
template <int KIn, int KOut, bool kProject, class Model, class T>
void batch_scalar(const Model& model, const BatchIo<T>& io, Eigen::Index begin, Eigen::Index end) {
  for (Eigen::Index i = begin; i < end; ++i) {
    const Eigen::Map<const Eigen::Matrix<T, KIn, 1>> in(io.in + i * io.in_stride);
    Eigen::Map<Eigen::Matrix<T, KOut, 1>> out(io.out + i * io.out_stride);
    Eigen::Map<Eigen::Matrix<T, KOut, KIn>> jac(io.jacobian ? io.jacobian + i * KOut * KIn
                                                            : nullptr);
    auto* j = io.jacobian ? &jac : nullptr;
    if constexpr (kProject) {
      io.valid[i] = model.project(in, out, j);
    } else {
      io.valid[i] = model.unproject(in, out, j);
    }
  }
}

/// Points [begin, end) through the model's SIMD kernel, kSize at a time; the last partial
/// packet goes through a zero-padded copy.
template <int KIn, int KOut, bool kProject, bool kJac, class Model, class T>
void batch_simd(const Model& model, const BatchIo<T>& io, Eigen::Index begin, Eigen::Index end) {
  using P = simd::Pack<T>;
  constexpr int N = P::kSize;
  constexpr int KJ = KIn * KOut;
  const simd::Kernel<Model> kernel(model);
  const simd::Mask<T> params_ok = simd::Mask<T>::all(kernel.k.params_valid);
  P in[std::size_t(KIn)], out[std::size_t(KOut)], jac[std::size_t(KJ)];
  const auto block = [&](const T* from, Eigen::Index from_stride, T* to, Eigen::Index to_stride,
                         bool* valid, T* jac_to, int count) {
    simd::load_interleaved<KIn>(from, from_stride, in);
    simd::Mask<T> ok;
    if constexpr (kProject) {
      ok = kernel.template project<kJac>(in, out, jac);
    } else {
      ok = kernel.template unproject<kJac>(in, out, jac);
    }
    simd::store_interleaved<KOut>(out, to, to_stride);
    simd::store_mask(ok & params_ok, valid, count);
    if constexpr (kJac) simd::store_interleaved<KJ>(jac, jac_to, KJ);
  };
  Eigen::Index i = begin;
  for (; i + N <= end; i += N) {
    block(io.in + i * io.in_stride, io.in_stride, io.out + i * io.out_stride, io.out_stride,
          io.valid + i, kJac ? io.jacobian + i * KJ : nullptr, N);
  }
  if (i < end) {
    const int rest = int(end - i);
    alignas(64) T pad_in[std::size_t(KIn * N)] = {};
    alignas(64) T pad_out[std::size_t(KOut * N)];
    alignas(64) T pad_jac[std::size_t(kJac ? KJ * N : 1)];
    for (int r = 0; r < rest; ++r) {
      for (int c = 0; c < KIn; ++c) pad_in[r * KIn + c] = io.in[(i + r) * io.in_stride + c];
    }
    block(pad_in, KIn, pad_out, KOut, io.valid + i, pad_jac, rest);
    for (int r = 0; r < rest; ++r) {
      for (int c = 0; c < KOut; ++c) io.out[(i + r) * io.out_stride + c] = pad_out[r * KOut + c];
      if constexpr (kJac) {
        std::copy(pad_jac + r * KJ, pad_jac + (r + 1) * KJ, io.jacobian + (i + r) * KJ);
      }
    }
  }
}

/// f(begin, end) over [0, n), split into chunks over threads as `parallel` says.
template <class F>
void parallel_for(Eigen::Index n, const Parallel& parallel, const F& f) {
  Eigen::Index threads = parallel.threads > 0
                             ? parallel.threads
                             : std::max<Eigen::Index>(1, std::thread::hardware_concurrency());
  threads = std::min(threads, n / std::max<Eigen::Index>(1, parallel.min_points_per_thread));
  if (threads <= 1) {
    f(Eigen::Index(0), n);
    return;
  }
  // Chunks of whole 64-point blocks, so that only the last one has a partial packet.
  const Eigen::Index chunk = ((n + threads - 1) / threads + 63) / 64 * 64;
  std::vector<std::thread> pool;
  Eigen::Index begin = chunk;
  try {
    for (; begin < n; begin += chunk) pool.emplace_back(f, begin, std::min(n, begin + chunk));
  } catch (const std::system_error&) {
    // No more threads to be had: the calling thread does the rest.
    for (; begin < n; begin += chunk) f(begin, std::min(n, begin + chunk));
  }
  f(Eigen::Index(0), std::min(n, chunk));
  for (std::thread& t : pool) t.join();
}

template <int KIn, int KOut, bool kProject, class Camera, class T>
void batch_run(const Camera& camera, const BatchIo<T>& io, Eigen::Index n,
               const Parallel& parallel) {
  const auto run_model = [&](const auto& model) {
    using Model = std::decay_t<decltype(model)>;
    parallel_for(n, parallel, [&](Eigen::Index begin, Eigen::Index end) {
      if constexpr (kSimdModel<Model>) {
        if (io.jacobian) {
          batch_simd<KIn, KOut, kProject, true>(model, io, begin, end);
        } else {
          batch_simd<KIn, KOut, kProject, false>(model, io, begin, end);
        }
      } else {
        batch_scalar<KIn, KOut, kProject>(model, io, begin, end);
      }
    });
  };
  if constexpr (std::is_same_v<Camera, AnyCamera<T>>) {
    std::visit(run_model, camera.variant());
  } else {
    run_model(camera);
  }
}

inline void batch_check_size(const char* function, const char* what, Eigen::Index got,
                             Eigen::Index expected) {
  if (got != expected) {
    throw std::invalid_argument(std::string("fishproj::") + function + ": " + what + " has " +
                                std::to_string(got) + " columns, expected " +
                                std::to_string(expected));
  }
}

template <int KIn, int KOut, bool kProject, class Camera, class J, class T>
Eigen::Index batch_entry(const char* function, const Camera& camera,
                         const Eigen::Ref<const Eigen::Matrix<T, KIn, Eigen::Dynamic>>& in,
                         Eigen::Ref<Eigen::Matrix<T, KOut, Eigen::Dynamic>>& out,
                         Eigen::Ref<ValidMask>& valid, J jacobian, const Parallel& parallel) {
  const Eigen::Index n = in.cols();
  batch_check_size(function, kProject ? "uv" : "rays", out.cols(), n);
  batch_check_size(function, "valid", valid.size(), n);
  T* jac = nullptr;
  if constexpr (!std::is_same_v<J, std::nullptr_t>) {
    if (jacobian != nullptr) {
      if constexpr (std::is_same_v<J, Eigen::Map<Eigen::Matrix<T, KOut, Eigen::Dynamic>>*>) {
        batch_check_size(function, "the Jacobian map", jacobian->cols(), KIn * n);
      } else {
        jacobian->resize(KOut, KIn * n);
      }
      jac = jacobian->data();
    }
  }
  const BatchIo<T> io{in.data(),         in.outerStride(), out.data(),
                      out.outerStride(), valid.data(),     jac};
  if (n > 0) batch_run<KIn, KOut, kProject>(camera, io, n, parallel);
  return Eigen::Index(std::count(valid.data(), valid.data() + n, true));
}

}  // namespace detail

template <class Camera, class J, class>
Eigen::Index project_points(const Camera& camera,
                            const Eigen::Ref<const Points3<typename Camera::Scalar>>& points,
                            Eigen::Ref<Points2<typename Camera::Scalar>> uv,
                            Eigen::Ref<ValidMask> valid, J d_uv_d_point, const Parallel& parallel) {
  return detail::batch_entry<3, 2, true>("project_points", camera, points, uv, valid, d_uv_d_point,
                                         parallel);
}

template <class Camera, class J, class>
Eigen::Index unproject_points(const Camera& camera,
                              const Eigen::Ref<const Points2<typename Camera::Scalar>>& uv,
                              Eigen::Ref<Points3<typename Camera::Scalar>> rays,
                              Eigen::Ref<ValidMask> valid, J d_ray_d_uv, const Parallel& parallel) {
  return detail::batch_entry<2, 3, false>("unproject_points", camera, uv, rays, valid, d_ray_d_uv,
                                          parallel);
}

}  // namespace fishproj
