// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// libFuzzer harness of the calibration readers. The first byte picks the reader (basalt
/// JSON, Kalibr YAML, OpenCV fisheye YAML, or the detecting parse_calibration), the rest is
/// the file's text. Contracts checked (any violation aborts, which libFuzzer reports):
///  - a reader returns or throws io::FileError, nothing else (no other exception, no crash,
///    no sanitizer report);
///  - what it returns is complete and in range: at least one camera, parameters that
///    find_bad_param() and params_valid() accept, image sizes within check_resolution()'s
///    bounds, finite rigid poses;
///  - written back in its format (basalt or Kalibr; the OpenCV cameras as Kalibr) and read
///    again, the cameras are the same: the writers print the shortest decimal that reads back
///    to the same double, so models, parameters and sizes must come back exactly.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fishproj/io/formats.hpp>
#include <string>
#include <vector>

namespace fio = fishproj::io;

namespace {

[[noreturn]] void violation(const std::string& what) {
  std::fprintf(stderr, "contract violation: %s\n", what.c_str());
  std::abort();
}

enum Reader { kBasalt, kKalibr, kOpenCv, kAny, kNumReaders };

/// The cameras of `text` read by `reader`; `format` gets the format read.
std::vector<fio::CameraCalibration> read(int reader, const std::string& text, fio::Format* format) {
  switch (reader) {
    case kBasalt:
      *format = fio::Format::basalt;
      return fio::parse_basalt(text, "fuzz.json");
    case kKalibr:
      *format = fio::Format::kalibr;
      return fio::parse_kalibr(text, "fuzz.yaml");
    case kOpenCv:
      *format = fio::Format::opencv_fisheye;
      return {fio::parse_opencv_fisheye(text, "fuzz.yaml", fio::ImageSize{640, 480})};
    default:
      return fio::parse_calibration(text, "fuzz.calib", fio::ImageSize{640, 480}, format);
  }
}

void check_complete(const std::vector<fio::CameraCalibration>& cameras) {
  if (cameras.empty()) violation("no camera returned");
  for (const fio::CameraCalibration& c : cameras) {
    if (!c.camera.params_valid()) violation(c.label + ": parameters invalid");
    if (const auto bad = fio::detail::find_bad_param(c.camera)) violation(c.label + bad->second);
    if (c.width < 1 || c.height < 1 || c.width > 1 << 16 || c.height > 1 << 16) {
      violation(c.label + ": image size out of range");
    }
    if (c.T_imu_cam) {
      const Eigen::Matrix4d m = c.T_imu_cam->matrix();
      const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
      // Readers re-orthonormalise rotations to double precision: 1e-9 is far above the few
      // ulps that leaves and far below any rotation the readers reject (1e-6).
      if (!m.allFinite() || !(r.transpose() * r).isIdentity(1e-9) || r.determinant() < 0) {
        violation(c.label + ": pose is not a finite rigid transform");
      }
    }
  }
}

/// Models and sizes exactly the same; poses to rounding (the formats store a quaternion or
/// the inverse matrix, so the pose goes through one conversion each way).
void check_same(const std::vector<fio::CameraCalibration>& a,
                const std::vector<fio::CameraCalibration>& b) {
  if (a.size() != b.size()) violation("round trip changed the number of cameras");
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Eigen::VectorXd pa = a[i].camera.params(), pb = b[i].camera.params();
    // The equidistant model is written as KB4 with k = 0: the same camera.
    const bool same_model =
        a[i].model() == b[i].model() || (a[i].model() == "equidistant" && b[i].model() == "kb4" &&
                                         pb.tail(pb.size() - pa.size()).isZero(0));
    if (!same_model || pa != pb.head(pa.size())) {
      violation("round trip changed the parameters of camera " + std::to_string(i));
    }
    if (a[i].width != b[i].width || a[i].height != b[i].height) {
      violation("round trip changed the image size of camera " + std::to_string(i));
    }
    if (a[i].T_imu_cam.has_value() != b[i].T_imu_cam.has_value()) {
      violation("round trip lost or added a pose");
    }
    if (a[i].T_imu_cam) {
      const Eigen::Matrix4d ma = a[i].T_imu_cam->matrix(), mb = b[i].T_imu_cam->matrix();
      // A quaternion or an inversion each way: a few ulps of the largest entry; 1e-12 of it
      // leaves three orders of magnitude for them.
      const double scale = 1 + ma.cwiseAbs().maxCoeff();
      if (!((ma - mb).cwiseAbs().maxCoeff() <= 1e-12 * scale)) {
        violation("round trip changed the pose of camera " + std::to_string(i));
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const int reader = data[0] % kNumReaders;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  std::vector<fio::CameraCalibration> cameras;
  fio::Format format = fio::Format::kalibr;
  try {
    cameras = read(reader, text, &format);
  } catch (const fio::FileError&) {
    return 0;  // the documented outcome for a malformed file
  } catch (const std::exception& e) {
    violation(std::string("exception other than FileError: ") + e.what());
  } catch (...) {
    violation("exception other than FileError (not a std::exception)");
  }
  check_complete(cameras);

  std::string written;
  const bool as_basalt = format == fio::Format::basalt;
  try {
    written = as_basalt ? fio::format_basalt(cameras) : fio::format_kalibr(cameras);
  } catch (const fio::FileError&) {
    return 0;  // models the format has no equivalent for
  }
  try {
    check_same(cameras, as_basalt ? fio::parse_basalt(written) : fio::parse_kalibr(written));
  } catch (const fio::FileError& e) {
    violation(std::string("written calibration does not read back: ") + e.what());
  }
  return 0;
}
