// Calibration files: round trips through Kalibr and basalt, the order swap between them, OpenCV
// fisheye files as cv::FileStorage writes them, format detection, and what the writers refuse.
#include <gtest/gtest.h>

#include <cctype>
#include <fishproj/io/formats.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <vector>

namespace fio = fishproj::io;
using fishproj::AnyCamera;

namespace {

const std::string kData = FISHPROJ_TEST_DATA_DIR "/io/";
const std::string kOut = FISHPROJ_TEST_OUTPUT_DIR "/";

/// Same model, bitwise-equal parameters and size; poses equal to `pose_tol` (rotation matrices
/// and translations; a pose that went through a quaternion and an inverse moves by a few ulp).
void expect_same(const std::vector<fio::CameraCalibration>& a,
                 const std::vector<fio::CameraCalibration>& b, double pose_tol = 0) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE(a[i].label);
    EXPECT_EQ(a[i].label, b[i].label);
    EXPECT_EQ(a[i].model(), b[i].model());
    EXPECT_EQ(a[i].camera.params(), b[i].camera.params());
    EXPECT_EQ(a[i].width, b[i].width);
    EXPECT_EQ(a[i].height, b[i].height);
    ASSERT_EQ(a[i].T_imu_cam.has_value(), b[i].T_imu_cam.has_value());
    if (a[i].T_imu_cam) {
      EXPECT_LE((a[i].T_imu_cam->matrix() - b[i].T_imu_cam->matrix()).cwiseAbs().maxCoeff(),
                pose_tol);
    }
  }
}

/// YAML 1.1's float syntax as PyYAML (Kalibr) resolves it:
/// [-+]?[0-9][0-9_]*\.[0-9_]*([eE][-+][0-9]+)? (no std::regex: GCC 12 warns inside it).
bool is_yaml11_float(const std::string& s) {
  std::size_t i = 0;
  const auto digits = [&](bool underscores) {
    const std::size_t start = i;
    while (i < s.size() &&
           (std::isdigit(static_cast<unsigned char>(s[i])) || (underscores && s[i] == '_')))
      ++i;
    return i - start;
  };
  if (i < s.size() && (s[i] == '-' || s[i] == '+')) ++i;
  if (i >= s.size() || !std::isdigit(static_cast<unsigned char>(s[i]))) return false;
  digits(true);
  if (i >= s.size() || s[i] != '.') return false;
  ++i;
  digits(true);
  if (i == s.size()) return true;
  if (s[i] != 'e' && s[i] != 'E') return false;
  ++i;
  if (i >= s.size() || (s[i] != '-' && s[i] != '+')) return false;
  ++i;
  return digits(false) > 0 && i == s.size();
}

fio::CameraCalibration make(std::string_view model, std::vector<double> params, int w, int h) {
  fio::CameraCalibration c;
  c.camera = AnyCamera<double>::from_name(
      model, Eigen::Map<Eigen::VectorXd>(params.data(), Eigen::Index(params.size())));
  c.width = w;
  c.height = h;
  return c;
}

}  // namespace

TEST(IoKalibr, ReadsDoubleSphereStereoInFishprojOrder) {
  const auto cams = fio::read_kalibr(kData + "kalibr_ds_stereo.yaml");
  ASSERT_EQ(cams.size(), 2u);
  EXPECT_EQ(cams[0].label, "cam0");
  EXPECT_EQ(cams[1].label, "cam1");
  EXPECT_EQ(cams[0].model(), "ds");
  Eigen::Matrix<double, 6, 1> expected;
  expected << 158.28, 158.27, 254.96, 256.88, -0.172, 0.593;
  EXPECT_EQ(cams[0].camera.params(), Eigen::VectorXd(expected));
  EXPECT_EQ(cams[0].width, 512);
  EXPECT_EQ(cams[0].height, 512);
  ASSERT_TRUE(cams[0].T_imu_cam.has_value());
  // T_imu_cam is the inverse of the file's T_cam_imu: its translation is -R^T t.
  Eigen::Matrix3d r;
  r << -0.30335638053896297, -0.5470471996904167, -0.7802014276436395,  //
      -0.20488917369744641, 0.8370804524326296, -0.5072639772906821,    //
      0.930588702321212, 0.005973061698773319, -0.36601774498795153;
  const Eigen::Vector3d t(0.047, -0.047, -0.068);
  EXPECT_LT((cams[0].T_imu_cam->translation() + r.transpose() * t).norm(), 1e-15);
}

TEST(IoKalibr, RoundTripsEveryModelBitForBit) {
  for (const char* name : {"kalibr_ds_stereo.yaml", "kalibr_kb4.yaml", "kalibr_pinhole.yaml"}) {
    SCOPED_TRACE(name);
    const auto cams = fio::read_kalibr(kData + name);
    const std::string text = fio::format_kalibr(cams);
    const auto back = fio::parse_kalibr(text);
    // Poses are written as T_cam_imu and inverted again on reading, each inversion rounding
    // the translation by an ulp or two.
    expect_same(cams, back, 1e-15);
    if (!cams[0].T_imu_cam) {
      EXPECT_EQ(fio::format_kalibr(back), text);  // exact without poses
    }
  }
}

TEST(IoKalibr, WritesStereoPosesAndTheirChain) {
  const auto cams = fio::read_kalibr(kData + "kalibr_ds_stereo.yaml");
  const YAML::Node doc = YAML::Load(fio::format_kalibr(cams));
  ASSERT_TRUE(doc["cam1"]["T_cn_cnm1"]);
  Eigen::Matrix4d chain;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) chain(r, c) = doc["cam1"]["T_cn_cnm1"][r][c].as<double>();
  const Eigen::Matrix4d expected = (cams[1].T_imu_cam->inverse() * *cams[0].T_imu_cam).matrix();
  EXPECT_LT((chain - expected).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_FALSE(doc["cam0"]["T_cn_cnm1"]);
}

TEST(IoKalibr, AlphaOfOneThrowsUnlessAllowedThenWarns) {
  const std::vector<fio::CameraCalibration> cams = {
      make("ds", {300, 300, 320, 240, 0.1, 1.0}, 640, 480)};
  try {
    fio::format_kalibr(cams);
    FAIL() << "alpha = 1 was written to Kalibr without a warning";
  } catch (const fio::FileError& e) {
    EXPECT_EQ(e.field(), "cam0.intrinsics[1]");
    EXPECT_NE(e.problem().find("alpha = 1"), std::string::npos) << e.what();
  }
  const std::string path = kOut + "alpha_one.yaml";
  const auto warnings = fio::write_kalibr(path, cams, {/*allow_unsupported=*/true});
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("alpha = 1"), std::string::npos);
  EXPECT_NE(warnings[0].find(path), std::string::npos);
  EXPECT_EQ(fio::read_kalibr(path)[0].camera.params(), cams[0].camera.params());
  // basalt takes alpha = 1 as it is.
  EXPECT_EQ(fio::parse_basalt(fio::format_basalt(cams))[0].camera.params(),
            cams[0].camera.params());
}

TEST(IoBasalt, RoundTripsEveryModelBitForBit) {
  for (const char* name : {"basalt_ds_stereo.json", "basalt_kb4.json"}) {
    SCOPED_TRACE(name);
    const auto cams = fio::read_basalt(kData + name);
    const std::string text = fio::format_basalt(cams);
    const auto back = fio::parse_basalt(text);
    // Poses go through a quaternion: rotation matrices agree to a few ulp.
    expect_same(cams, back, 1e-15);
  }
  const std::vector<fio::CameraCalibration> pinhole = {
      make("pinhole", {458.654, 457.296, 367.215, 248.375}, 752, 480)};
  expect_same(pinhole, fio::parse_basalt(fio::format_basalt(pinhole)));
}

TEST(IoBasalt, WritesNamedFieldsInBasaltOrder) {
  const auto cams = fio::read_kalibr(kData + "kalibr_ds_stereo.yaml");
  const std::string text = fio::format_basalt(cams);
  const auto doc = nlohmann::json::parse(text);
  const auto& intr = doc["value0"]["intrinsics"][0];
  EXPECT_EQ(intr["camera_type"], "ds");
  EXPECT_EQ(intr["intrinsics"]["xi"].get<double>(), -0.172);
  EXPECT_EQ(intr["intrinsics"]["alpha"].get<double>(), 0.593);
  EXPECT_EQ(intr["intrinsics"]["fx"].get<double>(), 158.28);
  EXPECT_EQ(doc["value0"]["resolution"][1], nlohmann::json::array({512, 512}));
  EXPECT_LT(text.find("\"fx\""), text.find("\"xi\""));  // fx fy cx cy xi alpha, as basalt
}

TEST(IoOrderSwap, KalibrAndBasaltFilesOfOneCalibrationReadTheSame) {
  // The two fixtures hold the same calibration, Kalibr's [xi alpha fu fv pu pv] and T_cam_imu
  // against basalt's named fields and T_imu_cam quaternions (rounded to 17 digits).
  const auto kalibr = fio::read_kalibr(kData + "kalibr_ds_stereo.yaml");
  const auto basalt = fio::read_basalt(kData + "basalt_ds_stereo.json");
  expect_same(kalibr, basalt, 1e-15);
  // And each converts into the other.
  expect_same(fio::parse_kalibr(fio::format_kalibr(basalt)), kalibr, 1e-15);
  expect_same(fio::parse_basalt(fio::format_basalt(kalibr)), basalt, 1e-15);
  const std::string text = fio::format_kalibr(basalt);
  EXPECT_NE(text.find("intrinsics: [-0.172, 0.593, 158.28, 158.27, 254.96, 256.88]"),
            std::string::npos)
      << text;
}

TEST(IoOrderSwap, KannalaBrandtIsKalibrPinholeEquidistant) {
  const auto kalibr = fio::read_kalibr(kData + "kalibr_kb4.yaml");
  const auto basalt = fio::read_basalt(kData + "basalt_kb4.json");
  expect_same(kalibr, basalt);
  EXPECT_EQ(kalibr[0].model(), "kb4");
  const YAML::Node doc = YAML::Load(fio::format_kalibr(basalt));
  EXPECT_EQ(doc["cam0"]["camera_model"].as<std::string>(), "pinhole");
  EXPECT_EQ(doc["cam0"]["distortion_model"].as<std::string>(), "equidistant");
  EXPECT_EQ(doc["cam0"]["distortion_coeffs"][3].as<double>(), 0.00020293673591811182);
}

TEST(IoWriters, EquidistantIsWrittenAsKannalaBrandtWithZeroCoefficients) {
  const std::vector<fio::CameraCalibration> ef = {
      make("equidistant", {300.5, 300.25, 319.5, 239.5}, 640, 480)};
  for (const auto& back :
       {fio::parse_kalibr(fio::format_kalibr(ef)), fio::parse_basalt(fio::format_basalt(ef))}) {
    ASSERT_EQ(back.size(), 1u);
    EXPECT_EQ(back[0].model(), "kb4");
    Eigen::Matrix<double, 8, 1> expected;
    expected << 300.5, 300.25, 319.5, 239.5, 0, 0, 0, 0;
    EXPECT_EQ(back[0].camera.params(), Eigen::VectorXd(expected));
  }
}

TEST(IoWriters, RefuseWhatTheFormatCannotHold) {
  const std::vector<fio::CameraCalibration> cc = {make("cc", {300, 300, 320, 240}, 640, 480)};
  EXPECT_THROW(fio::format_kalibr(cc), fio::FileError);
  EXPECT_THROW(fio::format_basalt(cc), fio::FileError);
  EXPECT_THROW(fio::format_kalibr({}), fio::FileError);
  auto bad = std::vector<fio::CameraCalibration>{make("pinhole", {-1, 300, 320, 240}, 640, 480)};
  EXPECT_THROW(fio::format_basalt(bad), fio::FileError);
  bad[0] = make("pinhole", {300, 300, 320, 240}, 0, 480);
  EXPECT_THROW(fio::format_kalibr(bad), fio::FileError);
  // Poses for some cameras only would be read back as a broken file.
  auto mixed = fio::read_kalibr(kData + "kalibr_ds_stereo.yaml");
  mixed[1].T_imu_cam.reset();
  EXPECT_THROW(fio::format_kalibr(mixed), fio::FileError);
  EXPECT_THROW(fio::format_basalt(mixed), fio::FileError);
  EXPECT_THROW(fio::write_calibration(kOut + "calib.txt", mixed), fio::FileError);
}

TEST(IoOpenCv, ReadsWhatFileStorageWrites) {
  const auto cam = fio::read_opencv_fisheye(kData + "opencv_fisheye.yaml");
  // The fixture is cv::FileStorage's own output for the TUM-VI kb4 calibration.
  expect_same({cam}, fio::read_kalibr(kData + "kalibr_kb4.yaml"));

  // Random K, D written by cv::FileStorage now, read back exactly, and projecting as
  // cv::fisheye::projectPoints does (in front of the camera, where OpenCV's model is defined).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> f(200, 900), k(-0.05, 0.05);
  for (int trial = 0; trial < 5; ++trial) {
    const cv::Matx33d K(f(rng), 0, f(rng), 0, f(rng), f(rng), 0, 0, 1);
    const cv::Vec4d D(k(rng), k(rng), k(rng) * 0.1, k(rng) * 0.01);
    const std::string path = kOut + "opencv_" + std::to_string(trial) + ".yaml";
    {
      cv::FileStorage fs(path, cv::FileStorage::WRITE);
      fs << "K" << cv::Mat(K) << "D" << cv::Mat(D);
    }
    const auto c = fio::read_opencv_fisheye(path, fio::ImageSize{1024, 768});
    Eigen::Matrix<double, 8, 1> expected;
    expected << K(0, 0), K(1, 1), K(0, 2), K(1, 2), D[0], D[1], D[2], D[3];
    EXPECT_EQ(c.camera.params(), Eigen::VectorXd(expected));
    EXPECT_EQ(c.width, 1024);
    std::vector<cv::Point3d> points;
    std::uniform_real_distribution<double> xy(-1.5, 1.5);
    for (int i = 0; i < 50; ++i) points.emplace_back(xy(rng), xy(rng), 1.0);
    std::vector<cv::Point2d> uv_cv;
    cv::fisheye::projectPoints(points, uv_cv, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D);
    for (std::size_t i = 0; i < points.size(); ++i) {
      Eigen::Vector2d uv;
      ASSERT_TRUE(c.camera.project(Eigen::Vector3d(points[i].x, points[i].y, points[i].z), uv));
      // Same formula evaluated in a different order: agreement to ~1e-12 px at 1000 px.
      EXPECT_NEAR(uv.x(), uv_cv[i].x, 1e-9);
      EXPECT_NEAR(uv.y(), uv_cv[i].y, 1e-9);
    }
  }
}

TEST(IoOpenCv, ImageSizeFromTheFileOrTheCaller) {
  const std::string text =
      "%YAML:1.0\n---\nK: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
      "   data: [ 300., 0., 320., 0., 300., 240., 0., 0., 1. ]\n"
      "D: !!opencv-matrix\n   rows: 1\n   cols: 4\n   dt: d\n   data: [ 0., 0., 0., 0. ]\n";
  try {
    fio::parse_opencv_fisheye(text, "k.yaml");
    FAIL() << "read a camera without an image size";
  } catch (const fio::FileError& e) {
    EXPECT_EQ(e.field(), "image_width");
    EXPECT_EQ(e.problem(), "missing");
  }
  EXPECT_EQ(fio::parse_opencv_fisheye(text, "k.yaml", fio::ImageSize{640, 480}).height, 480);
  const std::string sized = text + "image_width: 640\nimage_height: 480\n";
  EXPECT_EQ(fio::parse_opencv_fisheye(sized, "k.yaml").width, 640);
  EXPECT_THROW(fio::parse_opencv_fisheye(sized, "k.yaml", fio::ImageSize{1280, 960}),
               fio::FileError);
}

TEST(IoFormats, DetectsEachFormatByContent) {
  fio::Format format{};
  struct Case {
    const char* file;
    fio::Format format;
    std::size_t cameras;
  };
  for (const Case& c : {Case{"kalibr_ds_stereo.yaml", fio::Format::kalibr, 2},
                        Case{"kalibr_kb4.yaml", fio::Format::kalibr, 1},
                        Case{"basalt_ds_stereo.json", fio::Format::basalt, 2},
                        Case{"opencv_fisheye.yaml", fio::Format::opencv_fisheye, 1}}) {
    SCOPED_TRACE(c.file);
    EXPECT_EQ(fio::read_calibration(kData + c.file, std::nullopt, &format).size(), c.cameras);
    EXPECT_EQ(format, c.format);
  }
  // Content decides, not the name: a basalt JSON saved as .yaml is still basalt's.
  const std::string text = fio::format_basalt(fio::read_basalt(kData + "basalt_kb4.json"));
  EXPECT_EQ(fio::detect_format(text, "calib.yaml"), fio::Format::basalt);
  EXPECT_THROW(fio::detect_format("a: 1\n", "x.yaml"), fio::FileError);
  EXPECT_THROW(fio::detect_format("{\"a\": 1}", "x.json"), fio::FileError);
}

TEST(IoFormats, WritesByExtension) {
  const auto cams = fio::read_kalibr(kData + "kalibr_ds_stereo.yaml");
  fio::Format format{};
  for (const char* name : {"out.json", "out.yaml", "out.yml"}) {
    SCOPED_TRACE(name);
    EXPECT_TRUE(fio::write_calibration(kOut + name, cams).empty());
    expect_same(fio::read_calibration(kOut + name, std::nullopt, &format), cams, 1e-15);
    EXPECT_EQ(format, fio::output_format(kOut + name));
  }
}

TEST(IoFormats, NumbersAreShortestRoundTripAndYaml11Floats) {
  // PyYAML (Kalibr) takes a float only with a '.' and a signed exponent.
  EXPECT_TRUE(is_yaml11_float("-1.5e-07"));
  EXPECT_FALSE(is_yaml11_float("1e-07"));
  EXPECT_FALSE(is_yaml11_float("1.0e7"));
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int> exponent(-30, 30);
  std::uniform_real_distribution<double> mantissa(-10, 10);
  std::vector<double> values = {0.0, 1.0, -2.0, 1e20, 1e-7, 593.55, 0.1, 123456789.0};
  for (int i = 0; i < 2000; ++i) values.push_back(std::ldexp(mantissa(rng), exponent(rng)));
  for (double x : values) {
    const std::string s = fio::detail::format_double(x);
    EXPECT_TRUE(is_yaml11_float(s)) << s;
    EXPECT_EQ(std::stod(s), x) << s;
  }
  EXPECT_EQ(fio::detail::format_double(593.55), "593.55");
  EXPECT_EQ(fio::detail::format_double(1e-7), "1.0e-07");
}
