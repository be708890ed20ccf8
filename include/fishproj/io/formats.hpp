// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Reading a calibration file of any supported format, recognised by its content, and writing
/// one in the format its extension names. Includes every reader of fishproj/io.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "fishproj/io/basalt.hpp"
#include "fishproj/io/calibration.hpp"
#include "fishproj/io/kalibr.hpp"
#include "fishproj/io/opencv.hpp"
#include "fishproj/io/opencv_fisheye.hpp"

namespace fishproj::io {

enum class Format { kalibr, basalt, opencv_fisheye };

inline std::string_view format_name(Format f) {
  switch (f) {
    case Format::kalibr:
      return "Kalibr camchain YAML";
    case Format::basalt:
      return "basalt calibration JSON";
    case Format::opencv_fisheye:
      return "OpenCV FileStorage YAML";
  }
  return "?";
}

/// The format of a calibration given as text: JSON (a .json name or text starting with '{')
/// is basalt's; YAML with `cam0` is Kalibr's; YAML with `K` or `camera_matrix` is OpenCV's.
/// \throws FileError when it is none of these, or not parseable at all.
inline Format detect_format(const std::string& text, const std::string& file) {
  const auto first = text.find_first_not_of(" \t\r\n");
  const bool json = std::filesystem::path(file).extension() == ".json" ||
                    (first != std::string::npos && text[first] == '{');
  if (json) {
    const nlohmann::json doc = detail::parse_json(text, file);
    if (doc.is_object() && doc.contains("value0")) return Format::basalt;
    throw FileError(file, "",
                    doc.is_object() && doc.contains("K")
                        ? "OpenCV FileStorage JSON is not read: save the calibration as .yaml"
                        : "JSON without 'value0': not a basalt calibration");
  }
  const detail::YamlField root = detail::YamlField::parse(text, file);
  if (root.has("cam0")) return Format::kalibr;
  if (looks_like_opencv(root.node())) return Format::opencv_fisheye;
  throw FileError(file, "",
                  "not a calibration fishproj reads: expected a Kalibr camchain (cam0: ...), a "
                  "basalt JSON (value0: ...) or an OpenCV fisheye YAML (K, D)");
}

/// Every camera of a calibration given as text, whatever its format (recognised as
/// detect_format() does, `file` naming it there and in errors); `size` is the image size for
/// OpenCV files that have none. The format found goes to `format` when given.
/// \throws FileError as the format's reader.
inline std::vector<CameraCalibration> parse_calibration(
    const std::string& text, const std::string& file = "<calibration>",
    std::optional<ImageSize> size = std::nullopt, Format* format = nullptr) {
  const Format f = detect_format(text, file);
  if (format) *format = f;
  switch (f) {
    case Format::kalibr:
      return parse_kalibr(text, file);
    case Format::basalt:
      return parse_basalt(text, file);
    case Format::opencv_fisheye:
      return {parse_opencv(text, file, size)};  // fisheye, calibrateCamera or omnidir
  }
  return {};
}

/// Every camera of the calibration file at `path`, whatever its format; `size` is the image
/// size for OpenCV files that have none. The format found goes to `format` when given.
/// \throws FileError as the format's reader.
inline std::vector<CameraCalibration> read_calibration(const std::string& path,
                                                       std::optional<ImageSize> size = std::nullopt,
                                                       Format* format = nullptr) {
  return parse_calibration(detail::read_text_file(path), path, size, format);
}

/// The format a file is written in, from its extension: .json is basalt, .yaml / .yml Kalibr.
/// \throws FileError for any other extension.
inline Format output_format(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".json") return Format::basalt;
  if (ext == ".yaml" || ext == ".yml") return Format::kalibr;
  throw FileError(path, "",
                  "unknown extension '" + ext + "' (write .json for basalt, .yaml for Kalibr)");
}

/// Writes `cameras` to `path` in output_format(path); returns the Kalibr writer's warnings.
inline std::vector<std::string> write_calibration(const std::string& path,
                                                  const std::vector<CameraCalibration>& cameras,
                                                  const KalibrWriteOptions& options = {}) {
  if (output_format(path) == Format::basalt) {
    write_basalt(path, cameras);
    return {};
  }
  return write_kalibr(path, cameras, options);
}

}  // namespace fishproj::io
