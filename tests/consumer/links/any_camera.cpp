// AnyCamera alone, as a consumer includes it: project and unproject, with and without the
// point and (dynamic) parameter Jacobians, for every model it holds, with nothing else of
// fishproj included. In double only, as model.cpp.in.
#include <fishproj/camera/any_camera.hpp>

#include "each_model.hpp"

bool links_any_camera() {
  using T = double;
  return each_model<fishproj::AnyCamera<T>::Variant>([](const auto& model) {
    const fishproj::AnyCamera<T> cam = model;
    const Eigen::Matrix<T, 3, 1> point(T(0.1), T(-0.2), T(1));
    Eigen::Matrix<T, 2, 1> uv, uv_j;
    Eigen::Matrix<T, 3, 1> ray, ray_j;
    Eigen::Matrix<T, 2, 3> d_uv_d_point;
    Eigen::Matrix<T, 3, 2> d_ray_d_uv;
    Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> d_uv_d_params, d_ray_d_params;
    return cam.project(point, uv) && cam.project(point, uv_j, &d_uv_d_point, &d_uv_d_params) &&
           cam.unproject(uv, ray) && cam.unproject(uv, ray_j, &d_ray_d_uv, &d_ray_d_params) &&
           uv == uv_j && ray == ray_j && d_uv_d_params.cols() == cam.num_params() &&
           d_ray_d_params.allFinite();
  });
}
