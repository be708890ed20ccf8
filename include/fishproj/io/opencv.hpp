// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// OpenCV camera calibrations saved with cv::FileStorage as YAML, read and written: the
/// standard model of `cv::calibrateCamera` (PinholeRadTan), `cv::omnidir::calibrate` (Mei's
/// model, Omnidirectional) and `cv::fisheye::calibrate` (KannalaBrandt4, read by
/// opencv_fisheye.hpp).
///
/// | file                                                         | fishproj                  |
/// |--------------------------------------------------------------|---------------------------|
/// | `camera_matrix` / `K`, `distortion_coefficients` / `D` with 5, 8, 12 or 14 coefficients (k1 k2
/// p1 p2 k3 [k4 k5 k6 [s1..s4 [tx ty]]]) | `radtan` [fx fy cx cy k1 k2 p1 p2 k3] | | the same with
/// 4 coefficients and `fisheye_model: 0`          | `radtan`, k3 = 0          | | `K`, `D` (k1 k2
/// p1 p2), `xi` (a number or a 1x1 matrix)      | `omni` [fx fy cx cy xi k1 k2 p1 p2] | | `K`, `D`
/// with 4 coefficients otherwise                       | `kb4` (cv::fisheye)       |
///
/// The rational (k4 k5 k6), thin-prism (s1..s4) and tilt (tx ty) coefficients are read when
/// they are zero; any that is not is an error naming it (the model has none). A skew K(0,1)
/// (cv::omnidir calibrates one) is an error as well. The image size is `image_width`,
/// `image_height`, or given by the caller. The writer writes what the reader reads: radtan as
/// `camera_matrix` + 5 `distortion_coefficients`, omni as `K`, `D`, `xi`, kb4 as `K`, `D`.
#pragma once

#include <algorithm>
#include <array>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "fishproj/io/calibration.hpp"
#include "fishproj/io/opencv_fisheye.hpp"
#include "fishproj/io/yaml_reader.hpp"

namespace fishproj::io {

/// The camera of an OpenCV FileStorage YAML given as text (labelled "cam0"), whichever of the
/// three models it holds (see the table above); `size` where the file has no image_width /
/// image_height. \throws FileError on malformed, truncated, out-of-range or unsupported content.
inline CameraCalibration parse_opencv(const std::string& text, const std::string& file = "<opencv>",
                                      std::optional<ImageSize> size = std::nullopt);
inline CameraCalibration read_opencv(const std::string& path,
                                     std::optional<ImageSize> size = std::nullopt) {
  return parse_opencv(detail::read_text_file(path), path, size);
}

/// The FileStorage YAML of a radtan, omni or kb4 camera. \throws FileError for other models
/// and invalid parameters or image sizes; `file` names the destination in the message.
inline std::string format_opencv(const CameraCalibration& camera,
                                 const std::string& file = "<opencv>");
inline void write_opencv(const std::string& path, const CameraCalibration& camera) {
  detail::write_text_file(path, format_opencv(camera, path));
}

// ---------------------------------------------------------------------------------------------

namespace detail {

/// The data of a distortion matrix of any of the counts `allowed`.
inline std::vector<double> opencv_coefficients(const YamlField& d,
                                               const std::vector<int>& allowed) {
  const YamlField data = d.at("data");
  const int n = data.node().IsSequence() ? int(data.node().size()) : -1;
  if (std::find(allowed.begin(), allowed.end(), n) == allowed.end()) {
    std::string list;
    for (int a : allowed) list += (list.empty() ? "" : ", ") + std::to_string(a);
    data.fail("has " + std::to_string(n < 0 ? 0 : n) + " coefficients, expected " + list);
  }
  return opencv_matrix(d, n);
}

inline std::string opencv_matrix_text(const std::string& name, int rows, int cols,
                                      const std::vector<double>& data) {
  std::ostringstream os;
  os << name << ": !!opencv-matrix\n   rows: " << rows << "\n   cols: " << cols
     << "\n   dt: d\n   data: [ ";
  for (std::size_t i = 0; i < data.size(); ++i) os << (i ? ", " : "") << format_double(data[i]);
  os << " ]\n";
  return os.str();
}

}  // namespace detail

inline CameraCalibration parse_opencv(const std::string& text, const std::string& file,
                                      std::optional<ImageSize> size) {
  const detail::YamlField root = detail::YamlField::parse(text, file);
  if (!root.is_map()) root.fail("expected a FileStorage map with K and D");
  const detail::YamlField d_field = detail::opencv_field(root, "D", "distortion_coefficients");
  const detail::YamlField d_data = d_field.at("data");
  const int n = d_data.node().IsSequence() ? int(d_data.node().size()) : -1;
  const bool omni = root.has("xi");
  const bool pinhole_four = root.has("fisheye_model") && root.at("fisheye_model").integer() == 0;
  if (!omni && n == 4 && !pinhole_four) return parse_opencv_fisheye(text, file, size);

  const detail::YamlField k_field = detail::opencv_field(root, "K", "camera_matrix");
  const std::vector<double> k = detail::opencv_matrix(k_field, 9);
  const std::string k_data = k_field.path() + ".data";
  if (k[1] != 0) {
    throw FileError(file, k_data + "[1]",
                    "skew " + detail::format_double(k[1]) +
                        " is not supported (fishproj's models have none; calibrate with the "
                        "skew fixed at 0)");
  }
  if (k[3] != 0 || k[6] != 0 || k[7] != 0 || k[8] != 1) {
    throw FileError(file, k_data, "is not a camera matrix (last row 0 0 1, K(1,0) = 0)");
  }

  CameraCalibration out;
  out.label = "cam0";
  std::vector<int> file_index;  // where each parameter after the first four is in D (or -1: xi)
  if (omni) {
    const std::vector<double> d = detail::opencv_coefficients(d_field, {4});
    const detail::YamlField xi_field = root.at("xi");
    const double xi = xi_field.is_map() ? detail::opencv_matrix(xi_field, 1)[0] : xi_field.number();
    Omnidirectional<double>::Params p;
    p << k[0], k[4], k[2], k[5], xi, d[0], d[1], d[2], d[3];
    out.camera = Omnidirectional<double>(p);
    file_index = {-1, 0, 1, 2, 3};
  } else {
    const std::vector<double> d = detail::opencv_coefficients(d_field, {4, 5, 8, 12, 14});
    static const char* const kExtra[] = {"k4", "k5", "k6", "s1", "s2", "s3", "s4", "tx", "ty"};
    for (std::size_t i = 5; i < d.size(); ++i) {
      if (d[i] != 0) {
        throw FileError(file, d_data.path() + "[" + std::to_string(i) + "]",
                        std::string(kExtra[i - 5]) + " = " + detail::format_double(d[i]) +
                            " is not supported: fishproj's radtan model has k1 k2 p1 p2 k3 "
                            "only (calibrate without CALIB_RATIONAL_MODEL, "
                            "CALIB_THIN_PRISM_MODEL, CALIB_TILTED_MODEL)");
      }
    }
    PinholeRadTan<double>::Params p;
    p << k[0], k[4], k[2], k[5], d[0], d[1], d[2], d[3], d.size() > 4 ? d[4] : 0.0;
    out.camera = PinholeRadTan<double>(p);
    file_index = {0, 1, 2, 3, 4};
  }
  if (const auto bad = detail::find_bad_param(out.camera)) {
    static constexpr std::array<int, 4> kIndex = {0, 4, 2, 5};
    const int i = bad->first;
    const std::string where =
        i < 4 ? k_data + "[" + std::to_string(kIndex[std::size_t(i)]) + "]"
        : file_index[std::size_t(i - 4)] < 0
            ? root.at("xi").path()
            : d_data.path() + "[" + std::to_string(file_index[std::size_t(i - 4)]) + "]";
    throw FileError(file, where, bad->second);
  }

  const ImageSize wh = detail::opencv_image_size(root, file, size);
  out.width = wh[0];
  out.height = wh[1];
  return out;
}

inline std::string format_opencv(const CameraCalibration& camera, const std::string& file) {
  detail::check_writable(file, {camera}, [](std::size_t, const std::string& what) {
    return what == "resolution" ? std::string("image_width, image_height") : what;
  });
  const Eigen::VectorXd p = camera.camera.params();
  const std::vector<double> k = {p[0], 0, p[2], 0, p[1], p[3], 0, 0, 1};
  std::string out = "%YAML:1.0\n---\nimage_width: " + std::to_string(camera.width) +
                    "\nimage_height: " + std::to_string(camera.height) + "\n";
  if (camera.model() == PinholeRadTan<double>::kName) {
    out += detail::opencv_matrix_text("camera_matrix", 3, 3, k);
    out +=
        detail::opencv_matrix_text("distortion_coefficients", 1, 5, {p[4], p[5], p[6], p[7], p[8]});
  } else if (camera.model() == Omnidirectional<double>::kName) {
    out += detail::opencv_matrix_text("K", 3, 3, k);
    out += detail::opencv_matrix_text("D", 1, 4, {p[5], p[6], p[7], p[8]});
    out += detail::opencv_matrix_text("xi", 1, 1, {p[4]});
  } else if (camera.model() == KannalaBrandt4<double>::kName) {
    out += detail::opencv_matrix_text("K", 3, 3, k);
    out += detail::opencv_matrix_text("D", 4, 1, {p[4], p[5], p[6], p[7]});
  } else {
    throw FileError(file, "",
                    "fishproj model '" + std::string(camera.model()) +
                        "' has no OpenCV equivalent (OpenCV files hold radtan, omni or kb4)");
  }
  return out;
}

}  // namespace fishproj::io
