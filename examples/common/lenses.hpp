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
///  - tumvi_1024_cam0: tumvi_512_cam0 scaled to a 1024x1024 sensor (derived, synthetic): the
///    whole image circle, its rim at 97.5 deg, inside the image.
/// And Kannala-Brandt (OpenCV fisheye) calibrations, [fx, fy, cx, cy, k1, k2, k3, k4]:
///  - tumvi_512_kb4: the same TUM-VI camera calibrated with Kalibr's equidistant model
///    (published with the dataset);
///  - tumvi_1024_kb4: it scaled to a 1024x1024 sensor (derived, synthetic).
#pragma once

#include <Eigen/Core>
#include <array>
#include <stdexcept>
#include <string>
#include <string_view>

#include "fishproj/camera/double_sphere.hpp"
#include "fishproj/camera/kannala_brandt4.hpp"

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

inline constexpr std::array<Lens, 6> kLenses{{
    {"tumvi_512_cam0", 512, 512, {158.28, 158.27, 254.96, 256.88, -0.172, 0.593}, 195},
    {"tumvi_512_cam1", 512, 512, {157.91, 157.89, 252.56, 255.02, -0.171, 0.592}, 195},
    {"dscamera_640", 640, 480, {122.5, 121.7, 318.8, 235.7, -0.02, 0.56}, 190},
    {"mv_2p4mp_195", 1920, 1200, {593.55, 593.51, 959.5, 599.5, -0.172, 0.593}, 195},
    {"mv_5p1mp_185", 2448, 2048, {720.0, 720.0, 1223.5, 1023.5, -0.10, 0.62}, 185},
    {"tumvi_1024_cam0", 1024, 1024, {316.56, 316.54, 510.42, 514.26, -0.172, 0.593}, 195},
}};

/// A Kannala-Brandt calibration [fx, fy, cx, cy, k1, k2, k3, k4] (see the list above).
struct Kb4Lens {
  const char* name;
  int width;
  int height;
  std::array<double, 8> kb4;
  double approx_fov_deg;

  Eigen::Matrix<double, 8, 1> params() const { return Eigen::Matrix<double, 8, 1>(kb4.data()); }
  KannalaBrandt4<double> camera() const { return KannalaBrandt4<double>(params()); }
};

inline constexpr std::array<Kb4Lens, 2> kKb4Lenses{{
    {"tumvi_512_kb4",
     512,
     512,
     {190.97847715128717, 190.97330705212261, 254.93170605935475, 256.8974428996504,
      0.0034823894022493434, 0.00071503484521622570, -0.0020532361418706202,
      0.00020293673591811182},
     195},
    {"tumvi_1024_kb4",
     1024,
     1024,
     {381.95695430257434, 381.94661410424522, 510.3634121187095, 514.2948857993008,
      0.0034823894022493434, 0.00071503484521622570, -0.0020532361418706202,
      0.00020293673591811182},
     195},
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

/// The Kannala-Brandt lens of that name. \throws std::invalid_argument naming the known ones.
inline const Kb4Lens& kb4_lens(std::string_view name) {
  std::string known;
  for (const Kb4Lens& l : kKb4Lenses) {
    if (name == l.name) return l;
    known += known.empty() ? l.name : std::string(", ") + l.name;
  }
  throw std::invalid_argument("unknown KB4 lens '" + std::string(name) + "' (known: " + known +
                              ")");
}

}  // namespace fishproj::examples
