#include <gtest/gtest.h>

#include <fishproj/fishproj.hpp>

TEST(Smoke, DoubleSphereRoundTrip) {
  Eigen::Matrix<double, 6, 1> k;
  k << 593.55, 593.51, 959.5, 599.5, -0.172, 0.593;
  fishproj::DoubleSphere<double> cam(k);
  Eigen::Vector3d p(0.4, -0.3, 1.0), ray;
  Eigen::Vector2d uv;
  ASSERT_TRUE(cam.project(p, uv));
  ASSERT_TRUE(cam.unproject(uv, ray));
  EXPECT_LT((ray - p.normalized()).norm(), 1e-14);
}
