// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Analytic test scenes rendered through any camera model, for the examples, tests and
/// benchmarks (nothing here is part of the library):
///  - Room: a 6 m x 3 m x 6 m room with checkerboard walls, floor and ceiling, and a simple
///    person-like figure (spheres and capsules, 1.73 m tall) standing beside the camera, which
///    is 1.2 m above the floor.
///  - SmoothSky: a smooth colour function of the viewing direction alone, whose bilinear
///    interpolation error is small and bounded (for warp consistency tests).
/// World frame: x right, y down, z forward, metres; the camera sits at `camera_position`.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "fishproj/warp/crop_camera.hpp"
#include "fishproj/warp/image_view.hpp"

namespace fishproj::examples {

/// A capsule (segment a-b, radius r) or, with a == b, a sphere; with a colour.
struct Capsule {
  Eigen::Vector3d a, b;
  double radius;
  Eigen::Vector3d color;
};

/// The room with a person. shade() returns linear RGB in [0, 1].
class Room {
 public:
  /// The person stands `distance` metres from the camera centre (at the floor-level of its
  /// feet), `azimuth_deg` to the right of the optical axis (90 = beside the camera).
  explicit Room(double distance = 1.0, double azimuth_deg = 58.0) {
    const double az = azimuth_deg * M_PI / 180.0;
    const Eigen::Vector3d foot(distance * std::sin(az), kFloor, distance * std::cos(az));
    const Eigen::Vector3d up(0, -1, 0);
    const Eigen::Vector3d side = Eigen::Vector3d(std::cos(az), 0, -std::sin(az));
    const Eigen::Vector3d skin(0.9, 0.7, 0.55), shirt(0.85, 0.2, 0.15), pants(0.15, 0.25, 0.6);
    const auto at = [&](double h, double s) { return Eigen::Vector3d(foot + h * up + s * side); };
    parts_ = {
        {at(1.62, 0), at(1.62, 0), 0.11, skin},           // head
        {at(1.45, 0), at(1.0, 0), 0.16, shirt},           // torso
        {at(1.38, -0.2), at(0.95, -0.32), 0.05, shirt},   // left arm
        {at(1.38, 0.2), at(1.05, 0.38), 0.05, shirt},     // right arm (raised a little)
        {at(0.92, -0.09), at(0.05, -0.12), 0.07, pants},  // left leg
        {at(0.92, 0.09), at(0.05, 0.14), 0.07, pants},    // right leg
    };
  }

  Eigen::Vector3d camera_position = Eigen::Vector3d(0, 0, 0);

  /// The tight box (input pixels) around the person as `camera` (oriented R_world_cam) sees
  /// it: the projections of points spread over every body part's surface.
  template <class Camera>
  Box person_box(const Camera& camera,
                 const Eigen::Matrix3d& R_world_cam = Eigen::Matrix3d::Identity()) const {
    double x0 = 1e30, y0 = 1e30, x1 = -1e30, y1 = -1e30;
    for (const Capsule& c : parts_) {
      for (int k = 0; k <= 8; ++k) {
        const Eigen::Vector3d centre = c.a + (c.b - c.a) * (k / 8.0);
        for (int a = 0; a < 24; ++a) {
          for (int b = 0; b <= 12; ++b) {
            const double th = M_PI * b / 12, ph = 2 * M_PI * a / 24;
            const Eigen::Vector3d p =
                centre + c.radius * Eigen::Vector3d(std::sin(th) * std::cos(ph), std::cos(th),
                                                    std::sin(th) * std::sin(ph));
            Eigen::Vector2d uv;
            if (!camera.project(Eigen::Vector3d(R_world_cam.transpose() * (p - camera_position)),
                                uv)) {
              continue;
            }
            x0 = std::min(x0, uv.x());
            y0 = std::min(y0, uv.y());
            x1 = std::max(x1, uv.x());
            y1 = std::max(y1, uv.y());
          }
        }
      }
    }
    return Box{x0, y0, x1 - x0, y1 - y0};
  }

  Eigen::Vector3d shade(const Eigen::Vector3d& dir) const {
    double t_best = 1e30;
    const Capsule* hit = nullptr;
    Eigen::Vector3d normal(0, 0, 0);
    for (const Capsule& c : parts_) {
      Eigen::Vector3d n;
      const double t = intersect(c, dir, n);
      if (t > 0 && t < t_best) {
        t_best = t;
        hit = &c;
        normal = n;
      }
    }
    const Eigen::Vector3d light = Eigen::Vector3d(-0.3, -1.0, -0.4).normalized();
    if (hit != nullptr) return hit->color * (0.35 + 0.65 * std::max(0.0, normal.dot(light)));
    return walls(dir);
  }

 private:
  static constexpr double kFloor = 1.2;  // the camera is 1.2 m above the floor

  // Room walls at x = -3, 3, y = -1.8 (ceiling), kFloor, z = -3, 3.
  Eigen::Vector3d walls(const Eigen::Vector3d& d) const {
    const Eigen::Vector3d o = camera_position;
    const std::array<double, 3> lo{-3.0, -1.8, -3.0}, hi{3.0, kFloor, 3.0};
    double t = 1e30;
    int axis = 0;
    for (int k = 0; k < 3; ++k) {
      if (d[k] == 0) continue;
      const double tk = ((d[k] > 0 ? hi[k] : lo[k]) - o[k]) / d[k];
      if (tk < t) {
        t = tk;
        axis = k;
      }
    }
    const Eigen::Vector3d p = o + t * d;
    const int u = axis == 0 ? 1 : 0, v = axis == 2 ? 1 : 2;
    const double square = axis == 1 ? 0.5 : 0.3;
    const bool odd = (int(std::floor(p[u] / square)) + int(std::floor(p[v] / square))) & 1;
    static const std::array<Eigen::Vector3d, 6> tints{{{0.95, 0.9, 0.8},
                                                       {0.3, 0.3, 0.35},
                                                       {0.9, 0.95, 0.9},
                                                       {0.55, 0.4, 0.3},
                                                       {0.85, 0.88, 0.95},
                                                       {0.2, 0.35, 0.3}}};
    return tints[std::size_t(2 * axis + (odd ? 1 : 0))];
  }

  // Ray from the camera centre along unit d against a capsule; the nearest t > 0 or -1.
  double intersect(const Capsule& c, const Eigen::Vector3d& d, Eigen::Vector3d& normal) const {
    // Sample the segment's closest-approach point by sphere tests along it: exact for spheres,
    // and for capsules a sphere at the segment point nearest to the ray.
    const Eigen::Vector3d o = camera_position;
    const Eigen::Vector3d ab = c.b - c.a;
    const double len2 = ab.squaredNorm();
    double s = 0;
    if (len2 > 0) {
      // Closest points of the ray o + t d and the segment a + s ab.
      const Eigen::Vector3d w = o - c.a;
      const double b = d.dot(ab), dd = d.dot(w), e = ab.dot(w);
      const double den = len2 - b * b;
      s = den > 1e-12 ? std::clamp((e - b * dd) / den, 0.0, 1.0) : 0.0;
    }
    // Refine once: the sphere centre is the segment point closest to the ray.
    const Eigen::Vector3d centre = c.a + s * ab;
    const Eigen::Vector3d oc = o - centre;
    const double b = oc.dot(d), q = oc.squaredNorm() - c.radius * c.radius;
    const double disc = b * b - q;
    if (disc < 0) return -1;
    const double t = -b - std::sqrt(disc);
    if (t <= 0) return -1;
    normal = (o + t * d - centre).normalized();
    return t;
  }

  std::vector<Capsule> parts_;
};

/// A smooth colour function of the viewing direction (unit vector d): each channel is
/// 0.5 + 0.2 sin(w d . a_c) + 0.2 sin(w d . b_c), so every derivative with respect to the
/// direction is bounded by 0.4 w (first) and 0.4 w^2 (second).
class SmoothSky {
 public:
  explicit SmoothSky(double w = 6.0) : w_(w) {}
  double frequency() const { return w_; }

  Eigen::Vector3d shade(const Eigen::Vector3d& d) const {
    static const std::array<Eigen::Vector3d, 6> axes{{{0.8, 0.6, 0.0},
                                                      {0.0, 0.6, 0.8},
                                                      {0.6, 0.0, -0.8},
                                                      {-0.48, 0.6, 0.64},
                                                      {0.0, -1.0, 0.0},
                                                      {0.6, 0.8, 0.0}}};
    Eigen::Vector3d c;
    for (int k = 0; k < 3; ++k) {
      c[k] = 0.5 + 0.2 * std::sin(w_ * d.dot(axes[std::size_t(2 * k)]) + k) +
             0.2 * std::sin(w_ * d.dot(axes[std::size_t(2 * k + 1)]) + 2 * k);
    }
    return c;
  }

 private:
  double w_;
};

/// Renders `scene` through `camera` (any fishproj model or AnyCamera), whose orientation in
/// the world is R_world_cam, into a width x height image of `channels` channels (1: grey =
/// mean of RGB, 3: RGB, 4: RGB + opaque alpha). E = std::uint8_t (0..255, rounded) or float
/// (0..1). Pixels the camera cannot unproject get 0. `samples` x `samples` rays per pixel
/// (averaged) smooth the scene's edges.
template <class E, class Scene, class Camera>
Image<E> render(const Scene& scene, const Camera& camera, const Eigen::Matrix3d& R_world_cam,
                int width, int height, int channels = 3, int samples = 1) {
  Image<E> image(width, height, channels);
  for (int r = 0; r < height; ++r) {
    for (int c = 0; c < width; ++c) {
      Eigen::Vector3d sum(0, 0, 0);
      int hits = 0;
      for (int sy = 0; sy < samples; ++sy) {
        for (int sx = 0; sx < samples; ++sx) {
          const Eigen::Vector2d uv(c + (sx + 0.5) / samples - 0.5, r + (sy + 0.5) / samples - 0.5);
          Eigen::Vector3d ray;
          if (!camera.unproject(uv, ray)) continue;
          sum += scene.shade(R_world_cam * ray);
          ++hits;
        }
      }
      const Eigen::Vector3d rgb = hits > 0 ? Eigen::Vector3d(sum / hits) : Eigen::Vector3d::Zero();
      const std::array<double, 4> values{
          {channels == 1 ? rgb.mean() : rgb[0], rgb[1], rgb[2], hits > 0 ? 1.0 : 0.0}};
      for (int k = 0; k < channels; ++k) {
        const double v = std::clamp(values[std::size_t(k)], 0.0, 1.0);
        if constexpr (std::is_same_v<E, std::uint8_t>) {
          image.at(c, r, k) = std::uint8_t(std::lround(v * 255.0));
        } else {
          image.at(c, r, k) = float(v);
        }
      }
    }
  }
  return image;
}

}  // namespace fishproj::examples
