// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Shared pieces of the Python module: the camera wrapper and the numpy array checks.
///
/// Arrays: points are (N, 3), pixels (N, 2) float32 or float64 arrays, one row per point. A
/// C-contiguous (N, K) array has the memory layout of a column-major K x N Eigen matrix, so it is
/// mapped without a copy; rows further apart (a slice of a wider array) are mapped with their
/// outer stride; anything else (a transposed view, a step inside a row) is copied once.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "fishproj/camera/any_camera.hpp"
#include "fishproj/camera/batch.hpp"
#include "fishproj/warp/crop_camera.hpp"

namespace fishproj {
enum class AntiAlias;  // fishproj/warp/fused_warp.hpp
}  // namespace fishproj

namespace fishproj::python {

namespace py = pybind11;

/// A camera of the Python module: one model with its parameters in double and in float, so that
/// float32 arrays run through the float kernels and float64 arrays through the double ones.
/// Polymorphic so that pybind11 returns the most derived class (fishproj.DoubleSphere, ...).
class Camera {
 public:
  /// \throws std::invalid_argument (ValueError) for an unknown name, a wrong parameter count,
  /// non-finite parameters or parameters outside the model's domain.
  Camera(const std::string& name, const Eigen::VectorXd& params);
  explicit Camera(const AnyCamera<double>& camera);
  virtual ~Camera() = default;

  const AnyCamera<double>& d() const { return d_; }
  const AnyCamera<float>& f() const { return f_; }

 private:
  AnyCamera<double> d_;
  AnyCamera<float> f_;
};

/// The Python object of the camera's own class (DoubleSphere for "ds", ...).
py::object wrap_camera(const AnyCamera<double>& camera);

/// A read-only (N, K) float view of a numpy array (or anything np.asarray takes).
template <class T>
struct Rows {
  py::array keep;  ///< holds the memory (the caller's array or a copy)
  const T* data = nullptr;
  Eigen::Index n = 0;
  Eigen::Index stride = 0;  ///< elements from one row to the next
  Eigen::Map<const Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>, 0, Eigen::OuterStride<>>
  matrix(int k) const {
    return {data, k, n, Eigen::OuterStride<>(stride)};
  }
};

/// The numpy dtype of `a` as "float32" / "float64" / other; `a` must be an array.
enum class Dtype { kFloat32, kFloat64, kOther };
Dtype dtype_of(const py::array& a);

/// `obj` as a numpy array (np.asarray for lists and tuples).
py::array as_array(const py::handle& obj);

/// Checks that `a` is a float32 / float64 array of shape (N, k) and returns it as rows of T.
/// \throws py::type_error for another dtype, py::value_error for another shape.
template <class T>
Rows<T> rows(const py::array& a, int k, const char* what);

/// As rows(), converting any float or integer dtype to T (for small inputs such as poses).
template <class T>
Rows<T> rows_any(const py::handle& obj, int k, const char* what);

/// What a batch call (project, unproject, point transfer) and its arrays are called in errors.
struct BatchNames {
  const char* function;  ///< "project"
  const char* input;     ///< "points"
  const char* values;    ///< "uv"
  const char* jacobian;  ///< "d_uv_d_point"
};

/// The arrays a batch call of N points writes: `values` (N, K) of T, `valid` (N,) bool and,
/// where asked for, `jacobian` (N, K, KJ) of T with each point's K x KJ block column-major
/// (strides (K KJ, 1, K) elements, the batch functions' layout); `jacobian` is None otherwise.
template <class T>
struct BatchOutputs {
  py::array values, valid;
  py::object jacobian = py::none();
  T* values_data = nullptr;
  Eigen::Index values_stride = 0;  ///< elements from one point's values to the next
  bool* valid_data = nullptr;
  T* jacobian_data = nullptr;
  /// (values, valid) or (values, valid, jacobian).
  py::tuple result() const;
};

/// The output arrays of a batch call on the `n` points of `input`: the caller's where `out`
/// gives them (None, or a sequence of one array or None per output, as numpy's ufuncs take),
/// fresh ones for the rest. The caller's arrays are written in place: each must be a numpy
/// array of the dtype and shape the call returns, writeable, laid out as the call writes
/// (values: rows of adjacent coordinates, C-contiguous or rows of a wider array; valid:
/// contiguous; jacobian: the layout the call returns), and share no memory with `input` or
/// with another output. Fresh arrays are allocated as cameras.cpp's Block says (the values and
/// the mask of one call in one block of memory, freed when both are gone; the Jacobian in its own).
/// \throws py::type_error for an entry that is not an array or has another dtype,
/// py::value_error for the wrong number of entries, another shape or layout, a read-only array
/// or shared memory.
template <class T>
BatchOutputs<T> batch_outputs(const BatchNames& names, Eigen::Index n, int k, int kj,
                              bool jacobians, const py::handle& out, const py::array& input);

/// (N, K) numpy array of the columns of a K x N matrix (copied).
template <class M>
py::array_t<typename M::Scalar> to_rows(const Eigen::MatrixBase<M>& m) {
  py::array_t<typename M::Scalar> out(std::vector<py::ssize_t>{m.cols(), m.rows()});
  auto o = out.template mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < m.cols(); ++i) {
    for (Eigen::Index k = 0; k < m.rows(); ++k) o(i, k) = m(k, i);
  }
  return out;
}

/// A matrix as a C-contiguous numpy array of the same shape (copied).
template <class M>
py::array_t<typename M::Scalar> to_matrix(const Eigen::MatrixBase<M>& m) {
  py::array_t<typename M::Scalar> out(std::vector<py::ssize_t>{m.rows(), m.cols()});
  auto o = out.template mutable_unchecked<2>();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) o(r, c) = m(r, c);
  }
  return out;
}

/// A row of flags as a 1-D bool array (copied).
template <class A>
py::array_t<bool> to_flags(const A& a) {
  py::array_t<bool> out(py::ssize_t(a.size()));
  for (Eigen::Index i = 0; i < a.size(); ++i) out.mutable_data()[i] = a(i);
  return out;
}

/// A vector of doubles / a row of bools as a 1-D numpy array (copied).
py::array_t<double> to_vector(const Eigen::Ref<const Eigen::VectorXd>& v);

/// A finite 3x3 matrix from Python (anything np.asarray takes). \throws py::value_error.
Eigen::Matrix3d matrix3(const py::handle& obj, const char* what);

/// A crop camera with the input camera and image size it was made for (fishproj.CropCamera),
/// so that its methods need no more arguments.
struct Crop {
  CropCamera<double> crop;
  AnyCamera<double> input;
  Eigen::Vector2i image_size;
};

/// A projection given as fishproj.Projection or as its short name ("PH", "ds", ...).
/// \throws py::value_error for an unknown name, py::type_error for another type.
Projection projection_arg(const py::handle& obj);

/// A box given as fishproj.Box or as a sequence (x, y, width, height).
Box box_arg(const py::handle& obj);

/// The anti-aliasing of a warp by its name ('none', 'supersample', 'pyramid'), and back.
/// \throws py::value_error for another name.
AntiAlias anti_alias_arg(const std::string& name);
const char* anti_alias_name(AntiAlias a);

void init_cameras(py::module_& m);
void init_crops(py::module_& m);
void init_pose(py::module_& m);
void init_calib(py::module_& m);

}  // namespace fishproj::python
