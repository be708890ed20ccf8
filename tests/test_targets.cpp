// Calibration targets without rendering: the AprilGrid's and ChArUco board's corner layouts
// against Kalibr's and OpenCV's, the print the renderer draws against both, the target YAML
// reader, observation checks, the grid check on exact and perturbed corners, and calibrate()
// from observations of partial views.
#include <gtest/gtest.h>

#include <cmath>
#include <fishproj/calib/calibrate.hpp>
#include <fishproj/calib/target.hpp>
#include <fishproj/io/target.hpp>
#include <random>
#include <string>
#include <vector>

#include "lenses.hpp"
#include "targets.hpp"

namespace {

using namespace fishproj;
namespace fe = fishproj::examples;

TEST(Target, AprilGridFollowsKalibrsCornerOrder) {
  // Kalibr's GridCalibrationTargetAprilgrid documents a 2 x 2 grid: tag 0's corners are 0, 1, 5,
  // 4 (bottom left, bottom right, top right, top left), tag 1's 2, 3, 7, 6, tag 2's 8, 9, 13, 12.
  const CalibrationTarget t = CalibrationTarget::aprilgrid(2, 2, 0.1, 0.25);
  ASSERT_TRUE(t.problem().empty()) << t.problem();
  EXPECT_EQ(t.num_points(), 16);
  EXPECT_EQ(t.tag_corner_ids(0), (std::array<int, 4>{0, 1, 5, 4}));
  EXPECT_EQ(t.tag_corner_ids(1), (std::array<int, 4>{2, 3, 7, 6}));
  EXPECT_EQ(t.tag_corner_ids(2), (std::array<int, 4>{8, 9, 13, 12}));
  // Positions: tags of 0.1 m, 0.025 m apart, y up.
  const std::array<std::array<double, 2>, 4> tag3 = {
      {{0.125, 0.125}, {0.225, 0.125}, {0.225, 0.225}, {0.125, 0.225}}};
  const auto ids = t.tag_corner_ids(3);
  for (std::size_t j = 0; j < 4; ++j) {
    EXPECT_NEAR(t.point(ids[j]).x(), tag3[j][0], 1e-15);
    EXPECT_NEAR(t.point(ids[j]).y(), tag3[j][1], 1e-15);
    EXPECT_EQ(t.point(ids[j]).z(), 0);
  }
  EXPECT_NEAR(t.pitch(), 0.0625, 1e-15);
  EXPECT_NEAR(t.clean_radius(), 0.025, 1e-15);
}

TEST(Target, CheckerboardSpacings) {
  CalibrationTarget t = CalibrationTarget::checkerboard(3, 4, 0.05);
  t.row_spacing = 0.06;
  EXPECT_EQ(t.num_points(), 12);
  // id = r * cols + c at (c * col_spacing, r * row_spacing).
  EXPECT_NEAR(t.point(7).x(), 3 * 0.05, 1e-15);
  EXPECT_NEAR(t.point(7).y(), 1 * 0.06, 1e-15);
}

TEST(Target, CharucoCornersAreOpenCVsBoard) {
  const CalibrationTarget t = CalibrationTarget::charuco(6, 8, 0.04, 0.03, "DICT_5X5_100");
  ASSERT_TRUE(t.problem().empty()) << t.problem();
  const auto board = fe::charuco_board(t);
  ASSERT_EQ(int(board->chessboardCorners.size()), t.num_points());
  for (int id = 0; id < t.num_points(); ++id) {
    EXPECT_NEAR(t.point(id).x(), board->chessboardCorners[std::size_t(id)].x, 1e-6) << id;
    EXPECT_NEAR(t.point(id).y(), board->chessboardCorners[std::size_t(id)].y, 1e-6) << id;
  }
}

TEST(Target, CharucoPrintIsOpenCVsDrawing) {
  // The renderer's texture against cv::aruco::CharucoBoard::draw at the centre of every marker
  // cell and square: the layout (top-left square black, marker k in the k-th white square) and
  // the markers' bits.
  for (const int rows : {5, 6}) {
    const CalibrationTarget t = CalibrationTarget::charuco(rows, 7, 0.04, 0.028, "DICT_4X4_50");
    const fe::TargetTexture texture(t, fe::RenderOptions{});
    const int px_per_square = 60;  // 4x4 markers with a border: 6 cells of 4 px in 28 / 40 of 60
    cv::Mat drawn;
    fe::charuco_board(t)->draw(cv::Size(t.cols * px_per_square, t.rows * px_per_square), drawn);
    int compared = 0, differ = 0;
    for (int v = 2; v < drawn.rows; v += 4)
      for (int u = 2; u < drawn.cols; u += 4) {
        const double x = (u + 0.5) * t.square_size / px_per_square;
        const double y = (v + 0.5) * t.square_size / px_per_square;
        const bool white = texture(x, y) > 128;
        // Skip samples within a pixel of an edge of the drawing, where its rounding decides.
        bool edge = false;
        for (int dv = -1; dv <= 1; ++dv)
          for (int du = -1; du <= 1; ++du)
            edge = edge || (drawn.at<std::uint8_t>(v + dv, u + du) > 128) !=
                               (drawn.at<std::uint8_t>(v, u) > 128);
        if (edge) continue;
        ++compared;
        differ += white != (drawn.at<std::uint8_t>(v, u) > 128);
      }
    EXPECT_GT(compared, 2000);
    EXPECT_EQ(differ, 0) << rows << " rows";
  }
}

TEST(Target, AprilGridPrintIsKalibrsTag) {
  // Kalibr draws tag t of 36h11 from its code (AprilTag's tag36h11 table: 0xd5d628584 for tag 0):
  // data cell (i, j) black where bit 6 i + j of the code is 0, the 6 x 6 cells turned by 180
  // degrees, row 0 at the top (y up), inside a 2-cell black border. The renderer's texture must
  // show the same cells, from OpenCV's dictionary.
  const CalibrationTarget t = CalibrationTarget::aprilgrid(1, 2, 0.1, 0.3);
  const fe::TargetTexture texture(t, fe::RenderOptions{});
  const std::uint64_t code = 0xd5d628584ULL;
  const double cell = t.tag_size / 10;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      const bool kalibr_black = ((code >> (6 * i + j)) & 1) == 0;
      // Turned by 180 degrees: Kalibr's cell (i, j) is drawn at row 5 - i, column 5 - j.
      const int row = 5 - i, col = 5 - j;
      const double x = (2 + col + 0.5) * cell, y = t.tag_size - (2 + row + 0.5) * cell;
      EXPECT_EQ(texture(x, y) < 128, kalibr_black) << i << ", " << j;
    }
  // The border, a corner square (black) and the gap (white).
  EXPECT_LT(texture(0.5 * cell, 0.5 * t.tag_size), 128);
  EXPECT_LT(texture(-0.5 * t.tag_spacing * t.tag_size, -0.5 * t.tag_spacing * t.tag_size), 128);
  EXPECT_GT(texture(-0.5 * t.tag_spacing * t.tag_size, 0.5 * t.tag_size), 128);
}

TEST(Target, Problems) {
  EXPECT_NE(CalibrationTarget::checkerboard(2, 9, 0.04).problem().find("3x3"), std::string::npos);
  EXPECT_NE(CalibrationTarget::checkerboard(6, 9, -1).problem().find("not > 0"), std::string::npos);
  EXPECT_NE(CalibrationTarget::aprilgrid(1, 1, 0.04, 0.3).problem().find("2 tags"),
            std::string::npos);
  EXPECT_NE(CalibrationTarget::aprilgrid(6, 6, 0.04, NAN).problem().find("spacing"),
            std::string::npos);
  EXPECT_NE(CalibrationTarget::charuco(6, 8, 0.04, 0.05, "DICT_5X5_100").problem().find("fit"),
            std::string::npos);
  EXPECT_NE(CalibrationTarget::charuco(6, 8, 0.04, 0.03, "").problem().find("dictionary"),
            std::string::npos);
}

TEST(Target, ObservationProblems) {
  const CalibrationTarget t = CalibrationTarget::aprilgrid(2, 2, 0.1, 0.3);
  TargetObservation o{{0, 1, 2}, {{1, 2}, {3, 4}, {5, 6}}};
  EXPECT_TRUE(observation_problem(t, o).empty());
  o.ids[2] = 16;
  EXPECT_NE(observation_problem(t, o).find("id 16 is not on"), std::string::npos);
  o.ids[2] = 1;
  EXPECT_NE(observation_problem(t, o).find("given twice"), std::string::npos);
  o.ids[2] = 2;
  o.corners[1].x() = NAN;
  EXPECT_NE(observation_problem(t, o).find("not finite"), std::string::npos);
  o.corners.pop_back();
  EXPECT_NE(observation_problem(t, o).find("3 ids but 2 corners"), std::string::npos);
}

TEST(Target, CoverageProblems) {
  // A ChArUco board's 7 x 5 corners: seven in one row and one below (a partial view seen at the
  // rim of a 195 degree lens; its pose swung about the row, RMS 142 px) do not fix the pose; two
  // rows of four do.
  const CalibrationTarget t = CalibrationTarget::charuco(6, 8, 0.04, 0.03, "DICT_5X5_100");
  TargetObservation o;
  for (const int id : {0, 1, 2, 3, 4, 5, 6, 13}) {
    o.ids.push_back(id);
    o.corners.emplace_back(10.0 * id, 3.0 * id);
  }
  EXPECT_NE(coverage_problem(t, o).find("along one row"), std::string::npos)
      << coverage_problem(t, o);
  o.ids = {0, 1, 2, 3, 7, 8, 9, 10};
  EXPECT_EQ(coverage_problem(t, o), "");
  o.ids = {0, 7, 14, 21, 28, 1};  // one column but for one
  o.corners.resize(o.ids.size());
  EXPECT_NE(coverage_problem(t, o).find("along one column"), std::string::npos)
      << coverage_problem(t, o);
}

TEST(TargetDictionary, UnknownOrTooSmall) {
  CalibrationTarget t = CalibrationTarget::charuco(6, 8, 0.04, 0.03, "DICT_9X9_100");
  try {
    fe::target_dictionary(t);
    FAIL() << "no error for an unknown dictionary";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'DICT_9X9_100' is not one of OpenCV's"),
              std::string::npos)
        << e.what();
  }
  t = CalibrationTarget::charuco(12, 12, 0.04, 0.03, "DICT_4X4_50");  // 72 markers
  EXPECT_THROW(fe::target_dictionary(t), std::invalid_argument);
}

/// The truth of a target seen by a camera: every corner that projects.
template <class Camera>
TargetObservation project_all(const Camera& camera, const CalibrationTarget& t,
                              const Eigen::Isometry3d& T) {
  TargetObservation o;
  for (int id = 0; id < t.num_points(); ++id) {
    Eigen::Vector2d uv;
    if (camera.project(T * t.point(id), uv)) {
      o.ids.push_back(id);
      o.corners.push_back(uv);
    }
  }
  return o;
}

/// A target `distance` metres away, `angle_deg` off the axis of mv_2p4mp_195, tilted by 40
/// degrees.
Eigen::Isometry3d oblique_pose(double distance, double angle_deg) {
  const double a = angle_deg * M_PI / 180;
  const Eigen::Vector3d dir(std::sin(a), 0, std::cos(a));
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = fe::detail::facing(dir, 40 * M_PI / 180, 0.3, 0.4);
  T.translation() = distance * dir - T.linear() * Eigen::Vector3d(0.15, 0.12, 0);
  return T;
}

TEST(GridCheck, ExactCornersOfStronglyCurvedGridsPass) {
  // The bound's stated margin: exact corners of an AprilGrid and a chessboard up to 85 degrees
  // off the axis of a 195 degree DS lens, 0.3 m away (the target spans about 60 degrees, its
  // squares 100 px and more, the grid bends most): the third-order map's own error stays under
  // the bound (measured worst: 0.087 of the pitch, the chessboard at 85 degrees).
  const auto camera = fe::lens("mv_2p4mp_195").camera();
  for (const CalibrationTarget& t :
       {CalibrationTarget::aprilgrid(6, 6, 0.04, 0.3), CalibrationTarget::checkerboard(6, 9, 0.04)})
    for (const double distance : {0.3, 0.5, 0.8})
      for (const double angle : {0.0, 45.0, 75.0, 85.0}) {
        SCOPED_TRACE(std::string(t.type_name()) + " at " + std::to_string(distance) + " m, " +
                     std::to_string(angle) + " deg");
        const TargetObservation o = project_all(camera, t, oblique_pose(distance, angle));
        ASSERT_EQ(int(o.ids.size()), t.num_points());
        const GridCheck exact = check_grid(t, o);
        EXPECT_EQ(exact.checked, t.num_points());
        EXPECT_LT(exact.worst_ratio, 0.65 * kGridCheckBound) << exact.message;
      }
}

TEST(GridCheck, FindsAMisplacedCorner) {
  // Seen 75 degrees off the axis, 0.5 m away: exact corners pass with room (under a sixth of the
  // bound), noise of 0.05 px passes, one corner moved by a third of the pitch is found.
  const auto camera = fe::lens("mv_2p4mp_195").camera();
  for (const CalibrationTarget& t : {CalibrationTarget::aprilgrid(6, 6, 0.04, 0.3),
                                     CalibrationTarget::checkerboard(6, 9, 0.04)}) {
    SCOPED_TRACE(t.type_name());
    TargetObservation o = project_all(camera, t, oblique_pose(0.5, 75));
    ASSERT_EQ(int(o.ids.size()), t.num_points());
    const GridCheck exact = check_grid(t, o);
    EXPECT_EQ(exact.checked, t.num_points());
    EXPECT_TRUE(exact.ok()) << exact.message;
    EXPECT_LT(exact.worst_ratio, kGridCheckBound / 6) << exact.message;
    std::mt19937 rng(3);
    std::normal_distribution<double> noise(0, 0.05);
    for (auto& c : o.corners) {
      const double dv = noise(rng);
      c += Eigen::Vector2d(noise(rng), dv);
    }
    EXPECT_TRUE(check_grid(t, o).ok()) << check_grid(t, o).message;
    // Move one corner in the middle by a third of the local pitch.
    const std::size_t k = o.ids.size() / 2 + 3;
    const Eigen::Vector2d step = o.corners[k + 1] - o.corners[k];
    o.corners[k] += step.norm() / 3 * Eigen::Vector2d(step.y(), -step.x()).normalized();
    const GridCheck moved = check_grid(t, o);
    EXPECT_FALSE(moved.ok());
    EXPECT_EQ(moved.worst, int(k)) << moved.message;
    EXPECT_GT(moved.worst_ratio, kGridCheckBound);
  }
}

TEST(GridCheck, CornersWithFewNeighboursAreNotChecked) {
  // One tag alone: three neighbours each, nothing to predict from.
  const CalibrationTarget t = CalibrationTarget::aprilgrid(3, 3, 0.04, 0.3);
  TargetObservation o;
  const auto ids = t.tag_corner_ids(4);
  for (const int id : ids) {
    o.ids.push_back(id);
    o.corners.emplace_back(1000 * t.point(id).x(), 1000 * t.point(id).y());
  }
  o.corners[0].x() += 30;  // far off, but unverifiable
  const GridCheck g = check_grid(t, o);
  EXPECT_EQ(g.checked, 0);
  EXPECT_TRUE(g.ok());
  EXPECT_EQ(g.worst, -1);
}

TEST(TargetYaml, ReadsKalibrsAndTheCharucoDescription) {
  const CalibrationTarget a = io::parse_target(
      "target_type: 'aprilgrid' #gridtype\ntagCols: 6\ntagRows: 5\ntagSize: 0.088\n"
      "tagSpacing: 0.3\n");
  EXPECT_EQ(a.type, TargetType::kAprilGrid);
  EXPECT_EQ(a.cols, 6);
  EXPECT_EQ(a.rows, 5);
  EXPECT_EQ(a.tag_size, 0.088);
  EXPECT_EQ(a.tag_spacing, 0.3);
  const CalibrationTarget c = io::parse_target(
      "target_type: 'checkerboard'\ntargetCols: 6\ntargetRows: 7\nrowSpacingMeters: 0.06\n"
      "colSpacingMeters: 0.05\nextra: ignored\n");
  EXPECT_EQ(c.type, TargetType::kCheckerboard);
  EXPECT_EQ(c.rows, 7);
  EXPECT_EQ(c.cols, 6);
  EXPECT_EQ(c.row_spacing, 0.06);
  EXPECT_EQ(c.col_spacing, 0.05);
  const CalibrationTarget h = io::parse_target(
      "target_type: charuco\nsquaresX: 8\nsquaresY: 6\nsquareSize: 0.04\nmarkerSize: 0.03\n"
      "dictionary: DICT_5X5_100\n");
  EXPECT_EQ(h.type, TargetType::kCharuco);
  EXPECT_EQ(h.cols, 8);
  EXPECT_EQ(h.rows, 6);
  EXPECT_EQ(h.dictionary, "DICT_5X5_100");
  for (const CalibrationTarget& t : {a, c, h}) {
    const CalibrationTarget back = io::parse_target(io::format_target(t));
    EXPECT_EQ(back.describe(), t.describe());
  }
  // The files of examples/data/targets, which the README names.
  for (const char* name : {"aprilgrid", "checkerboard", "charuco"})
    EXPECT_NO_THROW(io::read_target(std::string(FISHPROJ_SOURCE_DIR) + "/examples/data/targets/" +
                                    name + ".yaml"))
        << name;
}

TEST(TargetYaml, ErrorsNameTheField) {
  auto error = [](const std::string& text) {
    try {
      io::parse_target(text, "t.yaml");
    } catch (const io::FileError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string grid = "target_type: aprilgrid\ntagCols: 6\ntagRows: 6\n";
  EXPECT_EQ(error(grid + "tagSpacing: 0.3\n"), "t.yaml: tagSize: missing");
  EXPECT_EQ(error(grid + "tagSize: -0.04\ntagSpacing: 0.3\n"),
            "t.yaml: tagSize: must be > 0, got -0.04");
  EXPECT_EQ(error(grid + "tagSize: 0\ntagSpacing: 0.3\n"), "t.yaml: tagSize: must be > 0, got 0");
  EXPECT_EQ(error(grid + "tagSize: '0.04'\ntagSpacing: 0.3\n"),
            "t.yaml: tagSize: expected a number, got the quoted string '0.04'");
  EXPECT_EQ(error("target_type: aprilgrid\ntagCols: -6\ntagRows: 6\ntagSize: 1\ntagSpacing: 1\n"),
            "t.yaml: tagCols: must be an integer from 1 to 1000, got -6");
  EXPECT_NE(error("target_type: circlegrid\n").find("circle grids are not supported"),
            std::string::npos);
  EXPECT_EQ(error("target_type: chessboard\n"),
            "t.yaml: target_type: unknown target type 'chessboard' (fishproj reads checkerboard, "
            "aprilgrid and charuco)");
  EXPECT_EQ(error("tagCols: 6\n"), "t.yaml: target_type: missing");
  EXPECT_NE(error("[1, 2]\n").find("expected a target description"), std::string::npos);
  EXPECT_NE(error("target_type: charuco\nsquaresX: 8\nsquaresY: 6\nsquareSize: 0.04\n"
                  "markerSize: 0.05\ndictionary: DICT_5X5_100\n")
                .find("does not fit in the square"),
            std::string::npos);
  EXPECT_NE(error("target_type: [\n").find("t.yaml: line"), std::string::npos);
}

TEST(CalibrateTarget, PartialViewsOfAnAprilGridThroughKb4) {
  // Observations of parts of an AprilGrid (corners off the image or past the 97.5 degree rim
  // left out, as a detector leaves them), 0.1 px noise: the C++ API with the target recovers
  // the lens, and a view of shifted corners is reported as an outlier view.
  const auto& lens = fe::kb4_lens("tumvi_1024_kb4");
  const auto camera = lens.camera();
  const CalibrationTarget t = CalibrationTarget::aprilgrid(6, 6, 0.04, 0.3);
  fe::PoseSampling s;
  s.num_views = 10;
  s.max_angle_deg = 97.5;
  s.min_size_deg = 50;
  s.max_size_deg = 90;
  s.partial_share = 0.5;
  s.seed = 5;
  const auto poses = fe::random_target_poses(camera, lens.width, lens.height, t, s);
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0, 0.1);
  std::vector<TargetObservation> observations;
  double widest = 0;
  for (const auto& T : poses) {
    TargetObservation o = fe::project_target(camera, lens.width, lens.height, t, T, 97.5);
    for (std::size_t i = 0; i < o.ids.size(); ++i) {
      const double dv = noise(rng);
      o.corners[i] += Eigen::Vector2d(noise(rng), dv);
      widest = std::max(widest, std::acos((T * t.point(o.ids[i])).normalized().z()));
    }
    observations.push_back(o);
  }
  EXPECT_GT(widest * 180 / M_PI, 90);
  int partial = 0;
  for (const auto& o : observations) partial += int(o.ids.size()) < t.num_points();
  EXPECT_GE(partial, 5);
  const CalibrationResult r = calibrate("kb4", lens.width, lens.height, t, observations);
  EXPECT_NEAR(r.params[0], lens.kb4[0], 5e-4 * lens.kb4[0]);
  EXPECT_NEAR(r.params[2], lens.kb4[2], 0.2);
  EXPECT_NEAR(r.params[3], lens.kb4[3], 0.2);
  EXPECT_TRUE(r.outlier_views.empty());

  // One view's corners shifted by 2 px in varying directions: far above the others.
  std::vector<TargetObservation> bad = observations;
  for (std::size_t i = 0; i < bad[2].corners.size(); ++i)
    bad[2].corners[i] += 2.0 * Eigen::Vector2d(std::cos(double(i)), std::sin(double(i)));
  const CalibrationResult rb = calibrate("kb4", lens.width, lens.height, t, bad);
  ASSERT_EQ(rb.outlier_views.size(), 1u);
  EXPECT_EQ(rb.outlier_views[0], 2);

  // Bad observations are errors naming the view.
  std::vector<TargetObservation> wrong = observations;
  wrong[1].ids[0] = 999;
  try {
    calibrate("kb4", lens.width, lens.height, t, wrong);
    FAIL() << "no error";
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("view 1: corner 0: id 999 is not on the aprilgrid"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
