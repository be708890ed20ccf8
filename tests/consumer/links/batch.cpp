// The batch functions alone, as a consumer includes them: project_points and unproject_points,
// with and without the point Jacobians, over every model of AnyCamera (each call visits all of
// them, so that every model's SIMD kernel, and the scalar model its kernels fall back to, is
// compiled and linked), with nothing else of fishproj included. In double only, as
// model.cpp.in.
#include <fishproj/camera/batch.hpp>

#include "each_model.hpp"

bool links_batch() {
  using T = double;
  return each_model<fishproj::AnyCamera<T>::Variant>([](const auto& model) {
    const fishproj::AnyCamera<T> cam = model;
    fishproj::Points3<T> points(3, 5), rays(3, 5), rays_j(3, 5), d_ray_d_uv;
    points.setConstant(T(0.1));
    points.row(2).setOnes();
    fishproj::Points2<T> uv(2, 5), uv_j(2, 5), d_uv_d_point;
    fishproj::ValidMask valid(5);
    return fishproj::project_points(cam, points, uv, valid) == 5 &&
           fishproj::project_points(cam, points, uv_j, valid, &d_uv_d_point) == 5 &&
           fishproj::unproject_points(cam, uv, rays, valid) == 5 &&
           fishproj::unproject_points(cam, uv, rays_j, valid, &d_ray_d_uv) == 5 && uv == uv_j &&
           rays == rays_j && d_uv_d_point.allFinite() && d_ray_d_uv.allFinite();
  });
}
