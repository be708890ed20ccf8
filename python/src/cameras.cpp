// fishproj — wide-angle camera geometry. BSD-3-Clause.
// The camera classes of the Python module and batch project / unproject on numpy arrays.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <stdexcept>
#include <string>
#include <typeinfo>
#include <utility>
#include <vector>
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

// ----------------------------------------------------------------------------- output memory

namespace {

constexpr std::size_t kHugePage = std::size_t(1) << 21;
/// Blocks from this size on get huge pages (numpy advises its own arrays from 4 MiB on too).
constexpr std::size_t kHugeBlock = std::size_t(4) << 20;

/// Memory for the fresh output arrays of one call. Fresh memory costs its first writer a page
/// fault per page, which for a million projected points took longer than the projection. numpy
/// asks for transparent huge pages for its arrays from 4 MiB on, but its arrays start anywhere:
/// the partial 2 MiB at either end stay 4 KiB pages, and the (N,) mask (1 MB for a million
/// points) is below its threshold. A block from kHugeBlock on is aligned to 2 MiB, padded to
/// whole huge pages (at most 2 MiB more) and advised for them where the system leaves that to
/// madvise, as Debian's default does (a hint: where it is refused the block keeps 4 KiB pages).
/// Smaller blocks are 64-byte aligned. The alignment is taken inside a plain malloc() of the
/// block and its slack: glibc maps an aligned allocation this large anew on every call until a
/// larger block has been freed (the aligned chunk it frees is smaller than its next request, so
/// its mmap threshold stays below that), a plain one only until the first is freed; after that
/// a freed block comes back already mapped, as numpy's arrays do.
class Block {
 public:
  explicit Block(std::size_t bytes) {
    const std::size_t align = bytes >= kHugeBlock ? kHugePage : 64;
    bytes = std::max(align, (bytes + align - 1) / align * align);
    raw_ = std::malloc(bytes + align);
    if (!raw_) throw std::bad_alloc();
    data_ = reinterpret_cast<char*>((reinterpret_cast<std::uintptr_t>(raw_) + align - 1) &
                                    ~std::uintptr_t(align - 1));
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (align == kHugePage) madvise(data_, bytes, MADV_HUGEPAGE);
#endif
  }
  ~Block() { std::free(raw_); }
  Block(const Block&) = delete;
  Block& operator=(const Block&) = delete;
  char* data() const { return data_; }

 private:
  void* raw_ = nullptr;
  char* data_ = nullptr;
};

struct ArraySpec {
  py::dtype dtype;
  std::vector<py::ssize_t> shape;
  std::vector<py::ssize_t> strides;  ///< bytes; empty: C order. Either way a compact layout.
};

/// Fresh arrays over one new Block, each on a 64-byte boundary; the block is freed when the
/// last of them goes.
std::vector<py::array> new_arrays(const std::vector<ArraySpec>& specs) {
  std::vector<std::size_t> offsets;
  std::size_t bytes = 0;
  for (const ArraySpec& a : specs) {
    offsets.push_back(bytes);
    std::size_t size = std::size_t(a.dtype.itemsize());
    for (const py::ssize_t d : a.shape) size *= std::size_t(d);
    bytes += (size + 63) / 64 * 64;
  }
  auto block = std::make_unique<Block>(bytes);
  char* data = block->data();
  py::capsule base(block.get(), [](void* p) { delete static_cast<Block*>(p); });
  block.release();  // owned by the capsule now
  std::vector<py::array> arrays;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    arrays.emplace_back(specs[i].dtype, specs[i].shape, specs[i].strides, data + offsets[i], base);
  }
  return arrays;
}

/// The bytes from the lowest to the highest element of a non-empty array.
std::pair<std::uintptr_t, std::uintptr_t> byte_span(const py::array& a) {
  auto lo = reinterpret_cast<std::uintptr_t>(a.data()), hi = lo + std::uintptr_t(a.itemsize()) - 1;
  for (py::ssize_t d = 0; d < a.ndim(); ++d) {
    const py::ssize_t step = (a.shape(d) - 1) * a.strides(d);
    (step < 0 ? lo : hi) += std::uintptr_t(step);  // wraps for a negative step: lo decreases
  }
  return {lo, hi};
}

bool shares_memory(const py::array& a, const py::array& b) {
  if (a.size() == 0 || b.size() == 0) return false;
  const auto [a0, a1] = byte_span(a);
  const auto [b0, b1] = byte_span(b);
  if (a1 < b0 || b1 < a0) return false;
  // The spans overlap: numpy's exact test (other columns of the same array share none).
  return py::module_::import("numpy").attr("shares_memory")(a, b).cast<bool>();
}

/// "(a, b)", or "(a,)" for one value.
std::string tuple_text(const std::vector<py::ssize_t>& v) {
  std::string s = "(";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
  return s + (v.size() == 1 ? ",)" : ")");
}

std::string strides_text(const py::array& a) {
  return tuple_text(std::vector<py::ssize_t>(a.strides(), a.strides() + a.ndim()));
}

/// The caller's output array `obj` after the checks of batch_outputs(); `where` names it in
/// errors ("project: out[0] (uv)"), `layout_ok` says whether its strides are ones the call writes.
template <class LayoutOk>
py::array out_array(const std::string& where, const py::handle& obj, const py::dtype& dtype,
                    const std::string& dtype_note, const std::vector<py::ssize_t>& shape,
                    const LayoutOk& layout_ok, const std::string& layout) {
  if (!py::isinstance<py::array>(obj)) {
    throw py::type_error(where + " must be a numpy array or None, got " +
                         std::string(py::str(obj.get_type().attr("__name__"))));
  }
  const auto a = py::reinterpret_borrow<py::array>(obj);
  if (!a.dtype().is(dtype)) {
    throw py::type_error(where + " must have dtype " + dtype.attr("name").cast<std::string>() +
                         dtype_note + ", got " + std::string(py::str(a.dtype())));
  }
  if (std::vector<py::ssize_t>(a.shape(), a.shape() + a.ndim()) != shape) {
    throw py::value_error(where + " must have shape " + tuple_text(shape) + ", got " +
                          shape_text(a));
  }
  if (!a.writeable()) throw py::value_error(where + " is read-only");
  if (a.size() > 0 && !layout_ok(a)) {  // (numpy gives empty arrays any strides)
    throw py::value_error(where + " must be " + layout + "; got strides " + strides_text(a));
  }
  return a;
}

}  // namespace

template <class T>
py::tuple BatchOutputs<T>::result() const {
  if (jacobian.is_none()) return py::make_tuple(values, valid);
  return py::make_tuple(values, valid, jacobian);
}

template <class T>
BatchOutputs<T> batch_outputs(const BatchNames& names, Eigen::Index n, int k, int kj,
                              bool jacobians, const py::handle& out, const py::array& input) {
  const std::size_t count = jacobians ? 3 : 2;
  const std::string what[3] = {"out[0] (" + std::string(names.values) + ")", "out[1] (valid)",
                               "out[2] (" + std::string(names.jacobian) + ")"};
  const std::string where = std::string(names.function) + ": ";
  std::vector<py::object> given(count, py::none());
  if (!out.is_none()) {
    const std::string expected = "(" + std::string(names.values) + ", valid" +
                                 (jacobians ? ", " + std::string(names.jacobian) : "") + ")";
    if (!py::isinstance<py::tuple>(out) && !py::isinstance<py::list>(out)) {
      throw py::type_error(std::string(names.function) + ": out must be a tuple " + expected +
                           " of arrays or None");
    }
    const auto s = py::reinterpret_borrow<py::sequence>(out);
    if (s.size() != count) {
      throw py::value_error(std::string(names.function) + ": out must hold " +
                            std::to_string(count) + " entries " + expected + ", got " +
                            std::to_string(s.size()));
    }
    for (std::size_t i = 0; i < count; ++i) given[i] = s[i];
  }
  const py::ssize_t N = py::ssize_t(n), item = sizeof(T);
  const py::dtype dt = py::dtype::of<T>(), db = py::dtype::of<bool>();
  const std::vector<py::ssize_t> shapes[3] = {{N, k}, {N}, {N, k, kj}};
  const std::vector<py::ssize_t> jac_strides{k * kj * item, item, k * item};
  std::vector<py::object> arrays(count);  // null where fresh arrays are needed
  const std::string like = input.dtype().is(dt) ? " like the " + std::string(names.input) : "";
  if (!given[0].is_none()) {
    arrays[0] = out_array(
        where + what[0], given[0], dt, like, shapes[0],
        [&](const py::array& a) {
          return a.strides(1) == item &&
                 (N <= 1 || (a.strides(0) % item == 0 && a.strides(0) >= k * item));
        },
        "C-contiguous (or rows of a wider array): each row's coordinates adjacent");
  }
  if (!given[1].is_none()) {
    arrays[1] = out_array(
        where + what[1], given[1], db, "", shapes[1],
        [&](const py::array& a) { return N <= 1 || a.strides(0) == 1; }, "contiguous");
  }
  if (jacobians && !given[2].is_none()) {
    const std::string layout = "laid out as " + std::string(names.function) +
                               " returns it, strides " + tuple_text(jac_strides) +
                               ", as np.empty((N, " + std::to_string(kj) + ", " +
                               std::to_string(k) + "), dtype).transpose(0, 2, 1) has";
    arrays[2] = out_array(
        where + what[2], given[2], dt, like, shapes[2],
        [&](const py::array& a) {
          return a.strides(1) == jac_strides[1] && a.strides(2) == jac_strides[2] &&
                 (N <= 1 || a.strides(0) == jac_strides[0]);
        },
        layout);
  }
  const auto array = [&](std::size_t i) { return py::reinterpret_borrow<py::array>(arrays[i]); };
  for (std::size_t i = 0; i < count; ++i) {
    if (!arrays[i]) continue;
    if (shares_memory(array(i), input)) {
      throw py::value_error(where + what[i] + " shares memory with the " + names.input);
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (arrays[j] && shares_memory(array(i), array(j))) {
        throw py::value_error(where + what[j] + " and " + what[i] + " share memory");
      }
    }
  }
  // Fresh arrays: the values and the mask in one block, the Jacobian (often dropped) in its own.
  std::vector<ArraySpec> fresh;
  if (!arrays[0]) fresh.push_back({dt, shapes[0], {}});
  if (!arrays[1]) fresh.push_back({db, shapes[1], {}});
  if (!fresh.empty()) {
    std::vector<py::array> made = new_arrays(fresh);
    std::size_t next = 0;
    if (!arrays[0]) arrays[0] = made[next++];
    if (!arrays[1]) arrays[1] = made[next++];
  }
  if (jacobians && !arrays[2]) arrays[2] = new_arrays({{dt, shapes[2], jac_strides}})[0];
  BatchOutputs<T> o;
  o.values = array(0);
  o.valid = array(1);
  o.values_data = static_cast<T*>(o.values.mutable_data());
  o.values_stride = N <= 1 ? k : Eigen::Index(o.values.strides(0) / item);
  o.valid_data = static_cast<bool*>(o.valid.mutable_data());
  if (jacobians) {
    o.jacobian = arrays[2];
    o.jacobian_data = static_cast<T*>(array(2).mutable_data());
  }
  return o;
}

template struct BatchOutputs<float>;
template struct BatchOutputs<double>;
template BatchOutputs<float> batch_outputs<float>(const BatchNames&, Eigen::Index, int, int, bool,
                                                  const py::handle&, const py::array&);
template BatchOutputs<double> batch_outputs<double>(const BatchNames&, Eigen::Index, int, int, bool,
                                                    const py::handle&, const py::array&);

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

constexpr BatchNames kProjectNames{"project", "points", "uv", "d_uv_d_point"};
constexpr BatchNames kUnprojectNames{"unproject", "uv", "rays", "d_ray_d_uv"};

/// project (KIn = 3, KOut = 2) or unproject (2, 3) of every row of `input`.
template <int KIn, int KOut, class T>
py::tuple batch(const AnyCamera<T>& camera, const py::array& input, bool jacobians, int threads,
                const py::handle& out) {
  constexpr bool kProject = KIn == 3;
  const BatchNames& names = kProject ? kProjectNames : kUnprojectNames;
  if (threads < 0) throw py::value_error("threads must be >= 0 (0: one per hardware thread)");
  const Rows<T> in = rows<T>(input, KIn, kProject ? "project: points" : "unproject: uv");
  const Eigen::Index n = in.n;
  const BatchOutputs<T> o = batch_outputs<T>(names, n, KOut, KIn, jacobians, out, input);
  {
    using Out = Eigen::Matrix<T, KOut, Eigen::Dynamic>;
    const Eigen::Map<const Eigen::Matrix<T, KIn, Eigen::Dynamic>, 0, Eigen::OuterStride<>> points(
        in.data, KIn, n, Eigen::OuterStride<>(in.stride));
    Eigen::Map<Out, 0, Eigen::OuterStride<>> result(o.values_data, KOut, n,
                                                    Eigen::OuterStride<>(o.values_stride));
    Eigen::Map<ValidMask> mask(o.valid_data, n);
    // The Jacobians are KOut x (KIn n), column-major: entry (r, c) of point i is at
    // (KIn i + c) KOut + r, the (N, KOut, KIn) array's strides (KIn KOut, 1, KOut) elements.
    Eigen::Map<Out> jac(o.jacobian_data, KOut, jacobians ? KIn * n : 0);
    Parallel parallel;
    parallel.threads = threads;
    py::gil_scoped_release release;
    if constexpr (kProject) {
      project_points(camera, points, result, mask, jacobians ? &jac : nullptr, parallel);
    } else {
      unproject_points(camera, points, result, mask, jacobians ? &jac : nullptr, parallel);
    }
  }
  return o.result();
}

template <int KIn, int KOut>
py::tuple batch_dispatch(const Camera& camera, const py::handle& obj, bool jacobians, int threads,
                         const py::handle& out) {
  const py::array a = as_array(obj);
  switch (dtype_of(a)) {
    case Dtype::kFloat32:
      return batch<KIn, KOut>(camera.f(), a, jacobians, threads, out);
    case Dtype::kFloat64:
      return batch<KIn, KOut>(camera.d(), a, jacobians, threads, out);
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
out: arrays to write the results into instead of new ones, as numpy's ufuncs take them: a
tuple (uv, valid), or (uv, valid, d_uv_d_point) with jacobians=True, each an array or None (a
new one); the same arrays are returned. Each must have the dtype and shape returned, be
writeable, share no memory with the points or another output, and be laid out as returned:
uv C-contiguous or rows of a wider array, valid contiguous, d_uv_d_point with each point's
2x3 block column-major (np.empty((N, 3, 2), dtype).transpose(0, 2, 1), or a Jacobian array a
call returned). New results of 4 MiB or more are allocated on 2 MiB (huge) pages.
Raises TypeError for another dtype, ValueError for another shape (of the points or of out).)";

constexpr const char* kUnprojectDoc = R"(Unprojects pixels to unit rays.

uv: (N, 2) float32 or float64 array of pixels (pixel centres at integer coordinates).
Returns (rays, valid): rays (N, 3) of unit length, valid (N,) bool; with jacobians=True also
d_ray_d_uv, (N, 3, 2) with each point's 3x2 block column-major. out: (rays, valid) or (rays,
valid, d_ray_d_uv) to write into (np.empty((N, 2, 3), dtype).transpose(0, 2, 1) for the
Jacobian). Same array rules as project().)";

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
           py::arg("threads") = 1, py::kw_only(), py::arg("out") = py::none(), kProjectDoc)
      .def("unproject", &batch_dispatch<2, 3>, py::arg("uv"), py::arg("jacobians") = false,
           py::arg("threads") = 1, py::kw_only(), py::arg("out") = py::none(), kUnprojectDoc)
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
