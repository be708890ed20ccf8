// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// OpenCV fisheye calibrations (`cv::fisheye::calibrate`'s K and D, saved with
/// cv::FileStorage as YAML) read into fishproj's Kannala-Brandt model.
///
/// Read with yaml-cpp, not cv::FileStorage, so that the io layer needs no OpenCV: a
/// FileStorage YAML file is YAML with a `%YAML:1.0` directive (which yaml-cpp skips) and
/// `!!opencv-matrix` maps of `rows`, `cols`, `dt` and row-major `data`:
/// \code{.yaml}
/// %YAML:1.0
/// ---
/// image_width: 1920
/// image_height: 1200
/// K: !!opencv-matrix
///    rows: 3
///    cols: 3
///    dt: d
///    data: [ 593.5, 0., 959.5, 0., 593.5, 599.5, 0., 0., 1. ]
/// D: !!opencv-matrix
///    rows: 4
///    cols: 1
///    dt: d
///    data: [ 0.01, -0.002, 0.0004, -0.00005 ]
/// \endcode
/// `camera_matrix` and `distortion_coefficients` (the names OpenCV's calibration sample
/// writes) are taken for `K` and `D`. The image size comes from `image_width` and
/// `image_height`, or from the caller where the file has none. FileStorage's XML and JSON
/// flavours are not read (save as .yaml).
///
/// The model is OpenCV's fisheye model exactly: KannalaBrandt4 [fx fy cx cy k1 k2 k3 k4] with
/// fx = K(0,0), fy = K(1,1), cx = K(0,2), cy = K(1,2), D = (k1, k2, k3, k4); fishproj's
/// θ = atan2(ρ, z) equals OpenCV's atan(ρ / z) in front of the camera and goes on past 90°.
/// A skew K(0,1) ≠ 0 (cv::fisheye's alpha) has no KB4 equivalent and is rejected, as are D
/// with other than 4 coefficients (5 or more is OpenCV's pinhole distortion, not fisheye).
#pragma once

#include <array>
#include <optional>
#include <string>

#include "fishproj/io/calibration.hpp"
#include "fishproj/io/yaml_reader.hpp"

namespace fishproj::io {

/// An image size given by the caller for files that have none: {width, height}.
using ImageSize = std::array<int, 2>;

/// The camera of an OpenCV fisheye FileStorage YAML given as text (labelled "cam0"); `size`
/// where the file has no image_width / image_height (when both are given they must agree).
/// \throws FileError on any malformed, truncated or out-of-range content.
inline CameraCalibration parse_opencv_fisheye(const std::string& text,
                                              const std::string& file = "<opencv>",
                                              std::optional<ImageSize> size = std::nullopt);
inline CameraCalibration read_opencv_fisheye(const std::string& path,
                                             std::optional<ImageSize> size = std::nullopt) {
  return parse_opencv_fisheye(detail::read_text_file(path), path, size);
}

/// True when a parsed YAML document looks like an OpenCV camera file (has K or camera_matrix).
inline bool looks_like_opencv(const YAML::Node& root) {
  return root.IsMap() && (root["K"] || root["camera_matrix"]);
}

// ---------------------------------------------------------------------------------------------

namespace detail {

/// The field under `name` or, where absent, under `alias`; never both.
inline YamlField opencv_field(const YamlField& root, const std::string& name,
                              const std::string& alias) {
  if (root.has(name) && root.has(alias)) {
    root.at(alias).fail("given together with '" + name + "'; keep one");
  }
  return root.at(root.has(alias) ? alias : name);
}

/// The row-major data of an !!opencv-matrix with rows * cols = `count`.
inline std::vector<double> opencv_matrix(const YamlField& m, int count) {
  const std::string tag = m.node().Tag();
  if (!m.is_map() || (tag != "?" && tag != "!" && tag.find("opencv-matrix") == std::string::npos)) {
    m.fail("expected an !!opencv-matrix (rows, cols, dt, data)");
  }
  const long long rows = m.at("rows").integer(), cols = m.at("cols").integer();
  const std::string dt = m.at("dt").text();
  if (dt != "d" && dt != "f") m.at("dt").fail("expected 'd' or 'f', got '" + dt + "'");
  // Each side bounded before the product, which could overflow for sides of 2^32 and more.
  if (rows < 1 || cols < 1 || rows > count || cols > count || rows * cols != count) {
    m.fail("expected " + std::to_string(count) + " elements, got " + std::to_string(rows) + " x " +
           std::to_string(cols));
  }
  return m.at("data").numbers(count);
}

/// The image size of an OpenCV FileStorage calibration: `image_width` / `image_height` where
/// the file has them (and equal to `size` where both are given), else `size`.
inline ImageSize opencv_image_size(const YamlField& root, const std::string& file,
                                   const std::optional<ImageSize>& size) {
  if (root.has("image_width") || root.has("image_height") || !size) {
    const long long w = root.at("image_width").integer(), h = root.at("image_height").integer();
    check_resolution(file, "image_width, image_height", w, h);
    if (size && ((*size)[0] != w || (*size)[1] != h)) {
      throw FileError(file, "image_width, image_height",
                      std::to_string(w) + " x " + std::to_string(h) + " differs from the " +
                          std::to_string((*size)[0]) + " x " + std::to_string((*size)[1]) +
                          " given");
    }
    return {int(w), int(h)};
  }
  check_resolution(file, "image size given", (*size)[0], (*size)[1]);
  return *size;
}

}  // namespace detail

inline CameraCalibration parse_opencv_fisheye(const std::string& text, const std::string& file,
                                              std::optional<ImageSize> size) {
  const detail::YamlField root = detail::YamlField::parse(text, file);
  if (!root.is_map()) root.fail("expected a FileStorage map with K and D");
  const detail::YamlField k_field = detail::opencv_field(root, "K", "camera_matrix");
  const detail::YamlField d_field = detail::opencv_field(root, "D", "distortion_coefficients");
  const std::vector<double> k = detail::opencv_matrix(k_field, 9);
  const detail::YamlField d_data = d_field.at("data");
  if (d_data.node().IsSequence() && d_data.node().size() >= 5) {
    d_data.fail("has " + std::to_string(d_data.node().size()) +
                " coefficients: that is OpenCV's pinhole distortion, cv::fisheye has 4");
  }
  const std::vector<double> d = detail::opencv_matrix(d_field, 4);
  const std::string k_data = k_field.path() + ".data";
  const double skew_tolerance = 1e-12 * std::abs(k[0]);
  if (std::abs(k[1]) > skew_tolerance) {
    throw FileError(file, k_data + "[1]",
                    "skew " + detail::format_double(k[1]) +
                        " is not supported (KB4 has none; calibrate with "
                        "cv::fisheye::CALIB_FIX_SKEW)");
  }
  if (k[3] != 0 || k[6] != 0 || k[7] != 0 || k[8] != 1) {
    throw FileError(file, k_data, "is not a camera matrix (last row 0 0 1, K(1,0) = 0)");
  }

  CameraCalibration out;
  out.label = "cam0";
  Eigen::Matrix<double, 8, 1> p;
  p << k[0], k[4], k[2], k[5], d[0], d[1], d[2], d[3];
  out.camera = KannalaBrandt4<double>(p);
  if (const auto bad = detail::find_bad_param(out.camera)) {
    static constexpr std::array<int, 8> kIndex = {0, 4, 2, 5, 0, 1, 2, 3};
    const int i = bad->first;
    throw FileError(
        file, (i < 4 ? k_data : d_data.path()) + "[" + std::to_string(kIndex[std::size_t(i)]) + "]",
        bad->second);
  }

  const ImageSize wh = detail::opencv_image_size(root, file, size);
  out.width = wh[0];
  out.height = wh[1];
  return out;
}

}  // namespace fishproj::io
