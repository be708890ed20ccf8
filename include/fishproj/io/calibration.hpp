// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// What every calibration-file reader of fishproj returns, the one exception they throw, and
/// the checks they share.
///
/// A reader returns complete cameras or throws io::FileError: a camera is never returned with
/// a field missing, out of range or defaulted. The error names the file, the field (as a path:
/// `cam0.intrinsics[1]`, `value0.intrinsics[0].intrinsics.alpha`, or `line 3, column 7` for a
/// syntax error) and the problem.
///
/// Pixel convention: all supported formats (Kalibr, basalt, OpenCV) put the centre of the
/// top-left pixel at (0, 0), as fishproj does, so principal points are copied unchanged.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "fishproj/camera/any_camera.hpp"

namespace fishproj::io {

/// A calibration file that cannot be read or written as asked: names the file, the field and
/// the problem. what() is "FILE: FIELD: PROBLEM" (or "FILE: PROBLEM" without a field).
class FileError : public std::runtime_error {
 public:
  FileError(std::string file, std::string field, std::string problem)
      : std::runtime_error(file + ": " + (field.empty() ? "" : field + ": ") + problem),
        file_(std::move(file)),
        field_(std::move(field)),
        problem_(std::move(problem)) {}

  const std::string& file() const { return file_; }
  /// The field's path in the file (empty when the problem is the file itself).
  const std::string& field() const { return field_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string file_, field_, problem_;
};

/// One calibrated camera: the model with its parameters, the image size it was calibrated at,
/// and where the file gives it, the camera's pose.
struct CameraCalibration {
  /// The camera's name in the file ("cam0", "cam1", ... for Kalibr and basalt).
  std::string label = "cam0";
  AnyCamera<double> camera;
  int width = 0;
  int height = 0;
  /// Pose of the camera in the IMU (body) frame, p_imu = T_imu_cam * p_cam: basalt's
  /// `T_imu_cam`, the inverse of Kalibr's `T_cam_imu`; empty where the file has none.
  std::optional<Eigen::Isometry3d> T_imu_cam;

  /// The fishproj model name ("ds", "kb4", "pinhole", ...), as AnyCamera::from_name takes it.
  std::string_view model() const { return camera.name(); }
};

/// The names of a model's parameters in fishproj's storage order (the names basalt uses).
inline std::vector<std::string> param_names(std::string_view model) {
  std::vector<std::string> names = {"fx", "fy", "cx", "cy"};
  if (model == DoubleSphere<double>::kName) {
    names.insert(names.end(), {"xi", "alpha"});
  } else if (model == KannalaBrandt4<double>::kName) {
    names.insert(names.end(), {"k1", "k2", "k3", "k4"});
  } else if (model == UnifiedCamera<double>::kName) {
    names.insert(names.end(), {"alpha"});
  } else if (model == ExtendedUnifiedCamera<double>::kName) {
    names.insert(names.end(), {"alpha", "beta"});
  } else if (model == FieldOfView<double>::kName) {
    names.insert(names.end(), {"w"});
  } else if (model == PinholeRadTan<double>::kName) {
    names.insert(names.end(), {"k1", "k2", "p1", "p2", "k3"});
  } else if (model == Omnidirectional<double>::kName) {
    names.insert(names.end(), {"xi", "k1", "k2", "p1", "p2"});
  }
  return names;
}

namespace detail {

/// The shortest text that reads back to exactly `x`, in a form YAML 1.1 readers (PyYAML,
/// Kalibr's) also take as a float: always with a '.', signed exponent ("1.0e-07").
inline std::string format_double(double x) {
  std::array<char, 64> buf{};
  const auto end = std::to_chars(buf.data(), buf.data() + buf.size(), x).ptr;
  std::string s(buf.data(), end);
  if (s.find_first_of(".ni") == std::string::npos) {  // not "nan"/"inf", no '.' yet
    const auto e = s.find('e');
    s.insert(e == std::string::npos ? s.size() : e, ".0");
  }
  return s;
}

/// The first parameter of `camera` that is out of its model's range, as (index in fishproj's
/// order, problem naming it), or nothing when all are valid. Mirrors the models' params_valid().
inline std::optional<std::pair<int, std::string>> find_bad_param(const AnyCamera<double>& camera) {
  const Eigen::VectorXd p = camera.params();
  const std::vector<std::string> names = param_names(camera.name());
  const auto bad = [&](int i, const std::string& problem) {
    return std::make_optional(std::make_pair(i, names[std::size_t(i)] + " " + problem));
  };
  for (int i = 0; i < p.size(); ++i) {
    if (!std::isfinite(p[i])) return bad(i, "is not finite");
  }
  for (int i = 0; i < 2; ++i) {
    if (!(p[i] > 0)) return bad(i, format_double(p[i]) + " is not positive");
    const double f_min = fishproj::detail::min_focal_length<double>();
    const double f_max = fishproj::detail::max_focal_length<double>();
    if (p[i] < f_min || p[i] > f_max) {
      return bad(i, format_double(p[i]) + " is out of range [" + format_double(f_min) + ", " +
                        format_double(f_max) + "]");
    }
  }
  for (int i = 2; i < 4; ++i) {
    const double c_max = fishproj::detail::max_principal_point<double>();
    if (std::abs(p[i]) > c_max) {
      return bad(i, format_double(p[i]) + " is out of range [-" + format_double(c_max) + ", " +
                        format_double(c_max) + "]");
    }
  }
  if (camera.name() == DoubleSphere<double>::kName) {
    if (!(p[4] >= -1 && p[4] <= 1)) return bad(4, format_double(p[4]) + " is out of range [-1, 1]");
    if (!(p[5] >= 0 && p[5] <= 1)) return bad(5, format_double(p[5]) + " is out of range [0, 1]");
  }
  const std::string_view model = camera.name();
  if (model == UnifiedCamera<double>::kName || model == ExtendedUnifiedCamera<double>::kName) {
    if (!(p[4] >= 0 && p[4] <= 1)) return bad(4, format_double(p[4]) + " is out of range [0, 1]");
  }
  if (model == ExtendedUnifiedCamera<double>::kName) {
    const double lo = ExtendedUnifiedCamera<double>::min_beta();
    const double hi = ExtendedUnifiedCamera<double>::max_beta();
    if (!(p[5] >= lo && p[5] <= hi)) {
      return bad(5, format_double(p[5]) + " is out of range [" + format_double(lo) + ", " +
                        format_double(hi) + "]");
    }
  }
  if (model == FieldOfView<double>::kName &&
      !(p[4] >= FieldOfView<double>::min_w() && p[4] < EIGEN_PI)) {
    return bad(4, format_double(p[4]) + " is out of range [" +
                      format_double(FieldOfView<double>::min_w()) + ", pi)");
  }
  if (model == Omnidirectional<double>::kName && !(p[4] >= 0)) {
    return bad(4, format_double(p[4]) + " is negative");
  }
  if (model == Omnidirectional<double>::kName && !(p[4] <= Omnidirectional<double>::max_xi())) {
    return bad(
        4, format_double(p[4]) + " is above " + format_double(Omnidirectional<double>::max_xi()));
  }
  // Distortion coefficients within +-max_coefficient(): KB4's k1..k4, radtan's k1 k2 p1 p2 k3,
  // omni's k1 k2 p1 p2 (the parameters from `first` on).
  int first = int(p.size());
  double k_max = 0;
  if (model == KannalaBrandt4<double>::kName) {
    first = 4;
    k_max = KannalaBrandt4<double>::max_coefficient();
  } else if (model == PinholeRadTan<double>::kName) {
    first = 4;
    k_max = PinholeRadTan<double>::max_coefficient();
  } else if (model == Omnidirectional<double>::kName) {
    first = 5;
    k_max = Omnidirectional<double>::max_coefficient();
  }
  for (int i = first; i < p.size(); ++i) {
    if (std::abs(p[i]) > k_max) {
      return bad(i, format_double(p[i]) + " is out of range [-" + format_double(k_max) + ", " +
                        format_double(k_max) + "]");
    }
  }
  if (!camera.params_valid()) return bad(0, "and the other parameters are invalid together");
  return std::nullopt;
}

/// Image size: both positive and at most 2^16 (a larger number is a broken file, not a sensor).
inline void check_resolution(const std::string& file, const std::string& field, long long width,
                             long long height) {
  constexpr long long kMax = 1 << 16;
  if (width < 1 || height < 1 || width > kMax || height > kMax) {
    throw FileError(file, field,
                    std::to_string(width) + " x " + std::to_string(height) +
                        " is not an image size (each side 1 to " + std::to_string(kMax) + ")");
  }
}

/// A rigid transform: finite, rotation orthonormal with determinant +1 (to 1e-6), last row
/// (0 0 0 1). Returns it with the rotation re-orthonormalised to double precision.
inline Eigen::Isometry3d checked_rigid(const std::string& file, const std::string& field,
                                       const Eigen::Matrix4d& m) {
  if (!m.allFinite()) throw FileError(file, field, "is not finite");
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  const double orth = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orth > 1e-6 || r.determinant() < 0 || m.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) {
    throw FileError(file, field, "is not a rigid transform (rotation and last row 0 0 0 1)");
  }
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(r).normalized().toRotationMatrix();
  t.translation() = m.topRightCorner<3, 1>();
  return t;
}

/// What every writer checks before it writes anything: a camera at least, valid parameters and
/// image sizes, and poses for every camera or for none. `field(i, what)` gives the format's
/// path of camera i's "intrinsics", "resolution" or "pose".
template <class Field>
void check_writable(const std::string& file, const std::vector<CameraCalibration>& cameras,
                    Field field) {
  if (cameras.empty()) throw FileError(file, "", "no camera to write");
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    const CameraCalibration& c = cameras[i];
    if (const auto bad = find_bad_param(c.camera)) {
      throw FileError(file, field(i, "intrinsics"), bad->second);
    }
    check_resolution(file, field(i, "resolution"), c.width, c.height);
    if (c.T_imu_cam.has_value() != cameras[0].T_imu_cam.has_value()) {
      throw FileError(file, field(i, "pose"),
                      "camera poses must be given for every camera or for none");
    }
  }
}

/// The whole file as text. \throws FileError when the path is missing, not a regular file,
/// unreadable or empty.
inline std::string read_text_file(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) throw FileError(path, "", "no such file");
  if (!fs::is_regular_file(status)) {
    throw FileError(path, "",
                    fs::is_directory(status) ? "is a directory, not a file" : "is not a file");
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in || in.bad()) throw FileError(path, "", "cannot be read");
  std::string s = text.str();
  if (s.find_first_not_of(" \t\r\n") == std::string::npos) throw FileError(path, "", "is empty");
  return s;
}

/// Writes the text whole (it is produced in full before the file is opened).
inline void write_text_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw FileError(path, "", "cannot be opened for writing");
  out << text;
  out.close();
  if (!out) throw FileError(path, "", "write failed");
}

}  // namespace detail
}  // namespace fishproj::io
