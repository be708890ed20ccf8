// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Planar calibration targets and what was seen of them: the chessboard, Kalibr's AprilGrid and
/// a ChArUco board, each as a numbered set of corners on the target (metres, in the z = 0
/// plane), an observation as the ids of the corners identified in one image with their pixel
/// positions, and a check of an observation against the target's own grid that finds
/// misplaced corners before any camera model is fitted. Eigen only (no Ceres, no OpenCV): the
/// corners are found by the caller; fishproj/calib/calibrate.hpp fits a camera to them.
///
/// Corner ids and positions (the `point(id)` of each target):
///  - checkerboard (Kalibr `checkerboard`): rows x cols inner corners, id = r * cols + c at
///    (c * col_spacing, r * row_spacing, 0); the order of cv::findChessboardCorners with
///    pattern size (cols, rows). row_spacing is the distance between two rows (Kalibr
///    `rowSpacingMeters`), col_spacing between two columns (`colSpacingMeters`).
///  - aprilgrid (Kalibr `aprilgrid`): rows x cols AprilTags 36h11 of edge tag_size (the outer
///    edge of the black border), tag_spacing * tag_size apart, ids 0, 1, ... row by row from
///    the bottom left, with a black square of the gap's size at every tag corner (Kalibr's
///    kalibr_create_target_pdf). The corners form a (2 rows) x (2 cols) grid in Kalibr's order:
///    id = gr * 2 cols + gc at x = (gc / 2) (1 + tag_spacing) tag_size + (gc % 2) tag_size,
///    y likewise from gr (y up, as printed); tag t has the corners b, b + 1, b + 2 cols + 1,
///    b + 2 cols (bottom left, bottom right, top right, top left) with
///    b = (t / cols) 4 cols + (t % cols) 2.
///  - charuco: the board of OpenCV's cv::aruco::CharucoBoard::create(cols, rows, square_size,
///    marker_size, dictionary): cols x rows squares, the top-left one black, a marker of edge
///    marker_size centred in every white square (ids 0, 1, ... row by row from the top left);
///    its (rows - 1) x (cols - 1) inner chessboard corners are the points, id = r (cols - 1) + c
///    at ((c + 1) square_size, (r + 1) square_size, 0) (y down, as OpenCV draws the board), the
///    ids cv::aruco::interpolateCornersCharuco returns.
#pragma once

#include <Eigen/Core>
#include <Eigen/QR>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace fishproj {

/// One view of a planar calibration target: the target's points in its own frame (metres, in
/// the z = 0 plane) and where they were seen in the image (pixels; pixel centres at integer
/// coordinates, as OpenCV's corner detectors return them).
struct CalibrationView {
  std::vector<Eigen::Vector3d> board_points;
  std::vector<Eigen::Vector2d> corners;
};

enum class TargetType { kCheckerboard, kAprilGrid, kCharuco };

/// A planar target. Build one with checkerboard(), aprilgrid() or charuco() (or read Kalibr's
/// target YAML with fishproj::io::read_target); problem() says what is wrong with one built by
/// hand.
struct CalibrationTarget {
  TargetType type = TargetType::kCheckerboard;
  /// checkerboard: inner corners; aprilgrid: tags; charuco: squares.
  int rows = 6, cols = 9;
  double row_spacing = 0.04, col_spacing = 0.04;  ///< checkerboard (metres)
  double tag_size = 0, tag_spacing = 0;           ///< aprilgrid: edge (metres), gap / edge
  double square_size = 0, marker_size = 0;        ///< charuco (metres)
  /// charuco: the name of one of OpenCV's predefined ArUco dictionaries ("DICT_5X5_100", ...),
  /// used by the detector only.
  std::string dictionary;

  static CalibrationTarget checkerboard(int rows, int cols, double square) {
    CalibrationTarget t;
    t.rows = rows, t.cols = cols, t.row_spacing = square, t.col_spacing = square;
    return t;
  }
  static CalibrationTarget aprilgrid(int tag_rows, int tag_cols, double tag_size,
                                     double tag_spacing) {
    CalibrationTarget t;
    t.type = TargetType::kAprilGrid;
    t.rows = tag_rows, t.cols = tag_cols, t.tag_size = tag_size, t.tag_spacing = tag_spacing;
    return t;
  }
  static CalibrationTarget charuco(int squares_y, int squares_x, double square_size,
                                   double marker_size, std::string dictionary) {
    CalibrationTarget t;
    t.type = TargetType::kCharuco;
    t.rows = squares_y, t.cols = squares_x, t.square_size = square_size;
    t.marker_size = marker_size, t.dictionary = std::move(dictionary);
    return t;
  }

  /// "checkerboard", "aprilgrid" or "charuco" (Kalibr's target_type).
  const char* type_name() const;
  /// One line: "aprilgrid 6x6 tags of 0.088 m, spacing 0.3 (144 corners)".
  std::string describe() const;
  /// What is wrong with the target's numbers (an empty string when nothing): counts below the
  /// smallest usable board, sizes not finite or not positive, a ChArUco marker that does not
  /// fit its square or no dictionary.
  std::string problem() const;
  /// True for the targets whose corners are identified one by one (aprilgrid, charuco): a view
  /// of part of the target counts. A chessboard counts only when seen whole.
  bool identifies_corners() const { return type != TargetType::kCheckerboard; }

  /// The grid of corners: grid_rows() x grid_cols() positions, id = row * grid_cols() + col.
  int grid_rows() const;
  int grid_cols() const;
  int num_points() const { return grid_rows() * grid_cols(); }
  /// The corner's position on the target (metres, z = 0). id in [0, num_points()).
  Eigen::Vector3d point(int id) const;
  std::vector<Eigen::Vector3d> points() const;
  /// aprilgrid: the ids of tag t's corners, bottom left, bottom right, top right, top left
  /// (Kalibr's order). t in [0, rows * cols).
  std::array<int, 4> tag_corner_ids(int t) const;
  /// The mean distance between neighbouring corners (metres): the scale of the grid check.
  double pitch() const;
  /// How far from a corner the target shows nothing but that corner's X junction (metres): a
  /// whole square on a chessboard, the corner square's edge on an AprilGrid, the white margin
  /// around a ChArUco marker. A corner refinement window must stay inside it.
  double clean_radius() const;
};

/// The corners identified in one image: ids (CalibrationTarget::point) and pixel positions
/// (pixel centres at integer coordinates), in any order.
struct TargetObservation {
  std::vector<int> ids;
  std::vector<Eigen::Vector2d> corners;
};

/// The first problem of an observation for the target (an empty string when none): sizes that
/// differ, an id out of range or given twice, a corner that is not finite.
inline std::string observation_problem(const CalibrationTarget& target,
                                       const TargetObservation& observation);

/// Why the corners of an observation cannot fix the target's pose (an empty string when they
/// can): fewer than two grid rows or fewer than two grid columns hold two or more of them (the
/// corners lie on one line of the grid but for single ones, and a pose from them swings about
/// that line). The observation must have no observation_problem().
inline std::string coverage_problem(const CalibrationTarget& target,
                                    const TargetObservation& observation);

/// The view calibrate() fits: the target's point of every observed id with its corner. The
/// observation must have no observation_problem().
inline CalibrationView make_view(const CalibrationTarget& target,
                                 const TargetObservation& observation);

/// The bound of GridCheck::worst_ratio below which an observation fits its grid: a corner may
/// be off the position its neighbours predict by at most this share of the grid's pitch.
/// Exact projections through a 195 degree lens give up to 0.09 for a board 0.3 m from the
/// lens, where its squares span 100 px and more and the grid bends most (tests/test_targets.cpp
/// measures such cases); corners found on rendered images and the misplaced ones are in the
/// README's corner section.
inline constexpr double kGridCheckBound = 0.15;
/// check_grid predicts a corner from at least this many neighbours (six coefficients a side for
/// the second-order map).
inline constexpr int kGridCheckMinNeighbours = 8;

/// The result of check_grid().
struct GridCheck {
  int checked = 0;         ///< corners that had enough neighbours to be predicted
  int bad = 0;             ///< corners off their prediction by more than the bound
  int worst = -1;          ///< index (in the observation) of the worst corner; -1: none checked
  double worst_ratio = 0;  ///< its error as a share of the local pitch
  double worst_px = 0;     ///< its error in pixels
  /// Per corner of the observation: its ratio and its error in pixels (NaN: not checked).
  std::vector<double> ratios, errors_px;
  bool ok() const { return bad == 0; }
  /// "corner 17 (id 40) is 3.21 px (0.35 of the grid pitch) off where its 8 neighbours put it"
  std::string message;
};

/// Checks each corner against its neighbours on the target: a polynomial map from the target's
/// plane to the image, of third order (second where fewer than 14 neighbours were seen), fitted
/// by least squares to the identified corners of the 5 x 5 grid block around the corner (the
/// corner itself left out), predicts where the corner is; its distance to the observed corner,
/// divided by the pixels a grid pitch spans there (from the map's linear terms), is the
/// corner's ratio. Over four pitches such a map follows a fisheye's curvature closely, so a ratio
/// above `bound` means a misplaced corner (or a misplaced neighbour), not a strongly
/// distorting lens. Corners with fewer than kGridCheckMinNeighbours identified neighbours in
/// the block, or neighbours that do not determine the map, are not checked. The observation
/// must have no observation_problem().
inline GridCheck check_grid(const CalibrationTarget& target, const TargetObservation& observation,
                            double bound = kGridCheckBound);

// ---------------------------------------------------------------------------------------------

inline const char* CalibrationTarget::type_name() const {
  switch (type) {
    case TargetType::kCheckerboard:
      return "checkerboard";
    case TargetType::kAprilGrid:
      return "aprilgrid";
    case TargetType::kCharuco:
      return "charuco";
  }
  return "?";
}

inline std::string CalibrationTarget::describe() const {
  char s[256];
  const int n = problem().empty() ? num_points() : 0;
  switch (type) {
    case TargetType::kCheckerboard:
      if (row_spacing == col_spacing)
        std::snprintf(s, sizeof s, "checkerboard %dx%d inner corners, squares of %g m", rows, cols,
                      row_spacing);
      else
        std::snprintf(s, sizeof s,
                      "checkerboard %dx%d inner corners, %g m between rows, %g m between columns",
                      rows, cols, row_spacing, col_spacing);
      return s;
    case TargetType::kAprilGrid:
      std::snprintf(s, sizeof s, "aprilgrid %dx%d tags of %g m, spacing %g (%d corners)", rows,
                    cols, tag_size, tag_spacing, n);
      return s;
    case TargetType::kCharuco:
      std::snprintf(s, sizeof s,
                    "charuco %dx%d squares of %g m, markers of %g m from %s (%d corners)", rows,
                    cols, square_size, marker_size, dictionary.c_str(), n);
      return s;
  }
  return "?";
}

inline std::string CalibrationTarget::problem() const {
  auto positive = [](double x) { return std::isfinite(x) && x > 0; };
  auto number = [](double x) {
    char s[48];
    std::snprintf(s, sizeof s, "%g", x);
    return std::string(s);
  };
  switch (type) {
    case TargetType::kCheckerboard:
      if (rows < 3 || cols < 3)
        return "a checkerboard needs at least 3x3 inner corners, got " + std::to_string(rows) +
               "x" + std::to_string(cols);
      if (!positive(row_spacing)) return "row spacing " + number(row_spacing) + " is not > 0";
      if (!positive(col_spacing)) return "column spacing " + number(col_spacing) + " is not > 0";
      return {};
    case TargetType::kAprilGrid:
      if (rows < 1 || cols < 1 || rows * cols < 2)
        return "an aprilgrid needs at least 2 tags, got " + std::to_string(rows) + "x" +
               std::to_string(cols);
      if (!positive(tag_size)) return "tag size " + number(tag_size) + " is not > 0";
      if (!positive(tag_spacing)) return "tag spacing " + number(tag_spacing) + " is not > 0";
      return {};
    case TargetType::kCharuco:
      if (rows < 3 || cols < 3)
        return "a charuco board needs at least 3x3 squares, got " + std::to_string(rows) + "x" +
               std::to_string(cols);
      if (!positive(square_size)) return "square size " + number(square_size) + " is not > 0";
      if (!positive(marker_size)) return "marker size " + number(marker_size) + " is not > 0";
      if (!(marker_size < square_size))
        return "marker size " + number(marker_size) + " does not fit in the square (" +
               number(square_size) + ")";
      if (dictionary.empty()) return "no marker dictionary";
      return {};
  }
  return "unknown target type";
}

inline int CalibrationTarget::grid_rows() const {
  switch (type) {
    case TargetType::kAprilGrid:
      return 2 * rows;
    case TargetType::kCharuco:
      return rows - 1;
    case TargetType::kCheckerboard:
      break;
  }
  return rows;
}

inline int CalibrationTarget::grid_cols() const {
  switch (type) {
    case TargetType::kAprilGrid:
      return 2 * cols;
    case TargetType::kCharuco:
      return cols - 1;
    case TargetType::kCheckerboard:
      break;
  }
  return cols;
}

inline Eigen::Vector3d CalibrationTarget::point(int id) const {
  const int r = id / grid_cols(), c = id % grid_cols();
  switch (type) {
    case TargetType::kAprilGrid: {
      const double pitch_tags = (1 + tag_spacing) * tag_size;
      return {(c / 2) * pitch_tags + (c % 2) * tag_size, (r / 2) * pitch_tags + (r % 2) * tag_size,
              0.0};
    }
    case TargetType::kCharuco:
      return {(c + 1) * square_size, (r + 1) * square_size, 0.0};
    case TargetType::kCheckerboard:
      break;
  }
  return {c * col_spacing, r * row_spacing, 0.0};
}

inline std::vector<Eigen::Vector3d> CalibrationTarget::points() const {
  std::vector<Eigen::Vector3d> p;
  for (int id = 0; id < num_points(); ++id) p.push_back(point(id));
  return p;
}

inline std::array<int, 4> CalibrationTarget::tag_corner_ids(int t) const {
  const int gc = 2 * cols;
  const int b = (t / cols) * 2 * gc + (t % cols) * 2;
  return {b, b + 1, b + gc + 1, b + gc};
}

inline double CalibrationTarget::pitch() const {
  switch (type) {
    case TargetType::kAprilGrid:
      return 0.5 * (1 + tag_spacing) * tag_size;
    case TargetType::kCharuco:
      return square_size;
    case TargetType::kCheckerboard:
      break;
  }
  return 0.5 * (row_spacing + col_spacing);
}

inline double CalibrationTarget::clean_radius() const {
  switch (type) {
    case TargetType::kAprilGrid:
      return tag_spacing * tag_size;
    case TargetType::kCharuco:
      return 0.5 * (square_size - marker_size);
    case TargetType::kCheckerboard:
      break;
  }
  return std::min(row_spacing, col_spacing);
}

inline std::string observation_problem(const CalibrationTarget& target,
                                       const TargetObservation& observation) {
  if (observation.ids.size() != observation.corners.size())
    return std::to_string(observation.ids.size()) + " ids but " +
           std::to_string(observation.corners.size()) + " corners";
  std::vector<bool> seen(std::size_t(std::max(target.num_points(), 0)), false);
  for (std::size_t i = 0; i < observation.ids.size(); ++i) {
    const int id = observation.ids[i];
    if (id < 0 || id >= target.num_points())
      return "corner " + std::to_string(i) + ": id " + std::to_string(id) + " is not on the " +
             target.type_name() + " (ids 0 to " + std::to_string(target.num_points() - 1) + ")";
    if (seen[std::size_t(id)])
      return "corner " + std::to_string(i) + ": id " + std::to_string(id) + " is given twice";
    seen[std::size_t(id)] = true;
    if (!observation.corners[i].allFinite())
      return "corner " + std::to_string(i) + " (id " + std::to_string(id) + ") is not finite";
  }
  return {};
}

inline std::string coverage_problem(const CalibrationTarget& target,
                                    const TargetObservation& observation) {
  std::vector<int> per_row(std::size_t(std::max(target.grid_rows(), 0)), 0);
  std::vector<int> per_col(std::size_t(std::max(target.grid_cols(), 0)), 0);
  for (const int id : observation.ids) {
    ++per_row[std::size_t(id / target.grid_cols())];
    ++per_col[std::size_t(id % target.grid_cols())];
  }
  const auto lines = [](const std::vector<int>& counts) {
    return std::count_if(counts.begin(), counts.end(), [](int n) { return n >= 2; });
  };
  const auto rows = lines(per_row), cols = lines(per_col);
  if (rows >= 2 && cols >= 2) return {};
  // Neither direction holding two lines: the corners lie along the line that holds the most.
  const auto most = [](const std::vector<int>& counts) {
    return counts.empty() ? 0 : *std::max_element(counts.begin(), counts.end());
  };
  const bool along_row = rows < 2 && (cols >= 2 || most(per_row) >= most(per_col));
  return "the corners lie along one " + std::string(along_row ? "row" : "column") +
         " of the grid (" + std::to_string(rows) + " rows and " + std::to_string(cols) +
         " columns hold two or more): they do not fix the target's pose";
}

inline CalibrationView make_view(const CalibrationTarget& target,
                                 const TargetObservation& observation) {
  CalibrationView view;
  for (const int id : observation.ids) view.board_points.push_back(target.point(id));
  view.corners = observation.corners;
  return view;
}

inline GridCheck check_grid(const CalibrationTarget& target, const TargetObservation& observation,
                            double bound) {
  GridCheck out;
  const int rows = target.grid_rows(), cols = target.grid_cols();
  std::vector<int> index(std::size_t(std::max(target.num_points(), 0)), -1);
  for (std::size_t i = 0; i < observation.ids.size(); ++i)
    index[std::size_t(observation.ids[i])] = int(i);
  const double pitch = target.pitch();
  out.ratios.assign(observation.ids.size(), std::numeric_limits<double>::quiet_NaN());
  out.errors_px = out.ratios;
  Eigen::Matrix<double, 24, 10> A;
  Eigen::Matrix<double, 24, 2> B;
  for (std::size_t i = 0; i < observation.ids.size(); ++i) {
    const int id = observation.ids[i];
    const int r = id / cols, c = id % cols;
    const Eigen::Vector2d centre = target.point(id).head<2>();
    Eigen::Index n = 0;
    for (int dr = -2; dr <= 2; ++dr)
      for (int dc = -2; dc <= 2; ++dc) {
        const int rr = r + dr, cc = c + dc;
        if ((dr == 0 && dc == 0) || rr < 0 || cc < 0 || rr >= rows || cc >= cols) continue;
        const int j = index[std::size_t(rr * cols + cc)];
        if (j < 0) continue;
        // Target coordinates relative to the corner, in pitches.
        const Eigen::Vector2d q = (target.point(rr * cols + cc).head<2>() - centre) / pitch;
        const double x = q.x(), y = q.y();
        A.row(n) << 1, x, y, x * x, x * y, y * y, x * x * x, x * x * y, x * y * y, y * y * y;
        B.row(n) = observation.corners[std::size_t(j)].transpose();
        ++n;
      }
    if (n < kGridCheckMinNeighbours) continue;
    // Third order where the neighbours determine it with room to spare, second order else.
    Eigen::MatrixXd X;
    for (const Eigen::Index terms : {Eigen::Index(10), Eigen::Index(6)}) {
      if (n < terms + 4 && terms == 10) continue;
      const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A.topLeftCorner(n, terms));
      if (qr.rank() < terms) continue;
      X = qr.solve(Eigen::MatrixXd(B.topRows(n)));
      break;
    }
    if (X.rows() == 0) continue;
    // The fit at the corner (q = 0) and the pixels a pitch spans there (its linear terms).
    const Eigen::Vector2d predicted = X.row(0).transpose();
    const double scale = std::sqrt(std::abs(X(1, 0) * X(2, 1) - X(2, 0) * X(1, 1)));
    if (!(scale > 0) || !std::isfinite(scale) || !predicted.allFinite()) continue;
    const double error = (predicted - observation.corners[i]).norm();
    const double ratio = error / scale;
    out.ratios[i] = ratio;
    out.errors_px[i] = error;
    ++out.checked;
    if (ratio > bound) ++out.bad;
    if (out.worst < 0 || ratio > out.worst_ratio) {
      out.worst = int(i);
      out.worst_ratio = ratio;
      out.worst_px = error;
      char s[200];
      std::snprintf(s, sizeof s,
                    "corner %d (id %d) is %.2f px (%.3f of the grid pitch) off where its %d "
                    "neighbours put it",
                    int(i), id, error, ratio, int(n));
      out.message = s;
    }
  }
  return out;
}

}  // namespace fishproj
