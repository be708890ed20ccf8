// fishproj — wide-angle camera geometry. BSD-3-Clause.
// The calibration formats of the unified, extended unified, field-of-view, radtan and
// omnidirectional models: Kalibr omni (+ none / radtan), eucm, pinhole + radtan / fov; basalt
// ucm, eucm, fov; OpenCV cv::calibrateCamera and cv::omnidir FileStorage YAML. Each is read
// into the expected model and parameters, written back and read again to the same numbers,
// and its malformed variants are errors that name the field.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <fishproj/io/formats.hpp>
#include <fishproj/io/opencv.hpp>
#include <string>
#include <vector>

namespace fishproj::io {
namespace {

const std::string kData = FISHPROJ_TEST_DATA_DIR "/io/";

Eigen::VectorXd vec(std::initializer_list<double> v) {
  Eigen::VectorXd x(Eigen::Index(v.size()));
  std::copy(v.begin(), v.end(), x.data());
  return x;
}

/// Same model, same numbers to the bit, same image size.
void expect_same(const CameraCalibration& a, const CameraCalibration& b) {
  EXPECT_EQ(a.model(), b.model());
  EXPECT_EQ(a.camera.params(), b.camera.params()) << a.camera.params().transpose() << "\n"
                                                  << b.camera.params().transpose();
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
}

TEST(IoExtra, KalibrOmniWithAndWithoutRadtanReadsAndWritesBack) {
  const auto cams = read_calibration(kData + "kalibr_omni_radtan.yaml");
  ASSERT_EQ(cams.size(), 2u);
  EXPECT_EQ(cams[0].model(), "omni");
  // Mei's fu as it is in the file, xi after the four intrinsics.
  EXPECT_EQ(cams[0].camera.params(),
            vec({1512.25, 1510.43, 639.6, 478.1, 1.7249, -0.1763, 0.3014, 0.00046, -0.00021}));
  EXPECT_EQ(cams[1].camera.params(), vec({1498.7, 1497.9, 642.3, 481.0, 1.6913, 0, 0, 0, 0}));
  EXPECT_EQ(cams[0].width, 1280);
  const std::string text = format_kalibr(cams);
  EXPECT_NE(text.find("distortion_model: radtan"), std::string::npos);
  EXPECT_NE(text.find("distortion_model: none"), std::string::npos);
  const auto back = parse_kalibr(text, "back.yaml");
  ASSERT_EQ(back.size(), 2u);
  for (int i = 0; i < 2; ++i) expect_same(cams[i], back[i]);
}

TEST(IoExtra, KalibrPinholeRadtanFovAndEucmReadAndWriteBack) {
  const auto cams = read_calibration(kData + "kalibr_radtan_fov_eucm.yaml");
  ASSERT_EQ(cams.size(), 3u);
  EXPECT_EQ(cams[0].model(), "radtan");
  EXPECT_EQ(cams[0].camera.params(), vec({458.654, 457.296, 367.215, 248.375, -0.28340811,
                                          0.07395907, 0.00019359, 1.76187114e-05, 0}));
  EXPECT_EQ(cams[1].model(), "fov");
  EXPECT_EQ(cams[1].camera.params(), vec({279.3, 279.1, 424.5, 400.2, 0.9245}));
  EXPECT_EQ(cams[2].model(), "eucm");
  EXPECT_EQ(cams[2].camera.params(), vec({191.11, 191.09, 254.93, 256.90, 0.6318, 1.0439}));
  const auto back = parse_kalibr(format_kalibr(cams), "back.yaml");
  ASSERT_EQ(back.size(), 3u);
  for (int i = 0; i < 3; ++i) expect_same(cams[i], back[i]);
  // To basalt and back: fov and eucm exist there, radtan does not.
  const std::vector<CameraCalibration> basalt_cams = {cams[1], cams[2]};
  const auto via_basalt = parse_basalt(format_basalt(basalt_cams, "b.json"), "b.json");
  for (int i = 0; i < 2; ++i) expect_same(basalt_cams[i], via_basalt[i]);
  try {
    format_basalt({cams[0]}, "b.json");
    ADD_FAILURE() << "radtan written to basalt";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("'radtan' has no basalt equivalent"), std::string::npos)
        << e.what();
  }
}

TEST(IoExtra, BasaltUcmEucmFovReadAndWriteBack) {
  const auto cams = read_calibration(kData + "basalt_ucm_eucm_fov.json");
  ASSERT_EQ(cams.size(), 3u);
  EXPECT_EQ(cams[0].model(), "ucm");
  EXPECT_EQ(cams[0].camera.params(), vec({349.7, 349.6, 254.9, 256.9, 0.6459}));
  EXPECT_EQ(cams[1].model(), "eucm");
  EXPECT_EQ(cams[1].camera.params(), vec({191.11, 191.09, 254.93, 256.9, 0.6318, 1.0439}));
  EXPECT_EQ(cams[2].model(), "fov");
  EXPECT_EQ(cams[2].camera.params(), vec({279.3, 279.1, 424.5, 400.2, 0.9245}));
  const std::string text = format_basalt(cams, "back.json");
  EXPECT_NE(text.find("\"alpha\""), std::string::npos);
  EXPECT_NE(text.find("\"w\""), std::string::npos);
  const auto back = parse_basalt(text, "back.json");
  for (int i = 0; i < 3; ++i) expect_same(cams[i], back[i]);
  // A UCM goes to Kalibr as eucm with beta = 1: the same numbers.
  const auto via_kalibr = parse_kalibr(format_kalibr({cams[0]}), "k.yaml");
  EXPECT_EQ(via_kalibr[0].model(), "eucm");
  EXPECT_EQ(via_kalibr[0].camera.params(), vec({349.7, 349.6, 254.9, 256.9, 0.6459, 1}));
}

TEST(IoExtra, OpenCvCalibrateCameraAndOmnidirReadAndWriteBack) {
  const auto pin = read_calibration(kData + "opencv_pinhole.yaml");
  ASSERT_EQ(pin.size(), 1u);
  EXPECT_EQ(pin[0].model(), "radtan");
  EXPECT_EQ(pin[0].camera.params(),
            vec({5.3591573396163199e+02, 5.3591573396163199e+02, 3.4228315473308373e+02,
                 2.3557082909788173e+02, -2.6637260909660682e-01, -3.8588898922304653e-02,
                 1.7831947042852964e-03, -2.8122100441115472e-04, 2.3839153080878486e-01}));
  EXPECT_EQ(pin[0].width, 640);
  expect_same(pin[0], parse_opencv(format_opencv(pin[0]), "back.yaml"));

  const auto eight = read_opencv(kData + "opencv_pinhole8.yaml");
  EXPECT_EQ(eight.camera.params(),
            vec({535.9, 535.9, 342.3, 235.6, -0.266, -0.0386, 0.00178, -0.00028, 0.238}));

  const auto omni = read_calibration(kData + "opencv_omnidir.yaml");
  ASSERT_EQ(omni.size(), 1u);
  EXPECT_EQ(omni[0].model(), "omni");
  EXPECT_EQ(omni[0].camera.params(), vec({1.5122508456e+03, 1.5104300121e+03, 6.396e+02, 4.781e+02,
                                          1.7249, -1.763e-01, 3.014e-01, 4.6e-04, -2.1e-04}));
  expect_same(omni[0], parse_opencv(format_opencv(omni[0]), "back.yaml"));
  // Between the formats: the OpenCV omnidir file as Kalibr omni + radtan and back.
  expect_same(omni[0], parse_kalibr(format_kalibr(omni), "k.yaml")[0]);
  // The fisheye files still read as KB4, and write back.
  const auto kb4 = read_calibration(kData + "opencv_fisheye.yaml");
  EXPECT_EQ(kb4[0].model(), "kb4");
  expect_same(kb4[0], parse_opencv(format_opencv(kb4[0]), "back.yaml"));
}

/// A FileStorage text with camera_matrix K (9 numbers as text) and D.
std::string opencv_text(const std::string& k, const std::string& d, int n,
                        const std::string& extra = "") {
  return "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\ncamera_matrix: !!opencv-matrix\n"
         "   rows: 3\n   cols: 3\n   dt: d\n   data: [ " +
         k +
         " ]\ndistortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: " + std::to_string(n) +
         "\n   dt: d\n   data: [ " + d + " ]\n" + extra;
}

/// The reader of `text` by its content, as read_calibration() picks it.
std::vector<CameraCalibration> parse_any(const std::string& text) {
  switch (detect_format(text, "c.yaml")) {
    case Format::kalibr:
      return parse_kalibr(text, "c.yaml");
    case Format::basalt:
      return parse_basalt(text, "c.yaml");
    case Format::opencv_fisheye:
      return {parse_opencv(text, "c.yaml")};
  }
  return {};
}

void expect_error(const std::string& text, const std::string& field, const std::string& part) {
  try {
    parse_any(text);
    ADD_FAILURE() << "no error for:\n" << text;
  } catch (const FileError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

TEST(IoExtra, MalformedOpenCvFilesAreClearErrors) {
  const std::string k = "500., 0., 320., 0., 500., 240., 0., 0., 1.";
  EXPECT_NO_THROW(parse_any(opencv_text(k, "-0.2, 0.05, 0., 0., 0.01", 5)));
  expect_error(opencv_text(k, "-0.2, 0.05, 0., 0., 0.01, 0.3, 0., 0.", 8),
               "distortion_coefficients.data[5]", "k4 = 0.3 is not supported");
  expect_error(opencv_text(k, "-0.2, 0.05, 0., 0., 0.01, 0., 0., 0., 0., 0., 0., 0., 0., 1e-3", 14),
               "distortion_coefficients.data[13]", "ty = 0.001 is not supported");
  expect_error(opencv_text(k, "-0.2, 0.05, 0., 0., 0.01, 0.", 6), "distortion_coefficients.data",
               "has 6 coefficients, expected 4, 5, 8, 12, 14");
  expect_error(
      opencv_text("500., 0.5, 320., 0., 500., 240., 0., 0., 1.", "-0.2, 0.05, 0., 0., 0.", 5),
      "camera_matrix.data[1]", "skew 0.5 is not supported");
  expect_error(
      opencv_text("500., 0., 320., 0., -500., 240., 0., 0., 1.", "-0.2, 0.05, 0., 0., 0.", 5),
      "camera_matrix.data[4]", "is not positive");
  expect_error(opencv_text(k, "-0.2, .nan, 0., 0., 0.", 5), "distortion_coefficients.data[1]",
               "not finite");
  // Truncated: the data list cut short of its count.
  expect_error(opencv_text(k, "-0.2, 0.05", 5), "distortion_coefficients.data",
               "has 2 coefficients");
  // omnidir: xi negative, D of the wrong count, xi of the wrong shape.
  const std::string xi_bad = "xi: -0.5\n";
  expect_error(opencv_text(k, "-0.2, 0.05, 0., 0.", 4, xi_bad), "xi", "is negative");
  expect_error(opencv_text(k, "-0.2, 0.05, 0., 0., 0.", 5, "xi: 1.2\n"),
               "distortion_coefficients.data", "has 5 coefficients, expected 4");
  expect_error(
      opencv_text(k, "-0.2, 0.05, 0., 0.", 4,
                  "xi: !!opencv-matrix\n   rows: 1\n   cols: 2\n   dt: d\n   data: [ 1., 2. ]\n"),
      "xi", "expected 1 elements");
  // 4 coefficients with fisheye_model: 0 are calibrateCamera's k1 k2 p1 p2.
  const auto four = parse_any(opencv_text(k, "-0.2, 0.05, 0.001, 0.", 4, "fisheye_model: 0\n"));
  EXPECT_EQ(four[0].model(), "radtan");
  EXPECT_EQ(four[0].camera.params()[8], 0.0);
}

std::string kalibr_cam(const std::string& model, const std::string& intrinsics,
                       const std::string& distortion, const std::string& coeffs) {
  return "cam0:\n  camera_model: " + model + "\n  intrinsics: [" + intrinsics +
         "]\n  distortion_model: " + distortion + "\n  distortion_coeffs: [" + coeffs +
         "]\n  resolution: [640, 480]\n";
}

TEST(IoExtra, MalformedKalibrAndBasaltFilesAreClearErrors) {
  expect_error(kalibr_cam("omni", "1.7, 1500, 1490, 640", "radtan", "0.1, 0.01, 0, 0"),
               "cam0.intrinsics", "expected 5");
  expect_error(kalibr_cam("omni", "-0.3, 1500, 1490, 640, 480", "none", ""), "cam0.intrinsics[0]",
               "is negative");
  expect_error(kalibr_cam("omni", "1.7, 1500, 1490, 640, 480", "radtan", "0.1, 0.01, 0"),
               "cam0.distortion_coeffs", "expected 4");
  expect_error(kalibr_cam("omni", "1.7, 1500, 1490, 640, 480", "fov", "0.9"),
               "cam0.distortion_model", "'fov' with camera_model 'omni' is not supported");
  expect_error(kalibr_cam("eucm", "0.6, 0, 300, 300, 320, 240", "none", ""), "cam0.intrinsics[1]",
               "out of range [0.01, 1.0e+06]");
  expect_error(kalibr_cam("eucm", "1.6, 1, 300, 300, 320, 240", "none", ""), "cam0.intrinsics[0]",
               "out of range [0, 1]");
  expect_error(kalibr_cam("pinhole", "300, 300, 320, 240", "fov", "4.0"),
               "cam0.distortion_coeffs[0]", "out of range [1.0e-06, pi)");
  expect_error(kalibr_cam("pinhole", "300, 300, 320, 240", "radtan", "0.1, .inf, 0, 0"),
               "cam0.distortion_coeffs[1]", "not finite");
  expect_error(kalibr_cam("pinhole", "300, 300, 320, 240", "radtan", "0.1, 0.01"),
               "cam0.distortion_coeffs", "expected 4");
  // A radtan camera with k3 cannot go to Kalibr.
  const auto pin = read_calibration(kData + "opencv_pinhole.yaml");
  try {
    format_kalibr(pin);
    ADD_FAILURE() << "k3 written to Kalibr";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("k3 = "), std::string::npos) << e.what();
  }
  const std::string res = R"("resolution": [[640, 480]]}})";
  const auto basalt = [&](const std::string& intr) {
    return R"({"value0": {"intrinsics": [)" + intr + "], " + res;
  };
  expect_error(basalt(R"({"camera_type": "ucm", "intrinsics": {"fx": 300, "fy": 300, "cx": 320,
               "cy": 240}})"),
               "value0.intrinsics[0].intrinsics.alpha", "missing");
  expect_error(basalt(R"({"camera_type": "eucm", "intrinsics": {"fx": 300, "fy": 300, "cx": 320,
               "cy": 240, "alpha": 0.6, "beta": -1}})"),
               "value0.intrinsics[0].intrinsics.beta", "out of range [0.01, 1.0e+06]");
  expect_error(basalt(R"({"camera_type": "fov", "intrinsics": {"fx": 300, "fy": 300, "cx": 320,
               "cy": 240, "w": 0.9, "xi": 0.1}})"),
               "value0.intrinsics[0].intrinsics.xi", "not a parameter of camera type 'fov'");
  expect_error(basalt(R"({"camera_type": "ucm", "intrinsics": {"fx": 300, "fy": 300, "cx": 320,
               "cy": 240, "alpha": "0.6"}})"),
               "value0.intrinsics[0].intrinsics.alpha", "expected a number");
}

}  // namespace
}  // namespace fishproj::io
