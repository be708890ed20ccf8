// fishproj_fov: for an embedded lens, prints each model's valid field of view (the DS lens
// itself, and the five crop models at the lens's focal length) and a round-trip check over it.
//   fishproj_fov [--lens NAME]
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fishproj/fishproj.hpp>
#include <string>

#include "cli.hpp"
#include "lenses.hpp"

namespace {

/// Walks along the image's +x axis from the principal point and returns the largest angle off
/// the optical axis (degrees) that still unprojects validly, the full field of view being
/// twice that (walking out to max_radius_px, so a pinhole shows just under 180 deg); and the
/// worst round-trip error |project(unproject(uv)) - uv| in pixels on the way.
template <class Camera>
void report(const char* label, const Camera& camera, double max_radius_px) {
  const auto& k = camera.params();
  double max_angle = 0, worst = 0;
  const int steps = 20000;
  for (int i = 0; i <= steps; ++i) {
    const Eigen::Vector2d uv(k[2] + max_radius_px * i / steps, k[3]);
    Eigen::Vector3d ray;
    if (!camera.unproject(uv, ray)) break;
    Eigen::Vector2d back;
    if (!camera.project(ray, back)) break;
    max_angle = std::acos(std::clamp(ray.z(), -1.0, 1.0)) * 180.0 / M_PI;
    worst = std::max(worst, (back - uv).norm());
  }
  std::printf("  %-22s model domain %7.2f deg   round trip max error %.2e px\n", label,
              2 * max_angle, worst);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Valid field of view of each camera model for an embedded fisheye lens"};
  std::string lens_name = "mv_2p4mp_195";
  app.add_option("--lens", lens_name, "embedded lens")->capture_default_str();
  FISHPROJ_CLI_PARSE(app, argc, argv);

  try {
    const auto& lens = fishproj::examples::lens(lens_name);
    const auto ds = lens.camera();
    const Eigen::Vector4d k = lens.params().head<4>();
    const double far = 20.0 * std::max(lens.width, lens.height);
    std::printf("lens %s (%dx%d), DS [fx fy cx cy xi alpha] = [%.2f %.2f %.2f %.2f %.3f %.3f]\n",
                lens.name, lens.width, lens.height, lens.ds[0], lens.ds[1], lens.ds[2], lens.ds[3],
                lens.ds[4], lens.ds[5]);
    report("double sphere (lens)", ds, far);
    // What the sensor actually sees: the angle off the axis at the image's corners and edges.
    const auto angle_at = [&](double u, double v) {
      Eigen::Vector3d ray;
      if (!ds.unproject(Eigen::Vector2d(u, v), ray)) return -1.0;
      return std::acos(std::clamp(ray.z(), -1.0, 1.0)) * 180.0 / M_PI;
    };
    const double right = lens.width - 0.5, bottom = lens.height - 0.5;
    std::printf("  sensor: horizontal %.2f deg, vertical %.2f deg, diagonal %.2f deg\n",
                angle_at(-0.5, k[3]) + angle_at(right, k[3]),
                angle_at(k[2], -0.5) + angle_at(k[2], bottom),
                angle_at(-0.5, -0.5) + angle_at(right, bottom));
    report("pinhole", fishproj::Pinhole<double>(k), far);
    report("equidistant", fishproj::Equidistant<double>(k), far);
    report("central cylindrical", fishproj::CentralCylindrical<double>(k), far);
    report("equidist. cylindrical", fishproj::EquidistantCylindrical<double>(k), far);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fishproj_fov: %s\n", e.what());
    return 1;
  }
  return 0;
}
