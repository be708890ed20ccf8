// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Pieces shared by every camera model: compile-time optional Jacobians, finiteness tests
/// that work for float, double and ceres::Jet, thresholds as functions of the scalar, and the
/// affine "intrinsics" step (pixels <-> normalised coordinates) that all models of the
/// pinhole family share.
///
/// Pixel convention (everywhere in fishproj): the centre of the top-left pixel is (0, 0), as in
/// OpenCV; u grows to the right, v grows downwards.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <limits>
#include <type_traits>

namespace fishproj {
namespace detail {

/// True when a Jacobian argument type is a real pointer rather than the default nullptr_t.
template <class J>
inline constexpr bool kJacobianType = !std::is_same_v<std::decay_t<J>, std::nullptr_t>;

/// True when the caller asked for this Jacobian: a pointer type that is also non-null at run
/// time (Ceres hands out null pointers for blocks it does not need).
template <class J>
inline bool wants(J jacobian) {
  if constexpr (kJacobianType<J>) {
    return jacobian != nullptr;
  } else {
    return false;
  }
}

/// *jacobian = value when the caller passed a Jacobian pointer; nothing for nullptr_t.
template <class J, class M>
inline void assign(J jacobian, const M& value) {
  if constexpr (kJacobianType<J>) *jacobian = value;
}

/// Compile-time shape check of a Jacobian pointer: rows x cols, or Dynamic in either.
template <int Rows, int Cols, class J>
constexpr void check_jacobian_shape() {
  if constexpr (kJacobianType<J>) {
    static_assert(std::is_pointer_v<std::decay_t<J>>, "Jacobian arguments are pointers");
    using M = std::remove_cv_t<std::remove_pointer_t<std::decay_t<J>>>;
    static_assert(M::RowsAtCompileTime == Rows || M::RowsAtCompileTime == Eigen::Dynamic,
                  "Jacobian has the wrong number of rows");
    static_assert(M::ColsAtCompileTime == Cols || M::ColsAtCompileTime == Eigen::Dynamic,
                  "Jacobian has the wrong number of columns");
  }
}

/// isfinite for any scalar: unqualified so that ceres::isfinite(Jet) is found by ADL
/// (for a Jet it checks the scalar part).
template <class T>
inline bool is_finite(const T& x) {
  using std::isfinite;
  return isfinite(x);
}

template <class Derived>
inline bool all_finite(const Eigen::MatrixBase<Derived>& m) {
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    if (!is_finite(m.derived().coeff(i))) return false;
  }
  return true;
}

/// Machine epsilon of T (for a Jet, that of its scalar part).
template <class T>
inline T epsilon() {
  return T(Eigen::NumTraits<T>::epsilon());
}

/// True when n2, the squared norm of a 3D point, lies where every square a model forms from
/// the point's coordinates, and every entry of its Jacobians, is a finite normal number:
/// min / eps^2 <= n2 <= max * eps (for double |p| in [7e-139, 1e146], for float
/// [1e-12, 6e15]). Outside it squares under- or overflow and a result would silently lose
/// its precision or become infinite, so such points are invalid. False for NaN and Inf.
template <class T>
inline bool point_norm2_in_range(const T& n2) {
  const T eps = epsilon<T>();
  return n2 >= T(std::numeric_limits<T>::min()) / (eps * eps) &&
         n2 <= T(std::numeric_limits<T>::max()) * eps;
}

/// True when r2, the squared norm of normalised image coordinates, is small enough for the
/// terms formed from it, up to r2^2 and down to 1 / r^3 (in the DS Jacobian), to be finite
/// normal numbers: r2 <= sqrt(max) (for double |m| <= 1e77, for float 4e9). False for NaN and
/// Inf.
template <class T>
inline bool image_norm2_in_range(const T& r2) {
  using std::sqrt;
  return r2 <= sqrt(T(std::numeric_limits<T>::max()));
}

/// The square of the threshold below which a model switches to a series near a removable
/// singularity: sqrt(eps), so that the first neglected term (of order threshold^3) is far
/// below one ulp for float and double alike.
template <class T>
inline T series_threshold_sq() {
  using std::sqrt;
  return sqrt(epsilon<T>());
}

/// The off-axis angle of a point, for the models whose image radius is a function of
/// theta = atan2(rho, z), rho = sqrt(x^2 + y^2) (equidistant, Kannala-Brandt, field of view):
/// g = theta / rho and what the derivative of g (x, y) needs, d(g x, g y)/d(x, y) =
/// g I + w q q^T (and dg/dz = -1 / |p|^2). Where (rho / z)^2 < sqrt(eps) in front of the camera
/// (`series`), g comes from the series g = (1 - t/3 + t^2/5) / z, t = rho^2 / z^2 (sqrt(rho^2)
/// would give NaN derivatives at rho = 0, and z / |p|^2 - g cancels), q = (x, y) / z and
/// w = (-2/3 + 4t/5) / z; elsewhere q = (x, y) / rho and w = z / |p|^2 - g. q keeps the
/// Jacobian free of the 1 / rho^2 that would overflow near the axis of small points.
/// r = dtheta / drho = z / |p|^2, the radial slope, in both cases.
template <class T>
struct OffAxis {
  T g;          ///< theta / rho
  T theta2;     ///< theta^2
  T w;          ///< see above
  T q0, q1;     ///< (x, y) / s, with s = z near the axis and s = rho elsewhere
  T gs2;        ///< (g s)^2
  T r;          ///< dtheta / drho = z / |p|^2
  bool series;  ///< the near-axis series (q = (x, y) / z), else q is a unit vector
};

template <class T>
inline OffAxis<T> off_axis(const T& x, const T& y, const T& z) {
  using std::atan2;
  using std::sqrt;
  const T rho2 = x * x + y * y, z2 = z * z;
  OffAxis<T> a;
  a.r = z / (rho2 + z2);
  a.series = z > T(0) && rho2 < series_threshold_sq<T>() * z2;
  if (a.series) {
    const T t = rho2 / z2;
    const T z_inv = T(1) / z;
    a.g = z_inv * (T(1) + t * (T(-1) / T(3) + t / T(5)));
    a.w = z_inv * (T(-2) / T(3) + t * T(4) / T(5));
    a.q0 = x * z_inv;
    a.q1 = y * z_inv;
    a.theta2 = a.g * a.g * rho2;
    a.gs2 = (a.g * z) * (a.g * z);
  } else {
    const T rho = sqrt(rho2);
    const T theta = atan2(rho, z);
    a.g = theta / rho;
    a.w = a.r - a.g;
    a.q0 = x / rho;
    a.q1 = y / rho;
    a.theta2 = theta * theta;
    a.gs2 = a.theta2;
  }
  return a;
}

/// d(G x, G y)/d(x, y) of a radial map (x, y) -> G (x, y), G a function of rho and z, from
/// the off_axis() of the point: `big_g` = G, `big_w` = (s^2 / rho) dG/drho (off_axis()'s w for
/// G = g; used near the axis only), `big_r` = d(G rho)/drho, the radial slope. Near the axis it is
/// G I + W q q^T. Elsewhere, with the unit q, G I + (R - G) q q^T, written as
/// G q_perp q_perp^T + R q q^T: where R is far smaller than G (behind the camera, close to the
/// negative axis, R / G ~ rho / |z|), G + (R - G) q0^2 would cancel to R with an absolute
/// error of eps G, which a focal length fy >> fx can make larger than the Jacobian's largest
/// entry allows.
template <class T>
inline Eigen::Matrix<T, 2, 2> radial_jacobian(const OffAxis<T>& a, const T& big_g, const T& big_w,
                                              const T& big_r) {
  Eigen::Matrix<T, 2, 2> j;
  if (a.series) {
    const T wq0 = big_w * a.q0, wq1 = big_w * a.q1;
    j << big_g + wq0 * a.q0, wq0 * a.q1,  //
        wq1 * a.q0, big_g + wq1 * a.q1;
  } else {
    const T q00 = a.q0 * a.q0, q01 = a.q0 * a.q1, q11 = a.q1 * a.q1;
    const T off = (big_r - big_g) * q01;
    j << big_g * q11 + big_r * q00, off,  //
        off, big_g * q00 + big_r * q11;
  }
  return j;
}

/// The focal lengths every model takes, in pixels per normalised unit: [1e-6, 1e12]. Far
/// wider than any lens (a 1e6-pixel image of a 1e-6 rad field of view is a focal length of
/// 1e12), narrow enough that with the principal point bound below no pixel, ray or Jacobian
/// of a valid input overflows in float or double, and 1 / f is a normal number (a subnormal
/// or 1e300 focal length passed "> 0" and gave infinite rays or pixels).
template <class T>
inline T min_focal_length() {
  return T(1e-6);
}
template <class T>
inline T max_focal_length() {
  return T(1e12);
}
/// The largest |cx|, |cy| every model takes, in pixels: 1e12 (the bound of the focal lengths:
/// far outside any image, yet a pixel fx * mx + cx stays finite).
template <class T>
inline T max_principal_point() {
  return T(1e12);
}

/// Checks the four intrinsics every model starts with: all finite, fx, fy within
/// [min_focal_length(), max_focal_length()], |cx|, |cy| <= max_principal_point().
template <class Params>
inline bool intrinsics_valid(const Params& p) {
  using T = typename Params::Scalar;
  const T f_min = min_focal_length<T>(), f_max = max_focal_length<T>();
  const T c_max = max_principal_point<T>();
  return all_finite(p) && p[0] >= f_min && p[0] <= f_max && p[1] >= f_min && p[1] <= f_max &&
         p[2] >= -c_max && p[2] <= c_max && p[3] >= -c_max && p[3] <= c_max;
}

/// uv = (fx * mx + cx, fy * my + cy).
template <class Params, class T, class D>
inline void write_pixel(const Params& p, const T& mx, const T& my, Eigen::MatrixBase<D>& uv) {
  static_assert(D::SizeAtCompileTime == 2 || D::SizeAtCompileTime == Eigen::Dynamic,
                "uv must be a 2-vector");
  uv(0) = p[0] * mx + p[2];
  uv(1) = p[1] * my + p[3];
}

/// d_uv_d_point = diag(fx, fy) * d_m_d_point, assigned whole.
template <class Params, class T, class J>
inline void write_d_uv_d_point(const Params& p, const Eigen::Matrix<T, 2, 3>& d_m_d_point,
                               J jacobian) {
  assign(jacobian, Eigen::Matrix<T, 2, 1>(p[0], p[1]).asDiagonal() * d_m_d_point);
}

/// d_uv_d_params for a model whose only parameters are the four intrinsics.
template <class T, class J>
inline void write_d_uv_d_intrinsics(const T& mx, const T& my, J jacobian) {
  Eigen::Matrix<T, 2, 4> j;
  j << mx, T(0), T(1), T(0),  //
      T(0), my, T(0), T(1);
  assign(jacobian, j);
}

/// Normalised coordinates m = ((u - cx) / fx, (v - cy) / fy).
template <class Params, class D>
inline Eigen::Matrix<typename Params::Scalar, 2, 1> normalized(const Params& p,
                                                               const Eigen::MatrixBase<D>& uv) {
  using T = typename Params::Scalar;
  return Eigen::Matrix<T, 2, 1>((T(uv(0)) - p[2]) / p[0], (T(uv(1)) - p[3]) / p[1]);
}

/// d_ray_d_uv = d_ray_d_m * diag(1 / fx, 1 / fy).
template <class Params, class T>
inline Eigen::Matrix<T, 3, 2> d_ray_d_uv_from_m(const Params& p,
                                                const Eigen::Matrix<T, 3, 2>& d_ray_d_m) {
  return d_ray_d_m * Eigen::Matrix<T, 2, 1>(T(1) / p[0], T(1) / p[1]).asDiagonal();
}

/// The first four columns of d_ray_d_params: how the ray moves with fx, fy, cx, cy through m.
template <class Params, class T>
inline Eigen::Matrix<T, 3, 4> d_ray_d_intrinsics(const Params& p, const Eigen::Matrix<T, 2, 1>& m,
                                                 const Eigen::Matrix<T, 3, 2>& d_ray_d_m) {
  Eigen::Matrix<T, 2, 4> d_m_d_k;
  d_m_d_k << -m[0] / p[0], T(0), T(-1) / p[0], T(0),  //
      T(0), -m[1] / p[1], T(0), T(-1) / p[1];
  return d_ray_d_m * d_m_d_k;
}

}  // namespace detail
}  // namespace fishproj
