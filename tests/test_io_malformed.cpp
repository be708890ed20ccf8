// Malformed calibration files: one fixture per kind of damage (missing field, wrong type, wrong
// count, out-of-range value, truncated file, unknown or unsupported model) for each format, and
// paths that are not files. Each must give a FileError naming the file, the field and the
// problem, from the format's own reader and from the detecting one alike.
#include <gtest/gtest.h>

#include <fishproj/io/formats.hpp>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

namespace fio = fishproj::io;

namespace {

const std::string kData = FISHPROJ_TEST_DATA_DIR "/io/";

struct Malformed {
  const char* file;     // under tests/data/io/malformed/
  const char* field;    // expected in FileError::field()
  const char* problem;  // expected in FileError::problem()
};

std::ostream& operator<<(std::ostream& os, const Malformed& m) { return os << m.file; }

/// Runs `read` and checks the FileError it must throw.
void expect_error(const std::function<void()>& read, const std::string& file,
                  const std::string& field, const std::string& problem) {
  try {
    read();
    ADD_FAILURE() << file << " was read without an error";
  } catch (const fio::FileError& e) {
    EXPECT_EQ(e.file(), file);
    EXPECT_NE(e.field().find(field), std::string::npos) << e.what();
    EXPECT_NE(e.problem().find(problem), std::string::npos) << e.what();
    const std::string what = e.what();
    EXPECT_EQ(what.find(file), 0u) << what;
    EXPECT_NE(what.find(e.field()), std::string::npos) << what;
  }
}

class MalformedFile : public testing::TestWithParam<Malformed> {};

}  // namespace

TEST_P(MalformedFile, ClearErrorNamingFileFieldAndProblem) {
  const Malformed& m = GetParam();
  const std::string path = kData + "malformed/" + m.file;
  expect_error([&] { fio::read_calibration(path); }, path, m.field, m.problem);
  const std::string name = m.file;
  if (name.rfind("kalibr", 0) == 0) {
    expect_error([&] { fio::read_kalibr(path); }, path, m.field, m.problem);
  } else if (name.rfind("basalt", 0) == 0) {
    expect_error([&] { fio::read_basalt(path); }, path, m.field, m.problem);
  } else {
    expect_error([&] { fio::read_opencv_fisheye(path); }, path, m.field, m.problem);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Fixtures, MalformedFile,
    testing::Values(
        Malformed{"kalibr_missing_field.yaml", "cam0.resolution", "missing"},
        Malformed{"kalibr_wrong_type.yaml", "cam0.intrinsics[3]", "expected a number, got 'fx'"},
        Malformed{"kalibr_wrong_count.yaml", "cam0.intrinsics", "expected 6 numbers, got 5"},
        Malformed{"kalibr_out_of_range.yaml", "cam0.intrinsics[1]",
                  "alpha 1.593 is out of range [0, 1]"},
        Malformed{"kalibr_truncated.yaml", "line 5", "truncated"},
        Malformed{"kalibr_unknown_model.yaml", "cam0.camera_model",
                  "unknown camera model 'fisheye624'"},
        Malformed{"kalibr_unsupported_model.yaml", "cam0.distortion_model",
                  "'equidistant' with camera_model 'omni' is not supported"},
        Malformed{"basalt_missing_field.json", "value0.intrinsics[0].intrinsics.alpha", "missing"},
        Malformed{"basalt_wrong_type.json", "value0.resolution[0][0]",
                  "expected an integer, got the string \"512\""},
        Malformed{"basalt_wrong_count.json", "value0.resolution", "expected 1 element, got 2"},
        Malformed{"basalt_out_of_range.json", "value0.intrinsics[0].intrinsics.fx",
                  "fx -158.28 is not positive"},
        Malformed{"basalt_truncated.json", "line 3", "truncated"},
        Malformed{"basalt_unknown_model.json", "value0.intrinsics[0].camera_type",
                  "unknown camera type 'fisheye624'"},
        Malformed{"opencv_missing_field.yaml", "D", "missing"},
        Malformed{"opencv_wrong_count.yaml", "distortion_coefficients.data", "5 coefficients"},
        Malformed{"opencv_out_of_range.yaml", "K.data[1]", "skew 2.5 is not supported"},
        Malformed{"opencv_truncated.yaml", "line 10", "truncated"}));

TEST(NotAFile, DirectoryMissingOrEmpty) {
  const std::string dir = kData + "malformed";
  expect_error([&] { fio::read_calibration(dir); }, dir, "", "is a directory");
  expect_error([&] { fio::read_kalibr(dir); }, dir, "", "is a directory");
  const std::string missing = kData + "no_such_calibration.yaml";
  expect_error([&] { fio::read_basalt(missing); }, missing, "", "no such file");
  expect_error([&] { fio::read_calibration(missing); }, missing, "", "no such file");
  const std::string empty = kData + "malformed/empty.yaml";
  expect_error([&] { fio::read_calibration(empty); }, empty, "", "is empty");
}

// Damage that needs no fixture of its own: variations of a valid camera given as text.
TEST(MalformedText, KalibrStructure) {
  const std::string cam =
      "  camera_model: pinhole\n  distortion_model: none\n  distortion_coeffs: []\n"
      "  intrinsics: [300, 300, 320, 240]\n  resolution: [640, 480]\n";
  const auto kalibr = [](const std::string& text) {
    return [text] { fio::parse_kalibr(text, "c.yaml"); };
  };
  expect_error(kalibr("cam0:\n" + cam + "cam2:\n" + cam), "c.yaml", "cam2", "without a gap");
  expect_error(kalibr("cam0:\n" + cam + "  resolution: [1, 1]\n"), "c.yaml", "cam0.resolution",
               "given 2 times");
  expect_error(kalibr("- 1\n- 2\n"), "c.yaml", "", "expected a map of cameras");
  expect_error(kalibr("cams: 1\n"), "c.yaml", "", "no camera");
  expect_error(kalibr("cam0: [1, 2]\n"), "c.yaml", "cam0", "expected a map");
  expect_error(
      kalibr("cam0:\n" + cam.substr(0, cam.find("  resolution")) + "  resolution: [640, 480.5]\n"),
      "c.yaml", "cam0.resolution[1]", "expected an integer, got '480.5'");
  expect_error(
      kalibr("cam0:\n" + cam.substr(0, cam.find("  resolution")) + "  resolution: [640, 0]\n"),
      "c.yaml", "cam0.resolution", "is not an image size");
  expect_error(kalibr("cam0:\n  camera_model: pinhole\n  distortion_model: none\n"
                      "  intrinsics: [300, .nan, 320, 240]\n  resolution: [640, 480]\n"),
               "c.yaml", "cam0.intrinsics[1]", "is not finite");
  expect_error(kalibr("cam0:\n  camera_model: pinhole\n  distortion_model: none\n"
                      "  intrinsics: [300, '300', 320, 240]\n  resolution: [640, 480]\n"),
               "c.yaml", "cam0.intrinsics[1]", "quoted string");
  expect_error(kalibr("cam0:\n  camera_model: ds\n  distortion_model: radtan\n"
                      "  distortion_coeffs: [0.1, 0.01, 0, 0]\n"
                      "  intrinsics: [-0.2, 0.6, 300, 300, 320, 240]\n  resolution: [640, 480]\n"),
               "c.yaml", "cam0.distortion_model", "'radtan' with camera_model 'ds'");
  expect_error(kalibr("cam0:\n  camera_model: pinhole\n  distortion_model: equidistant\n"
                      "  distortion_coeffs: [0.1, 0.01, 0]\n"
                      "  intrinsics: [300, 300, 320, 240]\n  resolution: [640, 480]\n"),
               "c.yaml", "cam0.distortion_coeffs", "expected 4 numbers, got 3");
  expect_error(kalibr("cam0:\n  camera_model: pinhole\n  distortion_model: equidistant\n"
                      "  distortion_coeffs: [0.1, .inf, 0, 0]\n"
                      "  intrinsics: [300, 300, 320, 240]\n  resolution: [640, 480]\n"),
               "c.yaml", "cam0.distortion_coeffs[1]", "is not finite");
}

TEST(MalformedText, KalibrPoses) {
  const std::string cam =
      "  camera_model: pinhole\n  distortion_model: none\n  distortion_coeffs: []\n"
      "  intrinsics: [300, 300, 320, 240]\n  resolution: [640, 480]\n";
  const std::string identity =
      "  T_cam_imu: [[1, 0, 0, 0.1], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n";
  const std::string scaled =
      "  T_cam_imu: [[2, 0, 0, 0.1], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n";
  const std::string short_row =
      "  T_cam_imu: [[1, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n";
  const auto kalibr = [](const std::string& text) {
    return [text] { fio::parse_kalibr(text, "c.yaml"); };
  };
  EXPECT_NO_THROW(fio::parse_kalibr("cam0:\n" + cam + identity + "cam1:\n" + cam + identity));
  expect_error(kalibr("cam0:\n" + cam + identity + "cam1:\n" + cam), "c.yaml", "cam1.T_cam_imu",
               "missing (other cameras have it)");
  expect_error(kalibr("cam0:\n" + cam + scaled), "c.yaml", "cam0.T_cam_imu",
               "not a rigid transform");
  expect_error(kalibr("cam0:\n" + cam + short_row), "c.yaml", "cam0.T_cam_imu[0]",
               "expected 4 numbers, got 3");
}

TEST(MalformedText, BasaltStructure) {
  const auto basalt = [](const std::string& body) {
    return [body] { fio::parse_basalt("{\"value0\": {" + body + "}}", "b.json"); };
  };
  const std::string ds =
      R"("intrinsics": [{"camera_type": "ds", "intrinsics": {"fx": 300, "fy": 300, "cx": 320,
         "cy": 240, "xi": 0.1, "alpha": 0.6)";
  const std::string res = R"("resolution": [[640, 480]])";
  EXPECT_NO_THROW(basalt(ds + "}}], " + res)());
  expect_error(basalt(ds + R"(, "k1": 0.1}}], )" + res), "b.json",
               "value0.intrinsics[0].intrinsics.k1", "not a parameter of camera type 'ds'");
  expect_error(basalt(ds + "}}]"), "b.json", "value0.resolution", "missing");
  expect_error(basalt(R"("intrinsics": [], )" + res), "b.json", "value0.intrinsics", "no camera");
  expect_error(
      basalt(R"("intrinsics": [{"camera_type": "pinhole-radtan8", "intrinsics": {}}], )" + res),
      "b.json", "value0.intrinsics[0].camera_type", "'pinhole-radtan8' is not supported");
  expect_error(basalt(R"("intrinsics": {"camera_type": "ds"}, )" + res), "b.json",
               "value0.intrinsics", "expected an array, got object");
  expect_error(basalt(ds + "}}], " + res + R"(, "T_imu_cam": [{"px": 0, "py": 0, "pz": 0,
                       "qx": 0, "qy": 0, "qz": 0, "qw": 2}])"),
               "b.json", "value0.T_imu_cam[0]", "has norm 2");
  expect_error(basalt(ds + "}}], " + res + R"(, "T_imu_cam": [])"), "b.json", "value0.T_imu_cam",
               "expected 1 element, got 0");
  expect_error(basalt(ds.substr(0, ds.find("0.6")) + "true}}], " + res), "b.json",
               "value0.intrinsics[0].intrinsics.alpha", "expected a number, got boolean true");
  expect_error([] { fio::parse_basalt("[1, 2]", "b.json"); }, "b.json", "",
               "expected an object with \"value0\"");
}

// Numbers beyond what a reader can hold: a FileError naming where they are, like any other
// damage (JSON numbers beyond double's range once escaped as nlohmann::json::out_of_range, and
// an OpenCV matrix of 2^32 x 2^32 overflowed rows * cols).
TEST(MalformedText, NumbersOutOfRange) {
  const auto basalt = [](const std::string& text) {
    return [text] { fio::parse_basalt(text, "b.json"); };
  };
  expect_error(basalt("1e999"), "b.json", "line 1, column 1", "1e999 is out of double's range");
  expect_error(basalt("{\"value0\":{\"intrinsics\":[{\"camera_type\":\"ds\",\n"
                      "\"intrinsics\":{\"fx\":-1e999}}]}}"),
               "b.json", "line 2, column 20", "-1e999 is out of double's range");
  expect_error([] { fio::parse_calibration("{\"value0\": [1e400]}", "b.json"); }, "b.json",
               "line 1, column 13", "1e400 is out of double's range");

  // Finite but beyond the models' ranges (detail::intrinsics_valid()).
  const std::string ds =
      R"({"value0": {"intrinsics": [{"camera_type": "ds", "intrinsics": {"fx": FX, "fy": 300,
          "cx": CX, "cy": 240, "xi": 0.1, "alpha": 0.6}}], "resolution": [[640, 480]]}})";
  const auto with = [&](const std::string& fx, const std::string& cx) {
    std::string s = ds;
    s.replace(s.find("FX"), 2, fx);
    s.replace(s.find("CX"), 2, cx);
    return basalt(s);
  };
  EXPECT_NO_THROW(with("1e12", "-1e12")());
  expect_error(with("1e300", "320"), "b.json", "value0.intrinsics[0].intrinsics.fx",
               "fx 1.0e+300 is out of range [1.0e-06, 1.0e+12]");
  expect_error(with("5.43e-312", "320"), "b.json", "value0.intrinsics[0].intrinsics.fx",
               "is out of range [1.0e-06, 1.0e+12]");
  expect_error(with("300", "2e12"), "b.json", "value0.intrinsics[0].intrinsics.cx",
               "cx 2.0e+12 is out of range [-1.0e+12, 1.0e+12]");
  const std::string kb4 =
      R"({"value0": {"intrinsics": [{"camera_type": "kb4", "intrinsics": {"fx": 300, "fy": 300,
          "cx": 320, "cy": 240, "k1": 0.1, "k2": 0, "k3": 1e246, "k4": 0}}],
          "resolution": [[640, 480]]}})";
  expect_error(basalt(kb4), "b.json", "value0.intrinsics[0].intrinsics.k3",
               "k3 1.0e+246 is out of range [-100.0, 100.0]");
  // Radial-tangential coefficients within +-1000 (detail::RadTan::max_coefficient()), the
  // field that holds them named: Kalibr's distortion_coeffs of an omni and a pinhole camera.
  const auto kalibr = [](const std::string& model, const std::string& coeffs) {
    const std::string intrinsics =
        model == "omni" ? "[1.7, 1500, 1500, 640, 480]" : "[1500, 1500, 640, 480]";
    const std::string text = "cam0:\n  camera_model: " + model + "\n  intrinsics: " + intrinsics +
                             "\n  distortion_model: radtan\n  distortion_coeffs: " + coeffs +
                             "\n  resolution: [1280, 960]\n";
    return [text] { fio::parse_kalibr(text, "c.yaml"); };
  };
  EXPECT_NO_THROW(kalibr("omni", "[-1000, 1000, 0.001, -0.001]")());
  expect_error(kalibr("omni", "[-0.17, 0.3, 1.7e38, 1e33]"), "c.yaml", "cam0.distortion_coeffs",
               "p1 1.7e+38 is out of range [-1000.0, 1000.0]");
  expect_error(kalibr("pinhole", "[-0.28, 1000.5, 0, 0]"), "c.yaml", "cam0.distortion_coeffs",
               "k2 1000.5 is out of range [-1000.0, 1000.0]");

  std::ifstream in(kData + "opencv_fisheye.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string opencv = text.str();
  ASSERT_NE(opencv.find("rows: 3"), std::string::npos);
  opencv.replace(opencv.find("rows: 3"), 7, "rows: 4294967296");
  opencv.replace(opencv.find("cols: 3"), 7, "cols: 4294967296");
  expect_error([&] { fio::parse_opencv_fisheye(opencv, "o.yaml"); }, "o.yaml", "K",
               "expected 9 elements, got 4294967296 x 4294967296");
}
