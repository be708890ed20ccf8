// fishproj — wide-angle camera geometry. BSD-3-Clause.
// The camera classes of the Python module and batch project / unproject on numpy arrays.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <typeinfo>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "bindings.hpp"

namespace fishproj::python {

// ----------------------------------------------------------------------------- array helpers

Dtype dtype_of(const py::array& a) {
  if (a.dtype().is(py::dtype::of<float>())) return Dtype::kFloat32;
  if (a.dtype().is(py::dtype::of<double>())) return Dtype::kFloat64;
  return Dtype::kOther;
}

py::array as_array(const py::handle& obj) {
  if (py::isinstance<py::array>(obj)) return py::reinterpret_borrow<py::array>(obj);
  return py::module_::import("numpy").attr("asarray")(obj);
}

namespace {

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    s += std::to_string(a.shape(i));
    if (i + 1 < a.ndim() || a.ndim() == 1) s += ", ";
  }
  if (a.ndim() == 1) s.resize(s.size() - 1);
  return s + ")";
}

template <class T>
Rows<T> rows_checked_dtype(py::array a, int k, const char* what) {
  if (a.ndim() != 2 || a.shape(1) != k) {
    throw py::value_error(std::string(what) + ": expected an array of shape (N, " +
                          std::to_string(k) + "), got shape " + shape_text(a));
  }
  const py::ssize_t item = py::ssize_t(sizeof(T));
  const py::ssize_t n = a.shape(0);
  // Mapped in place when the coordinates of a row are adjacent and the rows lie a whole number of
  // elements apart, in order (the batch functions take any outer stride >= k).
  const bool direct =
      a.strides(1) == item && a.strides(0) % item == 0 && (n <= 1 || a.strides(0) >= k * item);
  if (!direct) a = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(a);
  Rows<T> r;
  r.keep = a;
  r.data = static_cast<const T*>(a.data());
  r.n = Eigen::Index(n);
  r.stride = n <= 1 ? k : Eigen::Index(a.strides(0) / item);
  return r;
}

}  // namespace

template <class T>
Rows<T> rows(const py::array& a, int k, const char* what) {
  const Dtype want = std::is_same_v<T, float> ? Dtype::kFloat32 : Dtype::kFloat64;
  if (dtype_of(a) != want) {
    throw py::type_error(std::string(what) + ": expected a float32 or float64 array, got dtype " +
                         std::string(py::str(a.dtype())));
  }
  return rows_checked_dtype<T>(a, k, what);
}

template <class T>
Rows<T> rows_any(const py::handle& obj, int k, const char* what) {
  py::array a = as_array(obj);
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    throw py::type_error(std::string(what) + ": expected a numeric array, got dtype " +
                         std::string(py::str(a.dtype())));
  }
  if (!a.dtype().is(py::dtype::of<T>())) {
    a = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(a);
  }
  return rows_checked_dtype<T>(a, k, what);
}

template Rows<float> rows<float>(const py::array&, int, const char*);
template Rows<double> rows<double>(const py::array&, int, const char*);
template Rows<double> rows_any<double>(const py::handle&, int, const char*);

py::array_t<double> to_vector(const Eigen::Ref<const Eigen::VectorXd>& v) {
  py::array_t<double> out(v.size());
  std::copy(v.data(), v.data() + v.size(), out.mutable_data());
  return out;
}

Eigen::Matrix3d matrix3(const py::handle& obj, const char* what) {
  const Rows<double> r = rows_any<double>(obj, 3, what);
  if (r.n != 3) throw py::value_error(std::string(what) + ": expected a 3x3 matrix");
  // Rows of the numpy matrix are the columns of the mapped one.
  const Eigen::Matrix3d m = r.matrix(3).transpose();
  if (!m.allFinite()) throw py::value_error(std::string(what) + ": not finite");
  return m;
}

// ----------------------------------------------------------------------------------- cameras

namespace {

void check_params(const AnyCamera<double>& camera) {
  const Eigen::VectorXd p = camera.params();
  if (!p.allFinite() || !camera.params_valid()) {
    std::string text;
    for (Eigen::Index i = 0; i < p.size(); ++i) text += (i ? " " : "") + std::to_string(p[i]);
    throw std::invalid_argument(
        "fishproj.Camera: parameters of model '" + std::string(camera.name()) + "' are " +
        (p.allFinite() ? "outside the model's domain" : "not finite") + ": [" + text + "]");
  }
}

}  // namespace

Camera::Camera(const std::string& name, const Eigen::VectorXd& params)
    : Camera(AnyCamera<double>::from_name(name, params)) {}

Camera::Camera(const AnyCamera<double>& camera)
    : d_(camera), f_(AnyCamera<float>::from_name(camera.name(), camera.params().cast<float>())) {
  check_params(d_);
}

namespace {

/// One class per model, so that isinstance() and editors see the model.
template <class Model>
class ModelCamera : public Camera {
 public:
  explicit ModelCamera(const Eigen::VectorXd& params) : Camera(Model::kName, params) {}
  explicit ModelCamera(const AnyCamera<double>& camera) : Camera(camera) {}
};

using PinholeCamera = ModelCamera<Pinhole<double>>;
using EquidistantCamera = ModelCamera<Equidistant<double>>;
using DoubleSphereCamera = ModelCamera<DoubleSphere<double>>;
using CentralCylindricalCamera = ModelCamera<CentralCylindrical<double>>;
using EquidistantCylindricalCamera = ModelCamera<EquidistantCylindrical<double>>;
using KannalaBrandt4Camera = ModelCamera<KannalaBrandt4<double>>;
using UnifiedCameraCamera = ModelCamera<UnifiedCamera<double>>;
using ExtendedUnifiedCameraCamera = ModelCamera<ExtendedUnifiedCamera<double>>;
using FieldOfViewCamera = ModelCamera<FieldOfView<double>>;
using PinholeRadTanCamera = ModelCamera<PinholeRadTan<double>>;
using OmnidirectionalCamera = ModelCamera<Omnidirectional<double>>;

std::unique_ptr<Camera> make_camera(const AnyCamera<double>& camera) {
  const std::string_view name = camera.name();
  if (name == Pinhole<double>::kName) return std::make_unique<PinholeCamera>(camera);
  if (name == Equidistant<double>::kName) return std::make_unique<EquidistantCamera>(camera);
  if (name == DoubleSphere<double>::kName) return std::make_unique<DoubleSphereCamera>(camera);
  if (name == CentralCylindrical<double>::kName) {
    return std::make_unique<CentralCylindricalCamera>(camera);
  }
  if (name == EquidistantCylindrical<double>::kName) {
    return std::make_unique<EquidistantCylindricalCamera>(camera);
  }
  if (name == KannalaBrandt4<double>::kName) return std::make_unique<KannalaBrandt4Camera>(camera);
  if (name == UnifiedCamera<double>::kName) return std::make_unique<UnifiedCameraCamera>(camera);
  if (name == ExtendedUnifiedCamera<double>::kName) {
    return std::make_unique<ExtendedUnifiedCameraCamera>(camera);
  }
  if (name == FieldOfView<double>::kName) return std::make_unique<FieldOfViewCamera>(camera);
  if (name == PinholeRadTan<double>::kName) return std::make_unique<PinholeRadTanCamera>(camera);
  if (name == Omnidirectional<double>::kName) {
    return std::make_unique<OmnidirectionalCamera>(camera);
  }
  return std::make_unique<Camera>(camera);
}

/// The model name for the names users type: the models' own plus the paper's short names.
std::string canonical_name(std::string name) {
  for (char& c : name) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (name == "ph") return Pinhole<double>::kName;
  if (name == "ef") return Equidistant<double>::kName;
  return name;
}

Eigen::VectorXd params_vector(const py::handle& obj) {
  const py::array a = as_array(obj);
  if (a.ndim() != 1) {
    throw py::value_error("fishproj.Camera: params must be a 1-D sequence of numbers, got shape " +
                          shape_text(a));
  }
  const Rows<double> r = rows_any<double>(a.attr("reshape")(-1, 1), 1, "fishproj.Camera params");
  Eigen::VectorXd p(r.n);
  for (Eigen::Index i = 0; i < r.n; ++i) p[i] = r.data[i * r.stride];
  return p;
}

/// A numpy array over memory owned by `owner` (freed with the array).
template <class T, class Owner>
py::array owned_array(std::unique_ptr<Owner> owner, const T* data, std::vector<py::ssize_t> shape,
                      std::vector<py::ssize_t> strides) {
  Owner* raw = owner.release();
  py::capsule base(raw, [](void* p) { delete static_cast<Owner*>(p); });
  return py::array(py::dtype::of<T>(), std::move(shape), std::move(strides), data, base);
}

/// Asks the kernel to back [data, data + bytes) with transparent huge pages (where the system
/// leaves that to madvise, as Debian's default does), as numpy does for its own large arrays:
/// a fresh Jacobian buffer of a million points (48 MB) otherwise costs its writer a page fault
/// per 4 KiB, several times the time of the projection itself. A hint only: failures are ignored.
inline void advise_huge_pages(void* data, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t(1) << 21;
  if (bytes < 4 * kHuge) return;
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

/// project (KIn = 3, KOut = 2) or unproject (2, 3) of every row of `input`.
template <int KIn, int KOut, class T>
py::tuple batch(const AnyCamera<T>& camera, const py::array& input, bool jacobians, int threads) {
  constexpr bool kProject = KIn == 3;
  const char* what = kProject ? "project: points" : "unproject: uv";
  if (threads < 0) throw py::value_error("threads must be >= 0 (0: one per hardware thread)");
  const Rows<T> in = rows<T>(input, KIn, what);
  const Eigen::Index n = in.n;
  py::array_t<T> out = new_array<T>({py::ssize_t(n), KOut});
  auto valid = py::array_t<bool>(py::ssize_t(n));
  using Out = Eigen::Matrix<T, KOut, Eigen::Dynamic>;
  auto jac = jacobians ? std::make_unique<Out>(KOut, KIn * n) : nullptr;
  if (jac) advise_huge_pages(jac->data(), std::size_t(jac->size()) * sizeof(T));
  {
    const Eigen::Map<const Eigen::Matrix<T, KIn, Eigen::Dynamic>, 0, Eigen::OuterStride<>> points(
        in.data, KIn, n, Eigen::OuterStride<>(in.stride));
    Eigen::Map<Out> result(out.mutable_data(), KOut, n);
    Eigen::Map<ValidMask> mask(valid.mutable_data(), n);
    Parallel parallel;
    parallel.threads = threads;
    py::gil_scoped_release release;
    if constexpr (kProject) {
      project_points(camera, points, result, mask, jac.get(), parallel);
    } else {
      unproject_points(camera, points, result, mask, jac.get(), parallel);
    }
  }
  if (!jacobians) return py::make_tuple(out, valid);
  // The Jacobians are KOut x (KIn n), column-major: entry (r, c) of point i is at
  // (KIn i + c) KOut + r, so the (N, KOut, KIn) array has strides (KIn KOut, 1, KOut) elements.
  const py::ssize_t s = sizeof(T);
  const T* data = jac->data();
  if (n == 0) return py::make_tuple(out, valid, new_array<T>({0, KOut, KIn}));
  py::array j = owned_array<T>(std::move(jac), data, {py::ssize_t(n), KOut, KIn},
                               {KIn * KOut * s, s, KOut * s});
  return py::make_tuple(out, valid, j);
}

template <int KIn, int KOut>
py::tuple batch_dispatch(const Camera& camera, const py::handle& obj, bool jacobians, int threads) {
  const py::array a = as_array(obj);
  switch (dtype_of(a)) {
    case Dtype::kFloat32:
      return batch<KIn, KOut>(camera.f(), a, jacobians, threads);
    case Dtype::kFloat64:
      return batch<KIn, KOut>(camera.d(), a, jacobians, threads);
    default:
      break;
  }
  throw py::type_error(std::string(KIn == 3 ? "project: points" : "unproject: uv") +
                       ": expected a float32 or float64 array, got dtype " +
                       std::string(py::str(a.dtype())));
}

/// Seconds per call of the C++ batch projection on points already in an Eigen matrix: the
/// reference of the Python benchmarks (the same kernels, the same compiler flags).
double cpp_project_seconds(const Camera& camera, const py::handle& obj, int repeats) {
  const py::array a = as_array(obj);
  if (repeats < 1) throw py::value_error("repeats must be >= 1");
  const auto run = [&](const auto& cam, auto tag) {
    using T = decltype(tag);
    const Rows<T> in = rows<T>(a, 3, "points");
    const Points3<T> points = in.matrix(3);
    Points2<T> uv(2, in.n);
    ValidMask valid(in.n);
    py::gil_scoped_release release;
    double best = 1e300;
    Eigen::Index count = 0;
    for (int r = 0; r < repeats; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      count += project_points(cam, points, uv, valid);
      const auto t1 = std::chrono::steady_clock::now();
      best = std::min(best, std::chrono::duration<double>(t1 - t0).count());
    }
    // Consumes the outputs, so that nothing is optimised away.
    if (count < 0 || !std::isfinite(double(uv(0, 0)) * 0)) best = -best;
    return best;
  };
  switch (dtype_of(a)) {
    case Dtype::kFloat32:
      return run(camera.f(), float());
    case Dtype::kFloat64:
      return run(camera.d(), double());
    default:
      throw py::type_error("points: expected a float32 or float64 array");
  }
}

constexpr const char* kProjectDoc = R"(Projects 3D points to pixels.

points: (N, 3) float32 or float64 array in the camera frame (x right, y down, z forward).
Returns (uv, valid): uv (N, 2) of the points' dtype (pixel centres at integer coordinates),
valid (N,) bool; where valid is False the pixel must not be used. With jacobians=True also
d_uv_d_point, (N, 2, 3). A C-contiguous array (or rows of a wider one) is read in place; the
GIL is released while the points are projected; threads > 1 (0: all cores) splits large
batches over threads.
Raises TypeError for another dtype, ValueError for another shape.)";

constexpr const char* kUnprojectDoc = R"(Unprojects pixels to unit rays.

uv: (N, 2) float32 or float64 array of pixels (pixel centres at integer coordinates).
Returns (rays, valid): rays (N, 3) of unit length, valid (N,) bool; with jacobians=True also
d_ray_d_uv, (N, 3, 2). Same array rules as project().)";

template <class Model>
void bind_model(py::module_& m, py::class_<Camera>& base, const char* cls, const char* doc) {
  (void)base;
  py::class_<ModelCamera<Model>, Camera>(m, cls, doc)
      .def(py::init([](const py::handle& params) {
             return std::make_unique<ModelCamera<Model>>(params_vector(params));
           }),
           py::arg("params"), "Builds the camera from its parameters in storage order.");
}

}  // namespace

py::object wrap_camera(const AnyCamera<double>& camera) { return py::cast(make_camera(camera)); }

template <class T>
py::array_t<T> new_array(std::initializer_list<py::ssize_t> shape) {
  return py::array_t<T>(std::vector<py::ssize_t>(shape));
}
template py::array_t<float> new_array<float>(std::initializer_list<py::ssize_t>);
template py::array_t<double> new_array<double>(std::initializer_list<py::ssize_t>);
template py::array_t<bool> new_array<bool>(std::initializer_list<py::ssize_t>);

void init_cameras(py::module_& m) {
  py::class_<Camera> camera(m, "Camera", R"(A camera of any fishproj model.

Models and parameters (storage order): "pinhole" [fx fy cx cy], "equidistant" [fx fy cx cy],
"ds" [fx fy cx cy xi alpha], "cc" [fx fy cx cy], "ec" [fx fy cx cy],
"kb4" [fx fy cx cy k1 k2 k3 k4]. fishproj.camera(name, params) builds one by name; the model
classes (Pinhole, Equidistant, DoubleSphere, CentralCylindrical, EquidistantCylindrical,
KannalaBrandt4) derive from Camera.)");
  camera
      .def(py::init([](const std::string& name, const py::handle& params) {
             return make_camera(Camera(canonical_name(name), params_vector(params)).d());
           }),
           py::arg("name"), py::arg("params"))
      .def_property_readonly(
          "name", [](const Camera& c) { return std::string(c.d().name()); },
          "The model's name, as camera() takes it.")
      .def_property_readonly(
          "params", [](const Camera& c) { return to_vector(c.d().params()); },
          "The parameters in storage order (a copy).")
      .def_property_readonly(
          "num_params", [](const Camera& c) { return c.d().num_params(); },
          "The number of parameters.")
      .def("project", &batch_dispatch<3, 2>, py::arg("points"), py::arg("jacobians") = false,
           py::arg("threads") = 1, kProjectDoc)
      .def("unproject", &batch_dispatch<2, 3>, py::arg("uv"), py::arg("jacobians") = false,
           py::arg("threads") = 1, kUnprojectDoc)
      .def("__repr__", [](const Camera& c) {
        std::string s = "fishproj.camera('" + std::string(c.d().name()) + "', [";
        const Eigen::VectorXd p = c.d().params();
        for (Eigen::Index i = 0; i < p.size(); ++i) {
          s += (i ? ", " : "") + std::string(py::str(py::float_(p[i])));
        }
        return s + "])";
      });
  bind_model<Pinhole<double>>(m, camera, "Pinhole", "Pinhole camera, params [fx fy cx cy].");
  bind_model<Equidistant<double>>(m, camera, "Equidistant",
                                  "Equidistant fisheye (EF), params [fx fy cx cy].");
  bind_model<DoubleSphere<double>>(m, camera, "DoubleSphere",
                                   "Double sphere (DS), params [fx fy cx cy xi alpha].");
  bind_model<CentralCylindrical<double>>(m, camera, "CentralCylindrical",
                                         "Central cylindrical (CC), params [fx fy cx cy].");
  bind_model<EquidistantCylindrical<double>>(m, camera, "EquidistantCylindrical",
                                             "Equidistant cylindrical (EC), params [fx fy cx cy].");
  bind_model<KannalaBrandt4<double>>(
      m, camera, "KannalaBrandt4",
      "Kannala-Brandt (OpenCV fisheye), params [fx fy cx cy k1 k2 k3 k4].");
  bind_model<UnifiedCamera<double>>(m, camera, "UnifiedCamera",
                                    "Unified camera model (UCM), params [fx fy cx cy alpha].");
  bind_model<ExtendedUnifiedCamera<double>>(
      m, camera, "ExtendedUnifiedCamera",
      "Extended unified camera model (EUCM), params [fx fy cx cy alpha beta].");
  bind_model<FieldOfView<double>>(m, camera, "FieldOfView",
                                  "Field-of-view model (FOV), params [fx fy cx cy w].");
  bind_model<PinholeRadTan<double>>(
      m, camera, "PinholeRadTan",
      "Pinhole with OpenCV's radial-tangential distortion, params [fx fy cx cy k1 k2 p1 p2 k3].");
  bind_model<Omnidirectional<double>>(
      m, camera, "Omnidirectional",
      "Mei's omnidirectional model (Kalibr omni-radtan, cv::omnidir), params "
      "[fx fy cx cy xi k1 k2 p1 p2].");

  m.def(
      "camera",
      [](const std::string& name, const py::handle& params) {
        return make_camera(Camera(canonical_name(name), params_vector(params)).d());
      },
      py::arg("name"), py::arg("params"),
      R"(A camera by model name: "pinhole" (or "ph"), "equidistant" (or "ef"), "ds", "cc", "ec",
"kb4", "ucm", "eucm", "fov", "radtan", "omni", with its parameters in storage order. Raises ValueError for an unknown name, a wrong
parameter count, or parameters that are not finite or outside the model's domain.)");
  m.def("_cpp_project_seconds", &cpp_project_seconds, py::arg("camera"), py::arg("points"),
        py::arg("repeats") = 5,
        "Benchmark reference: the fastest of `repeats` C++ project_points calls on the points "
        "copied into an Eigen matrix, in seconds.");
}

}  // namespace fishproj::python
