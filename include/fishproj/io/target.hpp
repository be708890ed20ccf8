// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Calibration target descriptions in Kalibr's target YAML, read and written, and a ChArUco
/// description in the same style (fishproj's own; Kalibr has none):
///
/// ```yaml
/// target_type: 'aprilgrid'   # Kalibr
/// tagCols: 6                 # tags per row
/// tagRows: 6                 # tags per column
/// tagSize: 0.088             # edge of a tag, its black border included [m]
/// tagSpacing: 0.3            # gap between tags / tagSize
///
/// target_type: 'checkerboard'  # Kalibr
/// targetCols: 6                # inner corners per row
/// targetRows: 7                # inner corners per column
/// rowSpacingMeters: 0.06       # distance between two rows of corners [m]
/// colSpacingMeters: 0.06       # distance between two columns of corners [m]
///
/// target_type: 'charuco'       # fishproj: cv::aruco::CharucoBoard::create's board
/// squaresX: 8                  # squares per row
/// squaresY: 6                  # squares per column
/// squareSize: 0.04             # edge of a square [m]
/// markerSize: 0.03             # edge of a marker, its black border included [m]
/// dictionary: DICT_5X5_100     # one of OpenCV's predefined ArUco dictionaries, by name
/// ```
///
/// The layouts and corner ids are those of fishproj::CalibrationTarget (calib/target.hpp). Keys
/// other than these are ignored, as Kalibr does. A file that is not YAML, has no or an unknown
/// target_type, misses a field of its type, or holds a count or size out of range throws
/// FileError naming the field. Needs yaml-cpp (fishproj::io); not Ceres.
#pragma once

#include <string>

#include "fishproj/calib/target.hpp"
#include "fishproj/io/calibration.hpp"
#include "fishproj/io/yaml_reader.hpp"

namespace fishproj::io {

/// The target described by YAML text; `file` names it in errors. \throws FileError.
inline CalibrationTarget parse_target(const std::string& text,
                                      const std::string& file = "<target>");
/// The target described by a YAML file. \throws FileError.
inline CalibrationTarget read_target(const std::string& path) {
  return parse_target(detail::read_text_file(path), path);
}
/// The YAML that parse_target reads back to the same target. \throws FileError for a target
/// with a CalibrationTarget::problem().
inline std::string format_target(const CalibrationTarget& target,
                                 const std::string& file = "<target>");

// ---------------------------------------------------------------------------------------------

inline CalibrationTarget parse_target(const std::string& text, const std::string& file) {
  const detail::YamlField root = detail::YamlField::parse(text, file);
  if (!root.is_map())
    root.fail("expected a target description (target_type: checkerboard, aprilgrid or charuco)");
  const detail::YamlField type_field = root.at("target_type");
  const std::string type = type_field.text();
  // Counts are integers from `lowest` to 1000, sizes finite numbers > 0.
  auto count = [&](const char* key, int lowest) {
    const detail::YamlField f = root.at(key);
    const long long n = f.integer();
    if (n < lowest || n > 1000)
      f.fail("must be an integer from " + std::to_string(lowest) + " to 1000, got " +
             std::to_string(n));
    return int(n);
  };
  auto size = [&](const char* key) {
    const detail::YamlField f = root.at(key);
    const double x = f.number();
    if (!(x > 0)) f.fail("must be > 0, got " + f.text());
    return x;
  };
  CalibrationTarget target;
  if (type == "checkerboard") {
    target.type = TargetType::kCheckerboard;
    target.rows = count("targetRows", 3);
    target.cols = count("targetCols", 3);
    target.row_spacing = size("rowSpacingMeters");
    target.col_spacing = size("colSpacingMeters");
  } else if (type == "aprilgrid") {
    target.type = TargetType::kAprilGrid;
    target.rows = count("tagRows", 1);
    target.cols = count("tagCols", 1);
    target.tag_size = size("tagSize");
    target.tag_spacing = size("tagSpacing");
  } else if (type == "charuco") {
    target.type = TargetType::kCharuco;
    target.cols = count("squaresX", 3);
    target.rows = count("squaresY", 3);
    target.square_size = size("squareSize");
    target.marker_size = size("markerSize");
    const detail::YamlField d = root.at("dictionary");
    target.dictionary = d.text();
    if (target.dictionary.empty())
      d.fail("is empty (an OpenCV dictionary name: DICT_5X5_100, ...)");
  } else if (type == "circlegrid") {
    type_field.fail(
        "circle grids are not supported (fishproj reads checkerboard, aprilgrid and "
        "charuco targets)");
  } else {
    type_field.fail("unknown target type '" + type +
                    "' (fishproj reads checkerboard, aprilgrid and charuco)");
  }
  if (const std::string problem = target.problem(); !problem.empty())
    throw FileError(file, "", problem);
  return target;
}

inline std::string format_target(const CalibrationTarget& target, const std::string& file) {
  if (const std::string problem = target.problem(); !problem.empty())
    throw FileError(file, "", problem);
  auto number = [](double x) { return detail::format_double(x); };
  std::string out = "target_type: '" + std::string(target.type_name()) + "'\n";
  switch (target.type) {
    case TargetType::kCheckerboard:
      out += "targetCols: " + std::to_string(target.cols) +
             "\ntargetRows: " + std::to_string(target.rows) +
             "\nrowSpacingMeters: " + number(target.row_spacing) +
             "\ncolSpacingMeters: " + number(target.col_spacing) + "\n";
      break;
    case TargetType::kAprilGrid:
      out += "tagCols: " + std::to_string(target.cols) +
             "\ntagRows: " + std::to_string(target.rows) + "\ntagSize: " + number(target.tag_size) +
             "\ntagSpacing: " + number(target.tag_spacing) + "\n";
      break;
    case TargetType::kCharuco:
      out += "squaresX: " + std::to_string(target.cols) +
             "\nsquaresY: " + std::to_string(target.rows) +
             "\nsquareSize: " + number(target.square_size) +
             "\nmarkerSize: " + number(target.marker_size) + "\ndictionary: " + target.dictionary +
             "\n";
      break;
  }
  return out;
}

}  // namespace fishproj::io
