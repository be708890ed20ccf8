// Projection throughput: every model x float/double x {scalar loop, batch} x {no Jacobian,
// point Jacobian}, on a cache-resident 4096-point batch and a 1M-point stream, with the peers a
// user would pick instead in the same binary (OpenCV fisheye / omnidir / pinhole, a
// basalt-style scalar double-sphere loop) and a plain copy of the stream's bytes (the memory
// floor). Outputs go to memory that the benchmark clobbers, so nothing is optimised away; every
// benchmark sets items processed, so items/s is points per second.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstring>
#include <fishproj/fishproj.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <random>
#include <vector>
#if __has_include(<opencv2/ccalib/omnidir.hpp>)
#include <opencv2/ccalib/omnidir.hpp>
#define FISHPROJ_BENCH_OMNIDIR 1
#endif

#include "lenses.hpp"

namespace {

using Eigen::Index;
constexpr Index kBatch = 4096;
constexpr Index kStream = Index(1) << 20;

// ---------------------------------------------------------------------------------------------
// Cameras and points over each model's field of view.

template <class T>
Eigen::Matrix<T, 4, 1> intrinsics() {
  const auto& k = fishproj::examples::lens("mv_2p4mp_195").ds;
  return Eigen::Matrix<T, 4, 1>(T(k[0]), T(k[1]), T(k[2]), T(k[3]));
}

/// The parameters after fx fy cx cy of the UCM, EUCM, FOV, radtan and omni cameras here.
template <class Model>
std::vector<double> model_extras() {
  using T = typename Model::Scalar;
  if constexpr (std::is_same_v<Model, fishproj::UnifiedCamera<T>>) return {0.6};
  if constexpr (std::is_same_v<Model, fishproj::ExtendedUnifiedCamera<T>>) return {0.6, 1.1};
  if constexpr (std::is_same_v<Model, fishproj::FieldOfView<T>>) return {0.93};
  if constexpr (std::is_same_v<Model, fishproj::PinholeRadTan<T>>) {
    return {-0.25, 0.08, 1e-3, -5e-4, 0.0};  // k1 k2 p1 p2 k3
  }
  if constexpr (std::is_same_v<Model, fishproj::Omnidirectional<T>>) {
    return {0.8, -0.1, 0.05, 1e-3, -5e-4};  // xi k1 k2 p1 p2
  }
  return {};
}

template <class Model>
Model make_camera() {
  using T = typename Model::Scalar;
  if constexpr (std::is_same_v<Model, fishproj::DoubleSphere<T>>) {
    return fishproj::examples::lens("mv_2p4mp_195").camera<T>();
  } else if constexpr (std::is_same_v<Model, fishproj::KannalaBrandt4<T>>) {
    typename Model::Params p;
    p.template head<4>() = intrinsics<T>();
    p.template tail<4>() << T(0.02), T(-0.004), T(0.0006), T(-0.00004);
    return Model(p);
  } else if constexpr (Model::kNumParams == 4) {
    return Model(intrinsics<T>());
  } else {
    // The new models with plausible wide-angle values (and the radtan / omni distortion the
    // OpenCV peers below take too).
    typename Model::Params p;
    p.template head<4>() = intrinsics<T>();
    const std::vector<double> extra = model_extras<Model>();
    for (std::size_t i = 0; i < extra.size(); ++i) p[Index(4 + i)] = T(extra[i]);
    return Model(p);
  }
}

/// Points at depths 0.5..5 along directions spread over the model's field of view: a cap of
/// 60 deg (pinhole) or 95 deg (fisheye models) around the axis; azimuth +-100 deg and
/// elevation +-50 deg (CC), +-170 / +-80 deg (EC).
template <class Model>
fishproj::Points3<typename Model::Scalar> make_points(Index n) {
  using T = typename Model::Scalar;
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> unit(0.0, 1.0), depth(0.5, 5.0);
  const double deg = M_PI / 180.0;
  const bool cylindrical = std::is_same_v<Model, fishproj::CentralCylindrical<T>> ||
                           std::is_same_v<Model, fishproj::EquidistantCylindrical<T>>;
  const bool ec = std::is_same_v<Model, fishproj::EquidistantCylindrical<T>>;
  const bool pinhole = std::is_same_v<Model, fishproj::Pinhole<T>> ||
                       std::is_same_v<Model, fishproj::PinholeRadTan<T>>;
  const double cap = pinhole ? 60 * deg : 95 * deg;
  fishproj::Points3<T> points(3, n);
  for (Index i = 0; i < n; ++i) {
    Eigen::Vector3d d;
    if (cylindrical) {
      const double az = (2 * unit(rng) - 1) * (ec ? 170 : 100) * deg;
      const double el = (2 * unit(rng) - 1) * (ec ? 80 : 50) * deg;
      d << std::sin(az) * std::cos(el), std::sin(el), std::cos(az) * std::cos(el);
    } else {
      const double cos_theta = 1 - unit(rng) * (1 - std::cos(cap));  // uniform on the cap
      const double phi = 2 * M_PI * unit(rng);
      const double sin_theta = std::sqrt(1 - cos_theta * cos_theta);
      d << sin_theta * std::cos(phi), sin_theta * std::sin(phi), cos_theta;
    }
    points.col(i) = (d * depth(rng)).cast<T>();
  }
  return points;
}

/// K x n values at a distinct offset into their own allocation, so that the arrays of one
/// benchmark never sit at the same address modulo 4 KiB (loads of one and stores to another
/// would then falsely alias).
template <class T, int K>
struct Buffer {
  std::vector<T> storage;
  Eigen::Map<Eigen::Matrix<T, K, Eigen::Dynamic>> m;
  Buffer(Index n, int slot)
      : storage(std::size_t(K * n + 1024)), m(storage.data() + 16 + slot * 272 / sizeof(T), K, n) {}
};

template <class T>
void clobber(const T* p) {
  benchmark::DoNotOptimize(p);
  benchmark::ClobberMemory();
}

// ---------------------------------------------------------------------------------------------
// fishproj: scalar loop and batch.

template <class Model>
void BM_Project(benchmark::State& state, bool batch) {
  using T = typename Model::Scalar;
  const Index n = state.range(0);
  const bool jac = state.range(1) != 0;
  const Model cam = make_camera<Model>();
  Buffer<T, 3> points(n, 0);
  points.m = make_points<Model>(n);
  Buffer<T, 2> uv(n, 1);
  fishproj::ValidMask valid(n);
  fishproj::Points2<T> d_uv_d_point(2, 3 * n);
  for (auto _ : state) {
    if (batch) {
      if (jac) {
        fishproj::project_points(cam, points.m, uv.m, valid, &d_uv_d_point);
      } else {
        fishproj::project_points(cam, points.m, uv.m, valid);
      }
    } else {
      for (Index i = 0; i < n; ++i) {
        auto uv_i = uv.m.col(i);
        if (jac) {
          Eigen::Matrix<T, 2, 3> j;
          valid[i] = cam.project(points.m.col(i), uv_i, &j);
          d_uv_d_point.template middleCols<3>(3 * i) = j;
        } else {
          valid[i] = cam.project(points.m.col(i), uv_i);
        }
      }
    }
    clobber(uv.m.data());
    clobber(valid.data());
    clobber(d_uv_d_point.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
}

template <class Model>
void BM_Unproject(benchmark::State& state, bool batch) {
  using T = typename Model::Scalar;
  const Index n = state.range(0);
  const bool jac = state.range(1) != 0;
  const Model cam = make_camera<Model>();
  Buffer<T, 2> uv(n, 0);
  {
    fishproj::ValidMask ok(n);
    fishproj::project_points(cam, make_points<Model>(n), uv.m, ok);
  }
  Buffer<T, 3> rays(n, 1);
  fishproj::ValidMask valid(n);
  fishproj::Points3<T> d_ray_d_uv(3, 2 * n);
  for (auto _ : state) {
    if (batch) {
      if (jac) {
        fishproj::unproject_points(cam, uv.m, rays.m, valid, &d_ray_d_uv);
      } else {
        fishproj::unproject_points(cam, uv.m, rays.m, valid);
      }
    } else {
      for (Index i = 0; i < n; ++i) {
        auto ray_i = rays.m.col(i);
        if (jac) {
          Eigen::Matrix<T, 3, 2> j;
          valid[i] = cam.unproject(uv.m.col(i), ray_i, &j);
          d_ray_d_uv.template middleCols<2>(2 * i) = j;
        } else {
          valid[i] = cam.unproject(uv.m.col(i), ray_i);
        }
      }
    }
    clobber(rays.m.data());
    clobber(valid.data());
    clobber(d_ray_d_uv.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
}

void sizes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"n", "jac"});
  for (const Index n : {kBatch, kStream}) {
    for (const int jac : {0, 1}) b->Args({n, jac});
  }
}

template <class Model>
void register_model(const char* name) {
  for (const bool batch : {false, true}) {
    const std::string kind = batch ? "Batch" : "Scalar";
    benchmark::RegisterBenchmark(("Project" + kind + "<" + name + ">").c_str(), BM_Project<Model>,
                                 batch)
        ->Apply(sizes);
    benchmark::RegisterBenchmark(("Unproject" + kind + "<" + name + ">").c_str(),
                                 BM_Unproject<Model>, batch)
        ->Apply(sizes);
  }
}

/// Projection with 4 threads over the stream (Parallel), for the DS float model.
void BM_ProjectBatchThreads(benchmark::State& state) {
  using Model = fishproj::DoubleSphere<float>;
  const Index n = kStream;
  const Model cam = make_camera<Model>();
  Buffer<float, 3> points(n, 0);
  points.m = make_points<Model>(n);
  Buffer<float, 2> uv(n, 1);
  fishproj::ValidMask valid(n);
  for (auto _ : state) {
    fishproj::project_points(cam, points.m, uv.m, valid,
                             fishproj::Parallel{int(state.range(0)), 1 << 16});
    clobber(uv.m.data());
    clobber(valid.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_ProjectBatchThreads)->ArgName("threads")->Arg(2)->UseRealTime();

// ---------------------------------------------------------------------------------------------
// The memory floor: copying the stream's (and the batch's) input bytes.

void BM_CopyPointBytes(benchmark::State& state) {
  const Index n = state.range(0);
  Buffer<float, 3> from(n, 0), to(n, 1);
  from.m.setOnes();
  for (auto _ : state) {
    std::memcpy(to.m.data(), from.m.data(), sizeof(float) * 3 * std::size_t(n));
    clobber(to.m.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
  state.SetBytesProcessed(state.iterations() * n * Index(sizeof(float) * 3));
}
BENCHMARK(BM_CopyPointBytes)->ArgName("n")->Arg(kBatch)->Arg(kStream);

// ---------------------------------------------------------------------------------------------
// A careful scalar double sphere as basalt-headers writes it (per point, fixed-size Eigen,
// double; w1 / w2 per call and an early return, as basalt's DoubleSphereCamera::project).

bool basalt_ds_project(const Eigen::Matrix<double, 6, 1>& param, const Eigen::Vector3d& p3d,
                       Eigen::Vector2d& proj) {
  const double &fx = param[0], &fy = param[1], &cx = param[2], &cy = param[3];
  const double &xi = param[4], &alpha = param[5];
  const double &x = p3d[0], &y = p3d[1], &z = p3d[2];
  const double xx = x * x, yy = y * y, zz = z * z;
  const double r2 = xx + yy;
  const double d1 = std::sqrt(r2 + zz);
  const double w1 = alpha > 0.5 ? (1 - alpha) / alpha : alpha / (1 - alpha);
  const double w2 = (w1 + xi) / std::sqrt(2 * w1 * xi + xi * xi + 1);
  if (z <= -w2 * d1) return false;
  const double k = xi * d1 + z;
  const double d2 = std::sqrt(r2 + k * k);
  const double norm = alpha * d2 + (1 - alpha) * k;
  proj[0] = fx * x / norm + cx;
  proj[1] = fy * y / norm + cy;
  return true;
}

bool basalt_ds_unproject(const Eigen::Matrix<double, 6, 1>& param, const Eigen::Vector2d& proj,
                         Eigen::Vector3d& p3d) {
  const double &fx = param[0], &fy = param[1], &cx = param[2], &cy = param[3];
  const double &xi = param[4], &alpha = param[5];
  const double mx = (proj[0] - cx) / fx, my = (proj[1] - cy) / fy;
  const double r2 = mx * mx + my * my;
  if (alpha > 0.5 && r2 >= 1 / (2 * alpha - 1)) return false;
  const double xi2_2 = alpha * alpha, xi1_2 = xi * xi;
  const double sqrt2 = std::sqrt(1 - (2 * alpha - 1) * r2);
  const double norm2 = alpha * sqrt2 + 1 - alpha;
  const double mz = (1 - xi2_2 * r2) / norm2;
  const double mz2 = mz * mz;
  const double norm1 = mz2 + r2;
  const double sqrt1 = std::sqrt(mz2 + (1 - xi1_2) * r2);
  const double k = (mz * xi + sqrt1) / norm1;
  p3d = Eigen::Vector3d(k * mx, k * my, k * mz - xi);
  return true;
}

void BM_BasaltStyleDsProject(benchmark::State& state) {
  const Index n = state.range(0);
  const auto param = fishproj::examples::lens("mv_2p4mp_195").params();
  const fishproj::Points3<double> points = make_points<fishproj::DoubleSphere<double>>(n);
  fishproj::Points2<double> uv(2, n);
  fishproj::ValidMask valid(n);
  for (auto _ : state) {
    for (Index i = 0; i < n; ++i) {
      Eigen::Vector2d p = Eigen::Vector2d::Zero();
      valid[i] = basalt_ds_project(param, points.col(i), p);
      uv.col(i) = p;
    }
    clobber(uv.data());
    clobber(valid.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_BasaltStyleDsProject)->ArgName("n")->Arg(kBatch);

void BM_BasaltStyleDsUnproject(benchmark::State& state) {
  const Index n = state.range(0);
  const auto cam = fishproj::examples::lens("mv_2p4mp_195").camera<double>();
  fishproj::Points2<double> uv(2, n);
  fishproj::ValidMask valid(n);
  fishproj::project_points(cam, make_points<fishproj::DoubleSphere<double>>(n), uv, valid);
  fishproj::Points3<double> rays(3, n);
  for (auto _ : state) {
    for (Index i = 0; i < n; ++i) {
      Eigen::Vector3d r = Eigen::Vector3d::Zero();
      valid[i] = basalt_ds_unproject(cam.params(), uv.col(i), r);
      rays.col(i) = r;
    }
    clobber(rays.data());
    clobber(valid.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_BasaltStyleDsUnproject)->ArgName("n")->Arg(kBatch);

// ---------------------------------------------------------------------------------------------
// OpenCV: fisheye (equidistant with k = 0), omnidir (unified / Mei), pinhole. Double, as
// OpenCV computes.

cv::Matx33d opencv_k() {
  const auto k = intrinsics<double>();
  return cv::Matx33d(k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1);
}

std::vector<cv::Point3d> opencv_points(Index n, bool pinhole) {
  const fishproj::Points3<double> p = pinhole ? make_points<fishproj::Pinhole<double>>(n)
                                              : make_points<fishproj::Equidistant<double>>(n);
  std::vector<cv::Point3d> out(std::size_t(p.cols()));
  for (Index i = 0; i < p.cols(); ++i) out[std::size_t(i)] = {p(0, i), p(1, i), p(2, i)};
  return out;
}

/// The pixels of a model's unprojection benchmark (its projections of its benchmark points).
template <class Model>
std::vector<cv::Point2d> opencv_pixels(Index n) {
  fishproj::Points2<double> uv(2, n);
  fishproj::ValidMask ok(n);
  fishproj::project_points(make_camera<Model>(), make_points<Model>(n), uv, ok);
  std::vector<cv::Point2d> out(static_cast<std::size_t>(n));
  for (Index i = 0; i < n; ++i) out[std::size_t(i)] = {uv(0, i), uv(1, i)};
  return out;
}

void BM_OpenCvFisheyeProjectPoints(benchmark::State& state) {
  const auto points = opencv_points(state.range(0), false);
  std::vector<cv::Point2d> uv;
  const cv::Vec4d d(0, 0, 0, 0);
  for (auto _ : state) {
    cv::fisheye::projectPoints(points, uv, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), opencv_k(), d);
    clobber(uv.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_OpenCvFisheyeProjectPoints)->ArgName("n")->Arg(kBatch);

void BM_OpenCvFisheyeUndistortPoints(benchmark::State& state) {
  const auto points = opencv_points(state.range(0), false);
  std::vector<cv::Point2d> uv, undistorted;
  const cv::Vec4d d(0, 0, 0, 0);
  cv::fisheye::projectPoints(points, uv, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), opencv_k(), d);
  for (auto _ : state) {
    cv::fisheye::undistortPoints(uv, undistorted, opencv_k(), d);
    clobber(undistorted.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_OpenCvFisheyeUndistortPoints)->ArgName("n")->Arg(kBatch);

#if defined(FISHPROJ_BENCH_OMNIDIR)
void BM_OpenCvOmnidirProjectPoints(benchmark::State& state) {
  const auto points = opencv_points(state.range(0), false);
  std::vector<cv::Point2d> uv;
  const cv::Matx14d d(0, 0, 0, 0);
  const cv::Mat object(points, false), rvec = cv::Mat::zeros(3, 1, CV_64F),
                                       tvec = cv::Mat::zeros(3, 1, CV_64F);
  for (auto _ : state) {
    cv::omnidir::projectPoints(object.reshape(3, 1), uv, rvec, tvec, opencv_k(), 0.8, d);
    clobber(uv.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_OpenCvOmnidirProjectPoints)->ArgName("n")->Arg(kBatch);

/// cv::omnidir::projectPoints with the distortion of the Omnidirectional camera benchmarked
/// above (xi = 0.8, k1 k2 p1 p2).
void BM_OpenCvOmnidirProjectPointsDistorted(benchmark::State& state) {
  const auto points = opencv_points(state.range(0), false);
  std::vector<cv::Point2d> uv;
  const auto e = model_extras<fishproj::Omnidirectional<double>>();
  const cv::Matx14d d(e[1], e[2], e[3], e[4]);
  const cv::Mat object(points, false), rvec = cv::Mat::zeros(3, 1, CV_64F),
                                       tvec = cv::Mat::zeros(3, 1, CV_64F);
  for (auto _ : state) {
    cv::omnidir::projectPoints(object.reshape(3, 1), uv, rvec, tvec, opencv_k(), e[0], d);
    clobber(uv.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_OpenCvOmnidirProjectPointsDistorted)->ArgName("n")->Arg(kBatch);

/// cv::omnidir::undistortPoints of the pixels that UnprojectBatch<Omni,double> unprojects (the
/// Omnidirectional camera's projections of its benchmark points), to normalised coordinates.
void BM_OpenCvOmnidirUndistortPoints(benchmark::State& state) {
  const auto e = model_extras<fishproj::Omnidirectional<double>>();
  const auto uv = opencv_pixels<fishproj::Omnidirectional<double>>(state.range(0));
  const cv::Matx14d d(e[1], e[2], e[3], e[4]);
  const cv::Mat distorted(uv, false);
  cv::Mat undistorted;
  for (auto _ : state) {
    cv::omnidir::undistortPoints(distorted.reshape(2, 1), undistorted, opencv_k(), d, e[0],
                                 cv::Matx33d::eye());
    clobber(undistorted.data);
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_OpenCvOmnidirUndistortPoints)->ArgName("n")->Arg(kBatch);
#endif

/// cv::projectPoints with the distortion of the PinholeRadTan camera benchmarked above.
void BM_OpenCvProjectPointsRadTan(benchmark::State& state) {
  const auto points = opencv_points(state.range(0), true);
  std::vector<cv::Point2d> uv;
  const auto e = model_extras<fishproj::PinholeRadTan<double>>();
  const std::vector<double> d(e.begin(), e.end());  // OpenCV's order: k1 k2 p1 p2 k3
  for (auto _ : state) {
    cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), opencv_k(), d, uv);
    clobber(uv.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_OpenCvProjectPointsRadTan)->ArgName("n")->Arg(kBatch);

/// cv::undistortPoints (its default: 5 fixed-point steps, no convergence test) of the pixels
/// that UnprojectBatch<RadTan,double> unprojects.
void BM_OpenCvUndistortPointsRadTan(benchmark::State& state) {
  const auto e = model_extras<fishproj::PinholeRadTan<double>>();
  const std::vector<double> d(e.begin(), e.end());
  const auto uv = opencv_pixels<fishproj::PinholeRadTan<double>>(state.range(0));
  std::vector<cv::Point2d> undistorted;
  for (auto _ : state) {
    cv::undistortPoints(uv, undistorted, opencv_k(), d);
    clobber(undistorted.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_OpenCvUndistortPointsRadTan)->ArgName("n")->Arg(kBatch);

void BM_OpenCvProjectPoints(benchmark::State& state) {
  const auto points = opencv_points(state.range(0), true);
  std::vector<cv::Point2d> uv;
  for (auto _ : state) {
    cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), opencv_k(), cv::noArray(),
                      uv);
    clobber(uv.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_OpenCvProjectPoints)->ArgName("n")->Arg(kBatch);

const bool registered = [] {
  register_model<fishproj::DoubleSphere<float>>("DS,float");
  register_model<fishproj::DoubleSphere<double>>("DS,double");
  register_model<fishproj::Pinhole<float>>("PH,float");
  register_model<fishproj::Pinhole<double>>("PH,double");
  register_model<fishproj::Equidistant<float>>("EF,float");
  register_model<fishproj::Equidistant<double>>("EF,double");
  register_model<fishproj::CentralCylindrical<float>>("CC,float");
  register_model<fishproj::CentralCylindrical<double>>("CC,double");
  register_model<fishproj::EquidistantCylindrical<float>>("EC,float");
  register_model<fishproj::EquidistantCylindrical<double>>("EC,double");
  register_model<fishproj::KannalaBrandt4<float>>("KB4,float");
  register_model<fishproj::KannalaBrandt4<double>>("KB4,double");
  register_model<fishproj::UnifiedCamera<float>>("UCM,float");
  register_model<fishproj::UnifiedCamera<double>>("UCM,double");
  register_model<fishproj::ExtendedUnifiedCamera<float>>("EUCM,float");
  register_model<fishproj::ExtendedUnifiedCamera<double>>("EUCM,double");
  register_model<fishproj::FieldOfView<float>>("FOV,float");
  register_model<fishproj::FieldOfView<double>>("FOV,double");
  register_model<fishproj::PinholeRadTan<float>>("RadTan,float");
  register_model<fishproj::PinholeRadTan<double>>("RadTan,double");
  register_model<fishproj::Omnidirectional<float>>("Omni,float");
  register_model<fishproj::Omnidirectional<double>>("Omni,double");
  return true;
}();

}  // namespace
