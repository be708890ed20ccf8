// A tiny program that uses fishproj the way a consumer project does.
#include <cstdio>
#include <fishproj/fishproj.hpp>

int main() {
  Eigen::Matrix<double, 6, 1> params;
  params << 593.55, 593.51, 959.5, 599.5, -0.172, 0.593;
  const fishproj::DoubleSphere<double> cam(params);
  const Eigen::Vector3d point(0.4, -0.3, 1.0);
  Eigen::Vector2d uv;
  Eigen::Vector3d ray;
  if (!cam.project(point, uv) || !cam.unproject(uv, ray)) return 1;
  const double error = (ray - point.normalized()).norm();
  std::printf("round trip error %.3g\n", error);
  return error < 1e-12 ? 0 : 1;
}
