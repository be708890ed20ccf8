// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// basalt calibration JSON (cereal's layout, as written by basalt_calibrate), read and written
/// with nlohmann-json.
///
/// \code{.json}
/// {"value0": {
///   "T_imu_cam": [{"px": 0, "py": 0, "pz": 0, "qx": 0, "qy": 0, "qz": 0, "qw": 1}],
///   "intrinsics": [{"camera_type": "ds",
///                   "intrinsics": {"fx": 158.28, "fy": 158.27, "cx": 254.96, "cy": 256.88,
///                                  "xi": -0.172, "alpha": 0.593}}],
///   "resolution": [[512, 512]]}}
/// \endcode
///
/// camera_type `pinhole` (fx fy cx cy), `ds` (+ xi alpha), `kb4` (+ k1 k2 k3 k4), `ucm`
/// (+ alpha), `eucm` (+ alpha beta) and `fov` (+ w) map to the fishproj models of the same
/// names and parameters; `bal` and `pinhole-radtan8` are rejected with a FileError saying so,
/// as is any field a camera type does not have, and the fishproj models basalt lacks (`radtan`,
/// `omni`, `cc`, `ec`) on writing.
/// The fishproj `equidistant` model is written as `kb4` with k = 0 (exact; read back as kb4).
/// `T_imu_cam` (optional on reading; all cameras or none) becomes
/// CameraCalibration::T_imu_cam; the IMU fields (`calib_accel_bias`, noise, `vignette`, ...)
/// are neither read nor written, and are needed beside the camera part for basalt's VIO.
#pragma once

#include <Eigen/Geometry>  // Quaterniond
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "fishproj/io/calibration.hpp"

namespace fishproj::io {

/// Every camera of a basalt calibration given as text; `file` names it in errors.
/// \throws FileError on any malformed, truncated, unsupported or out-of-range content.
inline std::vector<CameraCalibration> parse_basalt(const std::string& text,
                                                   const std::string& file = "<basalt>");
/// Every camera of a basalt calibration file. \throws FileError as parse_basalt, or when the
/// path is not a readable file.
inline std::vector<CameraCalibration> read_basalt(const std::string& path) {
  return parse_basalt(detail::read_text_file(path), path);
}

/// The JSON text for `cameras`. \throws FileError for models basalt has no equivalent for
/// (cc, ec), invalid parameters or image sizes, or poses given for some cameras only.
inline std::string format_basalt(const std::vector<CameraCalibration>& cameras,
                                 const std::string& file = "<basalt>");
inline void write_basalt(const std::string& path, const std::vector<CameraCalibration>& cameras) {
  detail::write_text_file(path, format_basalt(cameras, path));
}

// ---------------------------------------------------------------------------------------------

namespace detail {

/// A JSON value with its file and path, for error messages (the JSON twin of YamlField).
class JsonField {
 public:
  JsonField(std::string file, std::string path, const nlohmann::json& value)
      : file_(std::move(file)), path_(std::move(path)), value_(&value) {}

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  const nlohmann::json& value() const { return *value_; }
  [[noreturn]] void fail(const std::string& problem) const {
    throw FileError(file_, path_, problem);
  }

  bool has(const std::string& key) const { return value_->is_object() && value_->contains(key); }
  JsonField at(const std::string& key) const {
    if (!value_->is_object()) fail("expected an object with \"" + key + "\", got " + kind());
    const std::string path = path_.empty() ? key : path_ + "." + key;
    if (!value_->contains(key)) throw FileError(file_, path, "missing");
    return JsonField(file_, path, value_->at(key));
  }
  std::vector<JsonField> elements(int expected = -1) const {
    if (!value_->is_array()) fail("expected an array, got " + kind());
    if (expected >= 0 && int(value_->size()) != expected) {
      fail("expected " + std::to_string(expected) + (expected == 1 ? " element" : " elements") +
           ", got " + std::to_string(value_->size()));
    }
    std::vector<JsonField> out;
    for (std::size_t i = 0; i < value_->size(); ++i) {
      out.emplace_back(file_, path_ + "[" + std::to_string(i) + "]", (*value_)[i]);
    }
    return out;
  }
  std::string text() const {
    if (!value_->is_string()) fail("expected a string, got " + kind());
    return value_->get<std::string>();
  }
  double number() const {
    if (!value_->is_number()) fail("expected a number, got " + kind());
    return value_->get<double>();
  }
  long long integer() const {
    if (!value_->is_number_integer()) fail("expected an integer, got " + kind());
    return value_->get<long long>();
  }

 private:
  std::string kind() const {
    if (value_->is_string()) return "the string \"" + value_->get<std::string>() + "\"";
    return std::string(value_->type_name()) + (value_->is_primitive() ? " " + value_->dump() : "");
  }

  std::string file_, path_;
  const nlohmann::json* value_;
};

inline nlohmann::json parse_json(const std::string& text, const std::string& file) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // what() is "[json.exception.parse_error.101] parse error at line L, column C: PROBLEM".
    const std::string what = e.what();
    const auto at = what.find("at line ");
    const auto colon = what.find(": ", at == std::string::npos ? 0 : at);
    if (at == std::string::npos || colon == std::string::npos) throw FileError(file, "", what);
    throw FileError(file, what.substr(at + 3, colon - at - 3),
                    what.substr(colon + 2) + " (truncated or not JSON)");
  } catch (const nlohmann::json::out_of_range& e) {
    // The one other error of parse(): a number beyond double's range, what() "[json.exception.
    // out_of_range.406] number overflow parsing 'TOKEN'"; the field is where TOKEN first occurs.
    const std::string what = e.what();
    const auto open = what.find('\'');
    const std::string token =
        open == std::string::npos ? "" : what.substr(open + 1, what.rfind('\'') - open - 1);
    const auto pos = token.empty() ? std::string::npos : text.find(token);
    if (pos == std::string::npos) throw FileError(file, "", what);
    const auto line_start = text.rfind('\n', pos);
    const std::size_t line =
        1 + std::size_t(std::count(text.begin(), text.begin() + long(pos), '\n'));
    const std::size_t column = pos - (line_start == std::string::npos ? 0 : line_start + 1) + 1;
    throw FileError(file, "line " + std::to_string(line) + ", column " + std::to_string(column),
                    "the number " + token + " is out of double's range");
  }
}

/// basalt's camera types with their field names in fishproj's parameter order.
inline std::optional<std::pair<std::string, std::vector<std::string>>> basalt_type(
    const std::string& camera_type) {
  // basalt's type names are fishproj's model names, its field names those of param_names().
  for (const char* model : {Pinhole<double>::kName, DoubleSphere<double>::kName,
                            KannalaBrandt4<double>::kName, UnifiedCamera<double>::kName,
                            ExtendedUnifiedCamera<double>::kName, FieldOfView<double>::kName}) {
    if (camera_type == model) return std::make_pair(std::string(model), param_names(model));
  }
  return std::nullopt;
}

inline CameraCalibration parse_basalt_camera(const JsonField& intr, const JsonField& res,
                                             int index) {
  const JsonField type_field = intr.at("camera_type");
  const std::string type = type_field.text();
  const auto known = basalt_type(type);
  if (!known) {
    const bool exists = type == "bal" || type == "pinhole-radtan8";
    type_field.fail(exists ? "'" + type +
                                 "' is not supported by fishproj (it reads pinhole, ds, kb4, ucm, "
                                 "eucm, fov)"
                           : "unknown camera type '" + type + "'");
  }
  const auto& [model, names] = *known;
  const JsonField values = intr.at("intrinsics");
  if (!values.value().is_object()) values.fail("expected an object of named parameters");
  for (const auto& kv : values.value().items()) {
    if (std::find(names.begin(), names.end(), kv.key()) == names.end()) {
      throw FileError(intr.file(), values.path() + "." + kv.key(),
                      "not a parameter of camera type '" + type + "'");
    }
  }
  Eigen::VectorXd k(Eigen::Index(names.size()));
  for (std::size_t i = 0; i < names.size(); ++i) k[Eigen::Index(i)] = values.at(names[i]).number();

  CameraCalibration out;
  out.label = "cam" + std::to_string(index);
  out.camera = AnyCamera<double>::from_name(model, k);
  if (const auto bad = find_bad_param(out.camera)) {
    throw FileError(intr.file(), values.path() + "." + names[std::size_t(bad->first)], bad->second);
  }
  const std::vector<JsonField> wh = res.elements(2);
  const long long width = wh[0].integer(), height = wh[1].integer();
  check_resolution(res.file(), res.path(), width, height);
  out.width = int(width);
  out.height = int(height);
  return out;
}

inline Eigen::Isometry3d parse_basalt_pose(const JsonField& f) {
  const auto get = [&](const char* name) { return f.at(name).number(); };
  const Eigen::Vector4d q(get("qx"), get("qy"), get("qz"), get("qw"));
  if (std::abs(q.norm() - 1) > 1e-3) {
    f.fail("quaternion (qx qy qz qw) has norm " + std::to_string(q.norm()) + ", expected 1");
  }
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(q[3], q[0], q[1], q[2]).normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(get("px"), get("py"), get("pz"));
  return t;
}

}  // namespace detail

inline std::vector<CameraCalibration> parse_basalt(const std::string& text,
                                                   const std::string& file) {
  const nlohmann::json doc = detail::parse_json(text, file);
  const detail::JsonField root(file, "", doc);
  const detail::JsonField calib = root.at("value0");
  const std::vector<detail::JsonField> intr = calib.at("intrinsics").elements();
  if (intr.empty()) calib.at("intrinsics").fail("no camera");
  const std::vector<detail::JsonField> res = calib.at("resolution").elements(int(intr.size()));
  std::vector<CameraCalibration> cameras;
  for (std::size_t i = 0; i < intr.size(); ++i) {
    cameras.push_back(detail::parse_basalt_camera(intr[i], res[i], int(i)));
  }
  if (calib.has("T_imu_cam")) {
    const std::vector<detail::JsonField> poses = calib.at("T_imu_cam").elements(int(intr.size()));
    for (std::size_t i = 0; i < poses.size(); ++i) {
      cameras[i].T_imu_cam = detail::parse_basalt_pose(poses[i]);
    }
  }
  return cameras;
}

inline std::string format_basalt(const std::vector<CameraCalibration>& cameras,
                                 const std::string& file) {
  using Json = nlohmann::ordered_json;
  detail::check_writable(file, cameras, [](std::size_t i, const std::string& what) {
    const std::string index = "[" + std::to_string(i) + "]";
    return what == "pose" ? "value0.T_imu_cam" + index : "value0." + what + index;
  });
  Json intrinsics = Json::array(), resolution = Json::array(), poses = Json::array();
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    const CameraCalibration& c = cameras[i];
    const std::string path = "value0.intrinsics[" + std::to_string(i) + "]";
    const bool ef = c.model() == Equidistant<double>::kName;
    const std::string type = ef ? "kb4" : std::string(c.model());
    if (!detail::basalt_type(type)) {
      throw FileError(file, path + ".camera_type",
                      "fishproj model '" + std::string(c.model()) + "' has no basalt equivalent");
    }
    const std::vector<std::string> names = param_names(detail::basalt_type(type)->first);
    const Eigen::VectorXd p = c.camera.params();
    Json values = Json::object();
    for (std::size_t j = 0; j < names.size(); ++j) {
      values[names[j]] = j < std::size_t(p.size()) ? p[Eigen::Index(j)] : 0.0;
    }
    intrinsics.push_back(Json{{"camera_type", type}, {"intrinsics", values}});
    resolution.push_back(Json::array({c.width, c.height}));
    if (c.T_imu_cam) {
      Eigen::Quaterniond q(c.T_imu_cam->linear());
      if (q.w() < 0) q.coeffs() = -q.coeffs();
      const Eigen::Vector3d t = c.T_imu_cam->translation();
      poses.push_back(Json{{"px", t.x()},
                           {"py", t.y()},
                           {"pz", t.z()},
                           {"qx", q.x()},
                           {"qy", q.y()},
                           {"qz", q.z()},
                           {"qw", q.w()}});
    }
  }
  Json calib = Json::object();
  if (cameras[0].T_imu_cam) calib["T_imu_cam"] = poses;
  calib["intrinsics"] = intrinsics;
  calib["resolution"] = resolution;
  return Json{{"value0", calib}}.dump(4) + "\n";
}

}  // namespace fishproj::io
