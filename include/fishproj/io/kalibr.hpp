// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Kalibr camchain YAML (`camchain.yaml`, as written by kalibr_calibrate_cameras and
/// kalibr_calibrate_imu_camera), read and written with yaml-cpp.
///
/// One map entry per camera, `cam0`, `cam1`, ... (consecutive from 0):
/// \code{.yaml}
/// cam0:
///   camera_model: ds                       # pinhole | ds | omni | eucm
///   intrinsics: [xi, alpha, fu, fv, pu, pv] # pinhole: [fu, fv, pu, pv]
///   distortion_model: none                 # none | equidistant | radtan | fov
///   distortion_coeffs: []                  # equidistant: [k1, k2, k3, k4]
///   resolution: [width, height]
///   T_cam_imu: [[...], [...], [...], [0, 0, 0, 1]]   # optional
/// \endcode
///
/// | Kalibr                                   | fishproj                                     |
/// |------------------------------------------|----------------------------------------------|
/// | `pinhole` + `none`                       | `pinhole` [fx fy cx cy]                      |
/// | `pinhole` + `equidistant` [k1..k4]       | `kb4` [fx fy cx cy k1 k2 k3 k4]              |
/// | `pinhole` + `radtan` [k1 k2 r1 r2]       | `radtan` [fx fy cx cy k1 k2 p1 p2 k3], k3 = 0 |
/// | `pinhole` + `fov` [w]                    | `fov` [fx fy cx cy w]                        |
/// | `ds` + `none` [xi alpha fu fv pu pv]     | `ds` [fx fy cx cy xi alpha]                  |
/// | `eucm` + `none` [alpha beta fu fv pu pv] | `eucm` [fx fy cx cy alpha beta]              |
/// | `omni` + `none` [xi fu fv pu pv]         | `omni` [fx fy cx cy xi k1 k2 p1 p2], k = 0   |
/// | `omni` + `radtan` [k1 k2 r1 r2]          | `omni` [fx fy cx cy xi k1 k2 p1 p2]          |
/// | (written) `pinhole` + `equidistant` 0    | `equidistant` (read back as `kb4`, k = 0)    |
/// | (written) `eucm` with beta = 1           | `ucm` (read back as `eucm`, the same numbers) |
///
/// Other combinations (`omni` + `equidistant`, `ds` with a distortion, ...) are rejected with a
/// FileError saying so, as is a `radtan` camera with k3 != 0 on writing (Kalibr's radtan has no
/// k3). `T_cam_imu` is read into CameraCalibration::T_imu_cam (inverted) when every camera has
/// one; `T_cn_cnm1`, `rostopic`, `cam_overlaps` and `timeshift_cam_imu` are not read. The
/// writer writes `T_cam_imu` and the `T_cn_cnm1` that follow from it when the poses are known.
///
/// Values Kalibr cannot take (a DS alpha of 1: Kalibr's model divides by 1 - alpha) are not
/// written silently: the writer throws unless KalibrWriteOptions::allow_unsupported is set, and
/// then lists them as warnings.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>  // Isometry3d::inverse()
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
  // Kalibr's intrinsics are [fu fv pu pv] after the model's own leading parameters (ds: xi
  // alpha; omni: xi; eucm: alpha beta).
  const std::size_t lead = model == "ds" || model == "eucm" ? 2 : model == "omni" ? 1 : 0;
  const auto read_intrinsics = [&] {
    const std::vector<double> in = intr.numbers(4 + int(lead));
    k = {in[lead], in[lead + 1], in[lead + 2], in[lead + 3]};
    for (std::size_t i = 0; i < 4; ++i) kalibr_index.push_back(int(lead + i));
    for (std::size_t i = 0; i < lead; ++i) {
      k.push_back(in[i]);
      kalibr_index.push_back(int(i));
    }
  };
  const auto unsupported = [&](const std::string& reads) {
    dist_field.fail("'" + distortion + "' with camera_model '" + model +
                    "' is not supported by fishproj (it reads " + reads + ")");
  };
  const bool known_distortion = distortion == "none" || distortion == "radtan" ||
                                distortion == "equidistant" || distortion == "fov";
  if (!known_distortion &&
      (model == "pinhole" || model == "ds" || model == "omni" || model == "eucm")) {
    dist_field.fail("unknown distortion model '" + distortion +
                    "' (Kalibr has none, radtan, equidistant, fov)");
  }
  const std::string reads =
      "pinhole + none | radtan | equidistant | fov, omni + none | radtan, ds + none, eucm + none";
  const auto no_coeffs = [&] {
    if (cam.has("distortion_coeffs")) cam.at("distortion_coeffs").numbers(0);
  };
  if (model == "pinhole") {
    read_intrinsics();
    if (distortion == "none") {
      no_coeffs();
      fishproj_model = Pinhole<double>::kName;
    } else if (distortion == "equidistant") {
      const std::vector<double> d = cam.at("distortion_coeffs").numbers(4);
      k.insert(k.end(), d.begin(), d.end());
      fishproj_model = KannalaBrandt4<double>::kName;
    } else if (distortion == "radtan") {
      // [k1 k2 r1 r2]: OpenCV's k1 k2 p1 p2, and k3 = 0.
      const std::vector<double> d = cam.at("distortion_coeffs").numbers(4);
      k.insert(k.end(), d.begin(), d.end());
      k.push_back(0.0);
      fishproj_model = PinholeRadTan<double>::kName;
    } else {
      k.push_back(cam.at("distortion_coeffs").numbers(1)[0]);  // fov: [w]
      fishproj_model = FieldOfView<double>::kName;
    }
  } else if (model == "omni") {
    // Mei's model [xi fu fv pu pv] as it is (fu, not the UCM's fu / (1 + xi)): the numbers
    // are written back unchanged.
    read_intrinsics();
    if (distortion == "none") {
      no_coeffs();
      k.insert(k.end(), {0.0, 0.0, 0.0, 0.0});
    } else if (distortion == "radtan") {
      const std::vector<double> d = cam.at("distortion_coeffs").numbers(4);
      k.insert(k.end(), d.begin(), d.end());
    } else {
      unsupported(reads);
    }
    fishproj_model = Omnidirectional<double>::kName;
  } else if (model == "ds" || model == "eucm") {
    read_intrinsics();
    if (distortion != "none") unsupported(reads);
    no_coeffs();
    fishproj_model =
        model == "ds" ? DoubleSphere<double>::kName : ExtendedUnifiedCamera<double>::kName;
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
            : cam.path() + ".distortion_coeffs[" +
                  std::to_string(bad->first - int(kalibr_index.size())) + "]";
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
    } else if (c.model() == ExtendedUnifiedCamera<double>::kName ||
               c.model() == UnifiedCamera<double>::kName) {
      // A UCM is Kalibr's eucm with beta = 1: the same numbers, where omni would need
      // fu = fx / (1 - alpha) and xi = alpha / (1 - alpha), each rounded.
      model = "eucm";
      const double beta = c.model() == UnifiedCamera<double>::kName ? 1.0 : p[5];
      intrinsics = {p[4], beta, p[0], p[1], p[2], p[3]};
    } else if (c.model() == Omnidirectional<double>::kName) {
      model = "omni";
      intrinsics = {p[4], p[0], p[1], p[2], p[3]};
      if (p[5] != 0 || p[6] != 0 || p[7] != 0 || p[8] != 0) {
        distortion = "radtan";
        coeffs = {p[5], p[6], p[7], p[8]};
      }
    } else if (c.model() == FieldOfView<double>::kName) {
      distortion = "fov";
      coeffs = {p[4]};
    } else if (c.model() == PinholeRadTan<double>::kName) {
      if (p[8] != 0) {
        throw FileError(file, label + ".distortion_coeffs",
                        "k3 = " + detail::format_double(p[8]) +
                            " cannot be written: Kalibr's radtan has k1 k2 r1 r2 only (write "
                            "an OpenCV file, or calibrate with k3 fixed at 0)");
      }
      distortion = "radtan";
      coeffs = {p[4], p[5], p[6], p[7]};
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
