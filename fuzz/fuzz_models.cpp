// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// libFuzzer harness of every camera model, in float and double: scalar project / unproject
/// with and without Jacobians, and the batch functions (SIMD kernels of the build's target).
///
/// Input: byte 0 picks the model and scalar (kModels below, float then double); then the
/// model's parameters as raw bytes of T; then up to kMaxInputs records of three T, each one
/// 3D point (x, y, z) and one pixel (x, y). Raw bytes reach every value, subnormals, 1e300
/// and NaN among them; the seeds are ordinary cameras, points and pixels.
///
/// Contracts checked (any violation aborts, which libFuzzer reports):
///  - a true flag means finite outputs and finite Jacobians; a ray of unit length;
///  - the flag and the output do not depend on whether Jacobians are asked for;
///  - round trips: a valid pixel unprojected and projected again comes back, to a tolerance
///    relative to the pixel's magnitude and the conditioning (see round_trip_tolerance());
///  - the batch functions give the scalar flags, and outputs and Jacobians within a few ulps
///    of the scalar ones (they differ only through atan2 / sin / cos, see batch.hpp), or for a
///    Jacobian ill-conditioned in its input, within how far the scalar one moves 16 ulps away.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fishproj/camera/any_camera.hpp>
#include <fishproj/camera/batch.hpp>
#include <limits>
#include <string>
#include <tuple>
#include <type_traits>

namespace {

/// Every model under test, each in float and in double; a new model is one more entry.
template <template <class> class... M>
struct ModelList {
  static constexpr int kSize = sizeof...(M);
};
using kModels =
    ModelList<fishproj::Pinhole, fishproj::Equidistant, fishproj::DoubleSphere,
              fishproj::CentralCylindrical, fishproj::EquidistantCylindrical,
              fishproj::KannalaBrandt4, fishproj::UnifiedCamera, fishproj::ExtendedUnifiedCamera,
              fishproj::FieldOfView, fishproj::PinholeRadTan, fishproj::Omnidirectional>;

constexpr int kMaxInputs = 16;

[[noreturn]] void violation(const char* model, const char* scalar, const std::string& what) {
  std::fprintf(stderr, "contract violation, %s<%s>: %s\n", model, scalar, what.c_str());
  std::abort();
}

/// Reads raw bytes of T in order; zero once the input is used up.
class ByteReader {
 public:
  ByteReader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  template <class T>
  T next() {
    T x = T(0);
    if (pos_ + sizeof(T) <= size_) std::memcpy(&x, data_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return x;
  }
  std::size_t left() const { return pos_ < size_ ? size_ - pos_ : 0; }

 private:
  const std::uint8_t* data_;
  std::size_t size_, pos_ = 0;
};

template <class M>
double max_abs(const M& m) {
  return m.template cast<double>().cwiseAbs().maxCoeff();
}
/// The infinity norm (largest absolute row sum) of a Jacobian.
template <class M>
double norm_inf(const M& m) {
  return m.template cast<double>().cwiseAbs().rowwise().sum().maxCoeff();
}

/// Models whose u is an angle around the y axis, u = fx phi + cx with phi in [-pi, pi]: the
/// seam phi = +-pi behind the camera is one ray with two pixels, 2 pi fx apart.
template <class Model>
constexpr bool kSeam =
    std::is_same_v<Model, fishproj::CentralCylindrical<typename Model::Scalar>> ||
    std::is_same_v<Model, fishproj::EquidistantCylindrical<typename Model::Scalar>>;

/// Rays where a model's projection is known to lose more precision than its conditioning
/// accounts for, so that round trips through them are not checked: the double sphere's
/// k = xi d1 + z cancels where xi and z differ in sign and |k| < |p| / 2 (xi near -1, rays
/// near the axis), a relative error of eps |p| / |k| in k.
template <class Model, class V3>
bool imprecise_projection(const Model& cam, const V3& ray) {
  if constexpr (std::is_same_v<Model, fishproj::DoubleSphere<typename Model::Scalar>>) {
    const double xi = double(cam.params()[4]), z = double(ray[2]);
    const double d1 = ray.template cast<double>().norm(), k = xi * d1 + z;
    return xi * z < 0 && 2 * std::abs(k) < d1;
  } else {
    return false;
  }
}

template <class Model>
class Checker {
 public:
  using T = typename Model::Scalar;
  using V2 = Eigen::Matrix<T, 2, 1>;
  using V3 = Eigen::Matrix<T, 3, 1>;

  explicit Checker(const Model& cam)
      : cam_(cam),
        scalar_(std::is_same_v<T, float> ? "float" : "double"),
        eps_(double(std::numeric_limits<T>::epsilon())) {
    const auto& p = cam.params();
    c_ = std::max(std::abs(double(p[2])), std::abs(double(p[3])));
    f_ = std::max(double(p[0]), double(p[1]));
  }

  [[noreturn]] void fail(const std::string& what) const { violation(Model::kName, scalar_, what); }

  /// project with and without Jacobians; returns the flag, uv and d_uv_d_point.
  bool project(const V3& point, V2& uv, Eigen::Matrix<T, 2, 3>& d_uv_d_point) const {
    Eigen::Matrix<T, 2, Model::kNumParams> d_uv_d_params;
    const bool ok = cam_.project(point, uv, &d_uv_d_point, &d_uv_d_params);
    V2 plain;
    const bool ok_plain = cam_.project(point, plain);
    if (ok != ok_plain) fail("project's flag depends on the Jacobians asked for");
    if (ok && plain != uv) fail("project's uv depends on the Jacobians asked for");
    if (ok && !(uv.allFinite() && d_uv_d_point.allFinite() && d_uv_d_params.allFinite())) {
      fail("project returned true with a non-finite pixel or Jacobian");
    }
    return ok;
  }

  bool unproject(const V2& uv, V3& ray, Eigen::Matrix<T, 3, 2>& d_ray_d_uv) const {
    Eigen::Matrix<T, 3, Model::kNumParams> d_ray_d_params;
    const bool ok = cam_.unproject(uv, ray, &d_ray_d_uv, &d_ray_d_params);
    V3 plain;
    const bool ok_plain = cam_.unproject(uv, plain);
    if (ok != ok_plain) fail("unproject's flag depends on the Jacobians asked for");
    if (ok && plain != ray) fail("unproject's ray depends on the Jacobians asked for");
    if (ok && !(ray.allFinite() && d_ray_d_uv.allFinite() && d_ray_d_params.allFinite())) {
      fail("unproject returned true with a non-finite ray or Jacobian");
    }
    // A unit vector normalised by a chain of a few dozen roundings at most: 64 ulps.
    if (ok && !(std::abs(ray.template cast<double>().norm() - 1) <= 64 * eps_)) {
      fail("unproject returned true with a ray not of unit length");
    }
    return ok;
  }

  /// How far a pixel may move when unprojected and projected again. Unprojection starts from
  /// m = (uv - c) / f, which rounding moves by eps (|uv| + |c|) / f; the ray then carries that
  /// times |d ray / d m| plus its own rounding (a few ulps; KB4 accepts a Newton residual of
  /// 64 ulps of (1 + theta_d), i.e. 64 eps f (1 + |m|) |d ray / d uv|); projection amplifies
  /// the ray's error by |d uv / d point| (at the unit ray) and rounds once more. Hence
  ///   K eps [ |uv| + |c| + |d uv / d point| (1 + |d ray / d uv| (|uv| + |c| + f)) ],
  /// with K = 256: the 64 ulps of KB4's residual, and a factor 4 for the roundings of each
  /// direction. The product of the two Jacobians' norms is the round trip's condition
  /// number: large only where the model itself is ill-conditioned (DS's rim, KB4's fold).
  double round_trip_tolerance(const V2& uv, const Eigen::Matrix<T, 2, 3>& d_uv_d_point,
                              const Eigen::Matrix<T, 3, 2>& d_ray_d_uv) const {
    const double a = max_abs(uv) + c_;
    return 256 * eps_ * (a + norm_inf(d_uv_d_point) * (1 + norm_inf(d_ray_d_uv) * (a + f_)));
  }

  void round_trip(const V2& uv) const {
    V3 ray;
    Eigen::Matrix<T, 3, 2> d_ray_d_uv;
    if (!unproject(uv, ray, d_ray_d_uv)) return;
    V2 back;
    Eigen::Matrix<T, 2, 3> d_uv_d_point;
    // Pixels just outside the image of the projection's domain may unproject (DS documents
    // a sliver at its rim): their rays are rejected by project, and there is nothing to check.
    if (!project(ray, back, d_uv_d_point) || imprecise_projection(cam_, ray)) return;
    Eigen::Vector2d miss = (back - uv).template cast<double>();
    if constexpr (kSeam<Model>) {
      const double period = 2 * EIGEN_PI * double(cam_.params()[0]);
      miss[0] -= period * std::round(miss[0] / period);
    }
    const double error = miss.cwiseAbs().maxCoeff();
    const double tolerance = round_trip_tolerance(uv, d_uv_d_point, d_ray_d_uv);
    if (!(error <= tolerance)) {
      fail("round trip of pixel (" + std::to_string(double(uv[0])) + ", " +
           std::to_string(double(uv[1])) + ") misses by " + std::to_string(error) + " px, " +
           "tolerance " + std::to_string(tolerance));
    }
  }

  /// The batch result of one point against the scalar one: the same flag; outputs within
  /// 64 ulps of the pixel's (ray's) scale, Jacobians within 64 ulps of their largest entry plus
  /// their spread (below). 64: the batch code differs from the scalar only in atan2 / sin / cos
  /// (within an ulp, simd_math.hpp), which later operations amplify by at most the model's own
  /// few dozen.
  template <class A, class B, class JA, class JB, class Spread>
  void same_as_scalar(const char* what, bool ok_batch, bool ok_scalar, const A& out_batch,
                      const B& out_scalar, const JA& j_batch, const JB& j_scalar, double scale,
                      const Spread& spread) const {
    if (ok_batch != ok_scalar) fail(std::string(what) + ": batch flag differs from the scalar");
    if (!ok_scalar) return;
    if (!(max_abs((out_batch - out_scalar).eval()) <= 64 * eps_ * scale)) {
      fail(std::string(what) + ": batch output differs from the scalar");
    }
    const double miss = max_abs((j_batch - j_scalar).eval());
    if (!(miss <= 64 * eps_ * max_abs(j_scalar)) &&
        !(miss <= 64 * eps_ * max_abs(j_scalar) + spread())) {
      fail(std::string(what) + ": batch Jacobian differs from the scalar");
    }
  }

  /// How far the scalar Jacobian itself moves over inputs a few ulps away: each coordinate moved
  /// by 16 ulps and, for a point, its angle theta off the axis by 4 ulps of theta (the batch's
  /// atan2 is within an ulp of std's, which is within an ulp itself; a point at 90 degrees has
  /// a theta its coordinates hardly move). Where the Jacobian is ill-conditioned in its input
  /// the batch's differences are amplified as much: KB4 where the polynomial's slope
  /// 1 + 3 k1 theta^2 + ... + 9 k4 theta^8 cancels (k1 = -0.3, k4 = 1e-3 at 119 degrees, to
  /// 0.04; k4 = -0.0028 at 90 degrees, to 0.06) moves 100 to 360 ulps per ulp of theta. A batch
  /// Jacobian within that much of the scalar is the Jacobian of an input a few ulps away.
  template <class V, class J, class Eval>
  double spread(const V& input, const J& j, const Eval& eval) const {
    double worst = 0;
    const auto at = [&](const V& moved) {
      J j_moved;
      if (moved.allFinite() && eval(moved, j_moved)) {
        worst = std::max(worst, max_abs((j_moved - j).eval()));
      }
    };
    for (int k = 0; k < input.size(); ++k) {
      for (const double sign : {-1.0, 1.0}) {
        V moved = input;
        moved[k] = T(double(input[k]) * (1 + sign * 16 * eps_));
        at(moved);
      }
    }
    if constexpr (V::SizeAtCompileTime == 3) {
      const Eigen::Vector3d p = input.template cast<double>();
      const double rho = p.template head<2>().norm(), d = p.norm();
      const double theta = std::atan2(rho, p[2]);
      for (const double sign : {-1.0, 1.0}) {
        const double moved_theta = theta * (1 + sign * 4 * eps_);
        const double scale = rho > 0 ? d * std::sin(moved_theta) / rho : 0;
        at(Eigen::Vector3d(p[0] * scale, p[1] * scale, d * std::cos(moved_theta))
               .template cast<T>()
               .eval());
      }
    }
    return worst;
  }

  void run(ByteReader& in) const {
    const int n = int(std::min<std::size_t>(in.left() / (3 * sizeof(T)), kMaxInputs));
    fishproj::Points3<T> points(3, n);
    fishproj::Points2<T> pixels(2, n);
    for (int i = 0; i < n; ++i) {
      for (int r = 0; r < 3; ++r) points(r, i) = in.next<T>();
      pixels.col(i) = points.col(i).template head<2>();
    }

    fishproj::Points2<T> uv(2, n), uv_b(2, n), d_uv_b;
    fishproj::Points3<T> rays(3, n), rays_b(3, n), d_ray_b;
    fishproj::ValidMask ok_p(n), ok_u(n), ok_pb(n), ok_ub(n), ok_plain(n);
    std::vector<Eigen::Matrix<T, 2, 3>> d_uv(static_cast<std::size_t>(n));
    std::vector<Eigen::Matrix<T, 3, 2>> d_ray(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      V2 u;
      V3 ray;
      ok_p(i) = project(points.col(i), u, d_uv[std::size_t(i)]);
      uv.col(i) = u;
      if (ok_p(i)) round_trip(u);
      ok_u(i) = unproject(pixels.col(i), ray, d_ray[std::size_t(i)]);
      rays.col(i) = ray;
      round_trip(pixels.col(i));
    }

    const auto count = [](const fishproj::ValidMask& m) { return Eigen::Index(m.count()); };
    if (fishproj::project_points(cam_, points, uv_b, ok_pb, &d_uv_b) != count(ok_pb)) {
      fail("project_points' count differs from its flags");
    }
    fishproj::Points2<T> uv_plain(2, n);
    fishproj::project_points(cam_, points, uv_plain, ok_plain);
    if ((ok_plain != ok_pb).any()) fail("project_points' flags depend on the Jacobians");
    for (int i = 0; i < n; ++i) {
      const V3 point = points.col(i);
      same_as_scalar("project_points", ok_pb(i), ok_p(i), uv_b.col(i), uv.col(i),
                     d_uv_b.template middleCols<3>(3 * i), d_uv[std::size_t(i)],
                     max_abs(uv.col(i)) + c_ + f_, [&] {
                       return spread(point, d_uv[std::size_t(i)],
                                     [&](const V3& p, Eigen::Matrix<T, 2, 3>& j) {
                                       V2 u;
                                       return cam_.project(p, u, &j);
                                     });
                     });
    }
    if (fishproj::unproject_points(cam_, pixels, rays_b, ok_ub, &d_ray_b) != count(ok_ub)) {
      fail("unproject_points' count differs from its flags");
    }
    fishproj::Points3<T> rays_plain(3, n);
    fishproj::unproject_points(cam_, pixels, rays_plain, ok_plain);
    if ((ok_plain != ok_ub).any()) fail("unproject_points' flags depend on the Jacobians");
    for (int i = 0; i < n; ++i) {
      const V2 pixel = pixels.col(i);
      same_as_scalar("unproject_points", ok_ub(i), ok_u(i), rays_b.col(i), rays.col(i),
                     d_ray_b.template middleCols<2>(2 * i), d_ray[std::size_t(i)], 1.0, [&] {
                       return spread(pixel, d_ray[std::size_t(i)],
                                     [&](const V2& u, Eigen::Matrix<T, 3, 2>& j) {
                                       V3 ray;
                                       return cam_.unproject(u, ray, &j);
                                     });
                     });
    }
  }

 private:
  Model cam_;
  const char* scalar_;
  double eps_, c_ = 0, f_ = 0;
};

template <class Model>
void fuzz_model(ByteReader& in) {
  using T = typename Model::Scalar;
  typename Model::Params params;
  for (int i = 0; i < Model::kNumParams; ++i) params[i] = in.next<T>();
  const Model cam(params);
  if (!cam.params_valid()) {
    // Invalid parameters: every flag false (the scalar functions check them themselves).
    Eigen::Matrix<T, 2, 1> uv;
    Eigen::Matrix<T, 3, 1> ray;
    if (cam.project(Eigen::Matrix<T, 3, 1>(T(0), T(0), T(1)), uv) ||
        cam.unproject(Eigen::Matrix<T, 2, 1>(T(0), T(0)), ray)) {
      violation(Model::kName, "", "true flag with invalid parameters");
    }
    return;
  }
  Checker<Model>(cam).run(in);
}

/// Calls fuzz_model for entry `index` of the list: models in float, then in double.
template <template <class> class... M>
void dispatch(ModelList<M...>, int index, ByteReader& in) {
  int i = 0;
  const auto one = [&](auto tag) {
    if (i++ == index) fuzz_model<typename decltype(tag)::type>(in);
  };
  (one(std::common_type<M<float>>{}), ...);
  (one(std::common_type<M<double>>{}), ...);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  ByteReader in(data + 1, size - 1);
  dispatch(kModels(), data[0] % (2 * kModels::kSize), in);
  return 0;
}
