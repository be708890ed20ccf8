// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Double-sphere calibrations of real fisheye lenses, embedded so that the examples, tests and
/// benchmarks run without any file. Parameters [fx, fy, cx, cy, xi, alpha] in pixels, OpenCV
/// pixel-centre convention.
///  - tumvi_512_cam0 / cam1: TUM-VI visual-inertial dataset, 512x512 calibrations shipped with
///    basalt (published).
///  - dscamera_640: the example camera of the dscamera tool (published).
///  - mv_2p4mp_195: tumvi_512_cam0 scaled to a 1920x1200 sensor (derived, synthetic).
///  - mv_5p1mp_185: a narrower fisheye on a 2448x2048 sensor with the xi and alpha of a typical
///    185 deg lens (derived, synthetic).
#pragma once

#include <Eigen/Core>
#include <array>
#include <stdexcept>
#include <string>
#include <string_view>

#include "fishproj/camera/double_sphere.hpp"

namespace fishproj::examples {

struct Lens {
  const char* name;
  int width;
  int height;
  std::array<double, 6> ds;  // fx fy cx cy xi alpha
  double approx_fov_deg;

  Eigen::Matrix<double, 6, 1> params() const { return Eigen::Matrix<double, 6, 1>(ds.data()); }
  template <class T = double>
  DoubleSphere<T> camera() const {
    return DoubleSphere<T>(params().template cast<T>());
  }
};

inline constexpr std::array<Lens, 5> kLenses{{
    {"tumvi_512_cam0", 512, 512, {158.28, 158.27, 254.96, 256.88, -0.172, 0.593}, 195},
    {"tumvi_512_cam1", 512, 512, {157.91, 157.89, 252.56, 255.02, -0.171, 0.592}, 195},
    {"dscamera_640", 640, 480, {122.5, 121.7, 318.8, 235.7, -0.02, 0.56}, 190},
    {"mv_2p4mp_195", 1920, 1200, {593.55, 593.51, 959.5, 599.5, -0.172, 0.593}, 195},
    {"mv_5p1mp_185", 2448, 2048, {720.0, 720.0, 1223.5, 1023.5, -0.10, 0.62}, 185},
}};

/// The lens of that name. \throws std::invalid_argument naming the known lenses.
inline const Lens& lens(std::string_view name) {
  std::string known;
  for (const Lens& l : kLenses) {
    if (name == l.name) return l;
    known += known.empty() ? l.name : std::string(", ") + l.name;
  }
  throw std::invalid_argument("unknown lens '" + std::string(name) + "' (known: " + known + ")");
}

}  // namespace fishproj::examples
