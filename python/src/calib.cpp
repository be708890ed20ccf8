// fishproj — wide-angle camera geometry. BSD-3-Clause.
// Calibration, model conversion and calibration files of the Python module.
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "fishproj/calib/calibrate.hpp"
#include "fishproj/calib/convert.hpp"
#include "fishproj/io/formats.hpp"

namespace fishproj::python {

namespace {

py::array_t<double> isometry_array(const Eigen::Isometry3d& T) { return to_matrix(T.matrix()); }

Eigen::Isometry3d isometry_arg(const py::handle& obj) {
  const Rows<double> r = rows_any<double>(obj, 4, "T_imu_cam");
  if (r.n != 4) throw py::value_error("T_imu_cam: expected a 4x4 matrix");
  Eigen::Isometry3d T;
  T.matrix() = r.matrix(4).transpose();
  return T;
}

std::vector<Eigen::Vector3d> points3(const py::handle& obj, const char* what) {
  const Rows<double> r = rows_any<double>(obj, 3, what);
  std::vector<Eigen::Vector3d> out(std::size_t(r.n));
  for (Eigen::Index i = 0; i < r.n; ++i) out[std::size_t(i)] = r.matrix(3).col(i);
  return out;
}

std::vector<Eigen::Vector2d> points2(const py::handle& obj, const char* what) {
  const Rows<double> r = rows_any<double>(obj, 2, what);
  std::vector<Eigen::Vector2d> out(std::size_t(r.n));
  for (Eigen::Index i = 0; i < r.n; ++i) out[std::size_t(i)] = r.matrix(2).col(i);
  return out;
}

Eigen::VectorXd vector_arg(const py::handle& obj, const char* what) {
  const Rows<double> r = rows_any<double>(as_array(obj).attr("reshape")(-1, 1), 1, what);
  Eigen::VectorXd v(r.n);
  for (Eigen::Index i = 0; i < r.n; ++i) v[i] = r.data[i * r.stride];
  return v;
}

py::dict calibrate_py(const std::string& model, int width, int height, const py::list& board,
                      const py::list& corners, const std::vector<std::string>& fixed,
                      const py::object& initial_params, const std::string& loss,
                      double loss_scale_px, int max_iterations, bool covariance) {
  if (board.size() != corners.size()) {
    throw py::value_error("calibrate: " + std::to_string(board.size()) + " board point sets but " +
                          std::to_string(corners.size()) + " corner sets");
  }
  std::vector<CalibrationView> views(board.size());
  for (std::size_t v = 0; v < views.size(); ++v) {
    views[v].board_points = points3(board[v], "board_points");
    views[v].corners = points2(corners[v], "corners");
  }
  CalibrationOptions o;
  o.fixed = fixed;
  if (!initial_params.is_none()) o.initial_params = vector_arg(initial_params, "initial_params");
  if (loss == "huber") {
    o.loss = RobustLoss::kHuber;
  } else if (loss == "cauchy") {
    o.loss = RobustLoss::kCauchy;
  } else if (loss == "none") {
    o.loss = RobustLoss::kNone;
  } else {
    throw py::value_error("loss: expected 'huber', 'cauchy' or 'none', got '" + loss + "'");
  }
  o.loss_scale_px = loss_scale_px;
  o.max_iterations = max_iterations;
  o.covariance = covariance;
  CalibrationResult r;
  {
    py::gil_scoped_release release;
    r = calibrate(model, width, height, views, o);
  }
  py::dict d;
  d["model"] = r.model;
  d["camera"] = wrap_camera(r.camera);
  d["params"] = to_vector(r.params);
  d["param_names"] = r.param_names;
  d["std_devs"] = r.std_devs ? py::object(to_vector(*r.std_devs)) : py::object(py::none());
  py::list poses, residuals;
  for (const Eigen::Isometry3d& T : r.T_cam_board) poses.append(isometry_array(T));
  for (const auto& view : r.residuals) {
    Eigen::Matrix<double, 2, Eigen::Dynamic> m(2, Eigen::Index(view.size()));
    for (std::size_t i = 0; i < view.size(); ++i) m.col(Eigen::Index(i)) = view[i];
    residuals.append(to_rows(m));
  }
  d["T_cam_board"] = poses;
  d["residuals"] = residuals;
  d["view_rms_px"] = r.view_rms_px;
  d["rms_px"] = r.rms_px;
  d["sigma_px"] = r.sigma_px;
  d["outlier_threshold_px"] = r.outlier_threshold_px;
  py::list outliers;
  for (const CalibrationOutlier& out : r.outliers) {
    outliers.append(py::make_tuple(out.view, out.point, out.error_px));
  }
  d["outliers"] = outliers;
  d["iterations"] = r.iterations;
  return d;
}

py::dict convert_py(const Camera& source, int width, int height, const std::string& target,
                    double max_angle_deg, int samples, bool fix_principal_point,
                    const py::object& initial_params, int max_iterations) {
  ConversionOptions o;
  o.max_angle_deg = max_angle_deg;
  o.samples = samples;
  o.fix_principal_point = fix_principal_point;
  o.max_iterations = max_iterations;
  if (!initial_params.is_none()) o.initial_params = vector_arg(initial_params, "initial_params");
  ConversionResult r;
  {
    py::gil_scoped_release release;
    r = convert_camera(source.d(), width, height, target, o);
  }
  py::dict d;
  d["camera"] = wrap_camera(r.camera);
  d["rms_px"] = r.rms_px;
  d["max_px"] = r.max_px;
  d["fov_deg"] = r.fov_deg;
  d["samples"] = r.samples;
  d["samples_dropped"] = r.samples_dropped;
  d["converged"] = r.converged;
  py::list bands;
  for (const ConversionBand& b : r.bands) {
    py::dict bd;
    bd["angle_min_deg"] = b.angle_min_deg;
    bd["angle_max_deg"] = b.angle_max_deg;
    bd["samples"] = b.samples;
    bd["rms_px"] = b.rms_px;
    bd["max_px"] = b.max_px;
    bands.append(bd);
  }
  d["bands"] = bands;
  return d;
}

std::vector<io::CameraCalibration> calibrations_arg(const py::handle& obj) {
  std::vector<io::CameraCalibration> out;
  for (const py::handle& h : obj) out.push_back(h.cast<io::CameraCalibration>());
  return out;
}

}  // namespace

void init_calib(py::module_& m) {
  py::register_exception<CalibrationError>(m, "CalibrationError", PyExc_RuntimeError);
  py::register_exception<ConversionError>(m, "ConversionError", PyExc_RuntimeError);
  py::register_exception<io::FileError>(m, "FileError", PyExc_RuntimeError);

  py::class_<io::CameraCalibration>(m, "CameraCalibration", "One camera of a calibration file.")
      .def(py::init([](const Camera& camera, int width, int height, const std::string& label,
                       const py::object& T_imu_cam) {
             io::CameraCalibration c;
             c.camera = camera.d();
             c.width = width;
             c.height = height;
             c.label = label;
             if (!T_imu_cam.is_none()) c.T_imu_cam = isometry_arg(T_imu_cam);
             return c;
           }),
           py::arg("camera"), py::arg("width"), py::arg("height"), py::arg("label") = "cam0",
           py::arg("T_imu_cam") = py::none())
      .def_readonly("label", &io::CameraCalibration::label)
      .def_readonly("width", &io::CameraCalibration::width)
      .def_readonly("height", &io::CameraCalibration::height)
      .def_property_readonly("camera",
                             [](const io::CameraCalibration& c) { return wrap_camera(c.camera); })
      .def_property_readonly("model",
                             [](const io::CameraCalibration& c) { return std::string(c.model()); })
      .def_property_readonly(
          "T_imu_cam",
          [](const io::CameraCalibration& c) {
            return c.T_imu_cam ? py::object(isometry_array(*c.T_imu_cam)) : py::object(py::none());
          },
          "4x4 pose of the camera in the IMU frame (p_imu = T_imu_cam @ p_cam), or None.");

  m.def(
      "read_calibration",
      [](const std::string& path, const py::object& size) {
        std::optional<io::ImageSize> s;
        if (!size.is_none()) s = size.cast<io::ImageSize>();
        return io::read_calibration(path, s);
      },
      py::arg("path"), py::arg("image_size") = py::none(),
      R"(Every camera of a Kalibr camchain YAML, basalt calibration JSON or OpenCV fisheye YAML,
recognised by content; image_size = (width, height) for OpenCV files without one.
Raises fishproj.FileError with the file, field and problem in its message.)");
  m.def("read_kalibr", &io::read_kalibr, py::arg("path"), "The cameras of a Kalibr camchain.");
  m.def("read_basalt", &io::read_basalt, py::arg("path"),
        "The cameras of a basalt calibration JSON.");
  m.def(
      "write_calibration",
      [](const std::string& path, const py::handle& cameras, bool allow_unsupported) {
        io::KalibrWriteOptions o;
        o.allow_unsupported = allow_unsupported;
        return io::write_calibration(path, calibrations_arg(cameras), o);
      },
      py::arg("path"), py::arg("cameras"), py::arg("allow_unsupported") = false,
      R"(Writes CameraCalibrations to `path`: .json as basalt JSON, .yaml / .yml as a Kalibr
camchain. Returns the Kalibr writer's warnings (with allow_unsupported). Raises fishproj.FileError.)");

  m.def("calibrate", &calibrate_py, py::arg("model"), py::arg("width"), py::arg("height"),
        py::arg("board_points"), py::arg("corners"), py::kw_only(),
        py::arg("fixed") = std::vector<std::string>(), py::arg("initial_params") = py::none(),
        py::arg("loss") = "huber", py::arg("loss_scale_px") = 1.0, py::arg("max_iterations") = 200,
        py::arg("covariance") = true,
        R"(Fits a model ("ds", "kb4", "equidistant" / "ef", "pinhole") to views of a planar target.

board_points: a list with one (N, 3) array per view (metres, z = 0); corners: the matching
(N, 2) pixel arrays. Returns a dict: camera, params, param_names, std_devs, T_cam_board (4x4
per view), residuals, view_rms_px, rms_px, sigma_px, outliers [(view, point, px)], iterations.
Raises fishproj.CalibrationError (too few views, collinear or NaN corners, failed solve).)");
  m.def("convert", &convert_py, py::arg("camera"), py::arg("width"), py::arg("height"),
        py::arg("to_model"), py::kw_only(), py::arg("max_angle_deg") = 180.0,
        py::arg("samples") = 80, py::arg("fix_principal_point") = false,
        py::arg("initial_params") = py::none(), py::arg("max_iterations") = 200,
        R"(Fits another model to a camera over a width x height image, up to max_angle_deg off the
axis. Returns a dict: camera, rms_px, max_px, fov_deg, samples, samples_dropped, converged,
bands. Raises fishproj.ConversionError.)");
}

}  // namespace fishproj::python
