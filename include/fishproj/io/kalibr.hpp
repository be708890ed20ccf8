// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Kalibr camchain YAML (`camchain.yaml`, as written by kalibr_calibrate_cameras and
/// kalibr_calibrate_imu_camera), read and written with yaml-cpp.
///
/// One map entry per camera, `cam0`, `cam1`, ... (consecutive from 0):
/// \code{.yaml}
/// cam0:
///   camera_model: ds                       # pinhole | ds  (omni, eucm: not in fishproj)
///   intrinsics: [xi, alpha, fu, fv, pu, pv] # pinhole: [fu, fv, pu, pv]
///   distortion_model: none                 # none | equidistant (with pinhole)
///   distortion_coeffs: []                  # equidistant: [k1, k2, k3, k4]
///   resolution: [width, height]
///   T_cam_imu: [[...], [...], [...], [0, 0, 0, 1]]   # optional
/// \endcode
///
/// | Kalibr                                | fishproj                                     |
/// |---------------------------------------|----------------------------------------------|
/// | `pinhole` + `none`                    | `pinhole` [fx fy cx cy]                      |
/// | `pinhole` + `equidistant` [k1..k4]    | `kb4` [fx fy cx cy k1 k2 k3 k4]              |
/// | `ds` + `none` [xi alpha fu fv pu pv]  | `ds` [fx fy cx cy xi alpha]                  |
/// | (written) `pinhole` + `equidistant` 0 | `equidistant` (read back as `kb4`, k = 0)    |
///
/// `omni`, `eucm`, and the `radtan` / `fov` distortions are rejected with a FileError saying
/// so. `T_cam_imu` is read into CameraCalibration::T_imu_cam (inverted) when every camera has
/// one; `T_cn_cnm1`, `rostopic`, `cam_overlaps` and `timeshift_cam_imu` are not read. The
/// writer writes `T_cam_imu` and the `T_cn_cnm1` that follow from it when the poses are known.
///
/// Values Kalibr cannot take (a DS alpha of 1: Kalibr's model divides by 1 - alpha) are not
/// written silently: the writer throws unless KalibrWriteOptions::allow_unsupported is set, and
/// then lists them as warnings.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>
#include <utility>
#include <vector>

#include "fishproj/io/calibration.hpp"
#include "fishproj/io/yaml_reader.hpp"

namespace fishproj::io {

/// Every camera of a Kalibr camchain given as text; `file` names it in errors.
/// \throws FileError on any malformed, truncated, unsupported or out-of-range content.
inline std::vector<CameraCalibration> parse_kalibr(const std::string& text,
                                                   const std::string& file = "<kalibr>");
/// Every camera of a Kalibr camchain file. \throws FileError as parse_kalibr, or when the path
/// is not a readable file.
inline std::vector<CameraCalibration> read_kalibr(const std::string& path) {
  return parse_kalibr(detail::read_text_file(path), path);
}

struct KalibrWriteOptions {
  /// Write values Kalibr cannot take (and report them as warnings) instead of throwing.
  bool allow_unsupported = false;
};

/// The camchain text for `cameras`, labelled cam0, cam1, ... in order. Warnings about values
/// Kalibr cannot take go to `warnings` (only with allow_unsupported; otherwise they throw).
/// \throws FileError for models Kalibr has no equivalent for (cc, ec), invalid parameters or
/// image sizes, and unsupported values; `file` names the destination in the message.
inline std::string format_kalibr(const std::vector<CameraCalibration>& cameras,
                                 const KalibrWriteOptions& options = {},
                                 std::vector<std::string>* warnings = nullptr,
                                 const std::string& file = "<kalibr>");
/// Writes format_kalibr() to `path` and returns its warnings.
inline std::vector<std::string> write_kalibr(const std::string& path,
                                             const std::vector<CameraCalibration>& cameras,
                                             const KalibrWriteOptions& options = {}) {
  std::vector<std::string> warnings;
  detail::write_text_file(path, format_kalibr(cameras, options, &warnings, path));
  return warnings;
}

// ---------------------------------------------------------------------------------------------

namespace detail {

inline Eigen::Matrix4d kalibr_matrix4(const YamlField& f) {
  Eigen::Matrix4d m;
  const std::vector<YamlField> rows = f.elements(4);
  for (int r = 0; r < 4; ++r) {
    const std::vector<double> row = rows[std::size_t(r)].numbers(4);
    for (int c = 0; c < 4; ++c) m(r, c) = row[std::size_t(c)];
  }
  return m;
}

inline CameraCalibration parse_kalibr_camera(const YamlField& cam, const std::string& label) {
  const YamlField model_field = cam.at("camera_model");
  const std::string model = model_field.text();
  const YamlField dist_field = cam.at("distortion_model");
  const std::string distortion = dist_field.text();
  const YamlField intr = cam.at("intrinsics");

  std::vector<double> k;
  std::string fishproj_model;
  std::vector<int> kalibr_index;  // Kalibr position of each fishproj parameter
  if (model == "pinhole" || model == "ds") {
    const bool ds = model == "ds";
    const std::vector<double> in = intr.numbers(ds ? 6 : 4);
    const int off = ds ? 2 : 0;
    k = {in[off], in[off + 1], in[off + 2], in[off + 3]};
    kalibr_index = {off, off + 1, off + 2, off + 3};
    if (ds) {
      k.insert(k.end(), {in[0], in[1]});
      kalibr_index.insert(kalibr_index.end(), {0, 1});
    }
    const bool has_coeffs = cam.has("distortion_coeffs");
    if (distortion == "none") {
      if (has_coeffs) cam.at("distortion_coeffs").numbers(0);
      fishproj_model = ds ? DoubleSphere<double>::kName : Pinhole<double>::kName;
    } else if (distortion == "equidistant" && !ds) {
      const std::vector<double> d = cam.at("distortion_coeffs").numbers(4);
      k.insert(k.end(), d.begin(), d.end());
      fishproj_model = KannalaBrandt4<double>::kName;
    } else if (distortion == "radtan" || distortion == "fov" || distortion == "equidistant") {
      dist_field.fail("'" + distortion + "' with camera_model '" + model +
                      "' is not supported by fishproj (it reads pinhole + none | equidistant, "
                      "ds + none)");
    } else {
      dist_field.fail("unknown distortion model '" + distortion +
                      "' (Kalibr has none, radtan, equidistant, fov)");
    }
  } else if (model == "omni" || model == "eucm") {
    model_field.fail("'" + model +
                     "' is not supported: fishproj has no unified / extended unified model "
                     "(convert the lens to ds or kb4 with Kalibr or basalt first)");
  } else {
    model_field.fail("unknown camera model '" + model + "' (Kalibr has pinhole, omni, eucm, ds)");
  }

  CameraCalibration out;
  out.label = label;
  out.camera = AnyCamera<double>::from_name(
      fishproj_model, Eigen::Map<Eigen::VectorXd>(k.data(), Eigen::Index(k.size())));
  if (const auto bad = find_bad_param(out.camera)) {
    const std::string where =
        bad->first < int(kalibr_index.size())
            ? intr.path() + "[" + std::to_string(kalibr_index[std::size_t(bad->first)]) + "]"
            : cam.path() + ".distortion_coeffs[" + std::to_string(bad->first - 4) + "]";
    throw FileError(cam.file(), where, bad->second);
  }
  const YamlField res = cam.at("resolution");
  const std::vector<YamlField> wh = res.elements(2);
  const long long width = wh[0].integer(), height = wh[1].integer();
  check_resolution(cam.file(), res.path(), width, height);
  out.width = int(width);
  out.height = int(height);
  if (cam.has("T_cam_imu")) {
    const YamlField t = cam.at("T_cam_imu");
    out.T_imu_cam = checked_rigid(cam.file(), t.path(), kalibr_matrix4(t)).inverse();
  }
  return out;
}

inline void emit_matrix4(YAML::Emitter& e, const Eigen::Isometry3d& t) {
  e << YAML::BeginSeq;
  for (int r = 0; r < 4; ++r) {
    e << YAML::Flow << YAML::BeginSeq;
    for (int c = 0; c < 4; ++c) e << format_double(t.matrix()(r, c));
    e << YAML::EndSeq;
  }
  e << YAML::EndSeq;
}

inline void emit_numbers(YAML::Emitter& e, const std::vector<double>& v) {
  e << YAML::Flow << YAML::BeginSeq;
  for (double x : v) e << format_double(x);
  e << YAML::EndSeq;
}

}  // namespace detail

inline std::vector<CameraCalibration> parse_kalibr(const std::string& text,
                                                   const std::string& file) {
  const detail::YamlField root = detail::YamlField::parse(text, file);
  if (!root.is_map()) root.fail("expected a map of cameras (cam0, cam1, ...)");
  std::vector<CameraCalibration> cameras;
  for (int i = 0; root.has("cam" + std::to_string(i)); ++i) {
    const std::string label = "cam" + std::to_string(i);
    cameras.push_back(detail::parse_kalibr_camera(root.at(label), label));
  }
  if (cameras.empty()) root.fail("no camera: expected the keys cam0, cam1, ...");
  for (const auto& kv : root.node()) {  // a gap (cam0, cam2) would silently drop cam2
    const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : "";
    if (key.size() > 3 && key.compare(0, 3, "cam") == 0 &&
        key.find_first_not_of("0123456789", 3) == std::string::npos &&
        std::stoll(key.substr(3, 9)) >= int(cameras.size())) {
      throw FileError(file, key, "cameras must be numbered cam0, cam1, ... without a gap");
    }
  }
  int with_pose = 0;
  for (const auto& c : cameras) with_pose += c.T_imu_cam.has_value();
  if (with_pose != 0 && with_pose != int(cameras.size())) {
    for (const auto& c : cameras) {
      if (!c.T_imu_cam)
        throw FileError(file, c.label + ".T_cam_imu", "missing (other cameras have it)");
    }
  }
  return cameras;
}

inline std::string format_kalibr(const std::vector<CameraCalibration>& cameras,
                                 const KalibrWriteOptions& options,
                                 std::vector<std::string>* warnings, const std::string& file) {
  detail::check_writable(file, cameras, [](std::size_t i, const std::string& what) {
    return "cam" + std::to_string(i) + "." + (what == "pose" ? "T_cam_imu" : what);
  });
  YAML::Emitter e;
  e << YAML::BeginMap;
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    const CameraCalibration& c = cameras[i];
    const std::string label = "cam" + std::to_string(i);
    const Eigen::VectorXd p = c.camera.params();
    const std::vector<double> f = {p[0], p[1], p[2], p[3]};
    std::vector<double> intrinsics = f, coeffs;
    std::string model = "pinhole", distortion = "none";
    if (c.model() == DoubleSphere<double>::kName) {
      model = "ds";
      intrinsics = {p[4], p[5], p[0], p[1], p[2], p[3]};
      if (p[5] == 1) {
        const std::string problem =
            "alpha = 1 cannot be used by Kalibr (its double-sphere model needs alpha < 1)";
        if (!options.allow_unsupported) throw FileError(file, label + ".intrinsics[1]", problem);
        if (warnings) warnings->push_back(file + ": " + label + ".intrinsics[1]: " + problem);
      }
    } else if (c.model() == KannalaBrandt4<double>::kName) {
      distortion = "equidistant";
      coeffs = {p[4], p[5], p[6], p[7]};
    } else if (c.model() == Equidistant<double>::kName) {
      distortion = "equidistant";
      coeffs = {0.0, 0.0, 0.0, 0.0};
    } else if (c.model() != Pinhole<double>::kName) {
      throw FileError(file, label + ".camera_model",
                      "fishproj model '" + std::string(c.model()) + "' has no Kalibr equivalent");
    }
    e << YAML::Key << label << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "camera_model" << YAML::Value << model;
    e << YAML::Key << "intrinsics" << YAML::Value;
    detail::emit_numbers(e, intrinsics);
    e << YAML::Key << "distortion_model" << YAML::Value << distortion;
    e << YAML::Key << "distortion_coeffs" << YAML::Value;
    detail::emit_numbers(e, coeffs);
    e << YAML::Key << "resolution" << YAML::Value << YAML::Flow << YAML::BeginSeq << c.width
      << c.height << YAML::EndSeq;
    if (c.T_imu_cam) {
      e << YAML::Key << "T_cam_imu" << YAML::Value;
      detail::emit_matrix4(e, c.T_imu_cam->inverse());
      if (i > 0 && cameras[i - 1].T_imu_cam) {
        e << YAML::Key << "T_cn_cnm1" << YAML::Value;
        detail::emit_matrix4(e, c.T_imu_cam->inverse() * *cameras[i - 1].T_imu_cam);
      }
    }
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
  if (!e.good()) throw FileError(file, "", "YAML emitter: " + e.GetLastError());
  return std::string(e.c_str()) + "\n";
}

}  // namespace fishproj::io
