// The README's usage example, compiled and checked; and a check that the README shows exactly
// this code (the block between the "README usage" markers).
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <fishproj/fishproj.hpp>
#include <fstream>
#include <sstream>
#include <string>

namespace {

// README usage: begin
struct Reprojection {  // a Ceres cost: the model on Jets, Jacobians by autodiff
  template <class T>
  bool operator()(const T* k, T* residual) const {
    const fishproj::DoubleSphere<T> cam{Eigen::Map<const Eigen::Matrix<T, 6, 1>>(k)};
    Eigen::Matrix<T, 2, 1> uv;
    if (!cam.project(point.cast<T>(), uv)) return false;
    residual[0] = uv[0] - T(observed[0]);
    residual[1] = uv[1] - T(observed[1]);
    return true;
  }
  Eigen::Vector3d point;
  Eigen::Vector2d observed;
};

bool usage(Eigen::Vector2d& uv, Eigen::Vector3d& ray, Eigen::Matrix<double, 2, 3>& d_uv_d_p) {
  Eigen::Matrix<double, 6, 1> k;
  k << 593.55, 593.51, 959.5, 599.5, -0.172, 0.593;  // fx fy cx cy xi alpha
  const fishproj::DoubleSphere<double> cam(k);
  const Eigen::Vector3d p(2.0, -0.5, 0.3);           // 81 degrees off the optical axis
  if (!cam.project(p, uv, &d_uv_d_p)) return false;  // pixel + 2x3 Jacobian (optional)
  if (!cam.unproject(uv, ray)) return false;         // unit ray, == p.normalized()
  ceres::Problem problem;                            // e.g. refine the intrinsics
  problem.AddResidualBlock(
      new ceres::AutoDiffCostFunction<Reprojection, 2, 6>(new Reprojection{p, uv}), nullptr,
      k.data());
  return true;
}
// README usage: end

TEST(ReadmeUsage, RunsAndIsRight) {
  Eigen::Vector2d uv;
  Eigen::Vector3d ray;
  Eigen::Matrix<double, 2, 3> j;
  ASSERT_TRUE(usage(uv, ray, j));
  // Round trip to rounding error of a double.
  EXPECT_LT((ray - Eigen::Vector3d(2.0, -0.5, 0.3).normalized()).norm(), 1e-14);
  EXPECT_TRUE(j.allFinite());
  // The cost evaluates to zero at the true intrinsics.
  Eigen::Matrix<double, 6, 1> k;
  k << 593.55, 593.51, 959.5, 599.5, -0.172, 0.593;
  double residual[2];
  Reprojection{Eigen::Vector3d(2.0, -0.5, 0.3), uv}(k.data(), residual);
  EXPECT_NEAR(residual[0], 0.0, 1e-9);
  EXPECT_NEAR(residual[1], 0.0, 1e-9);
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string between(const std::string& text, const std::string& begin, const std::string& end) {
  const auto b = text.find(begin);
  const auto e = text.find(end);
  if (b == std::string::npos || e == std::string::npos || e < b) return {};
  return text.substr(b + begin.size(), e - b - begin.size());
}

TEST(ReadmeUsage, ReadmeShowsThisCode) {
  const std::string here = __FILE__;
  const std::string root = here.substr(0, here.rfind("/tests/"));
  const std::string source = read_file(here);
  const std::string readme = read_file(root + "/README.md");
  const std::string code = between(source, "// README usage: begin\n", "// README usage: end\n");
  ASSERT_FALSE(code.empty());
  EXPECT_NE(readme.find(code), std::string::npos)
      << "README.md must contain the usage example verbatim:\n"
      << code;
}

}  // namespace
