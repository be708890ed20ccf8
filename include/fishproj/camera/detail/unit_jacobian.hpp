// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The Jacobian of normalising a vector, for the models whose ray is v / |v|.
#pragma once

#include <Eigen/Core>

namespace fishproj {
namespace detail {

/// d(v / |v|) / dv = (I - r r^T) / |v| at r = v / |v| (norm_inv = 1 / |v|), with the diagonal
/// formed as the sum of the other two squares: 1 - r_i^2 cancels where r is near an axis
/// (a ray near straight behind the camera lost all digits of 1 - r_z^2).
template <class T>
inline Eigen::Matrix<T, 3, 3> d_normalized(const Eigen::Matrix<T, 3, 1>& r, const T& norm_inv) {
  const T xx = r[0] * r[0], yy = r[1] * r[1], zz = r[2] * r[2];
  const T xy = -r[0] * r[1], xz = -r[0] * r[2], yz = -r[1] * r[2];
  Eigen::Matrix<T, 3, 3> p;
  p << yy + zz, xy, xz,  //
      xy, xx + zz, yz,   //
      xz, yz, xx + yy;
  return p * norm_inv;
}

}  // namespace detail
}  // namespace fishproj
