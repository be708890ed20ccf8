// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// AprilGrid and ChArUco targets with OpenCV's aruco module: finding their corners in an image
/// (every identified corner, however much of the target is in view), rendering them through
/// any fishproj camera with known truth, and the chessboard through the same interface, for
/// fishproj_calibrate, fishproj_corners and the tests. The target geometry and corner ids are
/// fishproj::CalibrationTarget's (fishproj/calib/target.hpp).
///
/// Corner detection, per target (TargetDetectionOptions::detector; the defaults are the most
/// accurate options fishproj_corners measured, see the README's corner section):
///  - checkerboard: find_corners (render_board.hpp), the whole board or nothing;
///  - aprilgrid: cv::aruco::detectMarkers with DICT_APRILTAG_36h11 and a 2-bit black border
///    (Kalibr's tags), corner refinement "aruco" (none), "aruco-subpix", "aruco-contour" or
///    "apriltag" (OpenCV's CORNER_REFINE_* methods); each tag's four corners map to Kalibr's
///    corner ids (a Kalibr tag is printed turned by 180 degrees from OpenCV's marker image);
///  - charuco: markers as above (1-bit border, the target's dictionary), then the chessboard
///    corners by cv::aruco::interpolateCornersCharuco ("charuco": its local homographies and
///    its own cornerSubPix) or by the local homography of the markers next to each corner
///    alone ("charuco-homography").
/// Then cv::cornerSubPix on the corners (TargetDetectionOptions::subpix_half_window; per
/// corner: refine_target_corners) and the checks: too many corners the refinement moved far,
/// or a corner off its grid (fishproj::check_grid), and the detection counts as failed, the
/// next detector is tried.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <fishproj/calib/target.hpp>
#include <fishproj/interop/opencv.hpp>
#include <fishproj/warp/views.hpp>
#include <fishproj/warp/warp_map.hpp>
#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/core.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "render_board.hpp"

namespace fishproj::examples {

/// OpenCV's predefined ArUco dictionaries by name (cv::aruco::PREDEFINED_DICTIONARY_NAME).
inline const std::vector<std::pair<std::string, int>>& aruco_dictionary_names() {
  namespace a = cv::aruco;
  static const std::vector<std::pair<std::string, int>> names = {
      {"DICT_4X4_50", a::DICT_4X4_50},
      {"DICT_4X4_100", a::DICT_4X4_100},
      {"DICT_4X4_250", a::DICT_4X4_250},
      {"DICT_4X4_1000", a::DICT_4X4_1000},
      {"DICT_5X5_50", a::DICT_5X5_50},
      {"DICT_5X5_100", a::DICT_5X5_100},
      {"DICT_5X5_250", a::DICT_5X5_250},
      {"DICT_5X5_1000", a::DICT_5X5_1000},
      {"DICT_6X6_50", a::DICT_6X6_50},
      {"DICT_6X6_100", a::DICT_6X6_100},
      {"DICT_6X6_250", a::DICT_6X6_250},
      {"DICT_6X6_1000", a::DICT_6X6_1000},
      {"DICT_7X7_50", a::DICT_7X7_50},
      {"DICT_7X7_100", a::DICT_7X7_100},
      {"DICT_7X7_250", a::DICT_7X7_250},
      {"DICT_7X7_1000", a::DICT_7X7_1000},
      {"DICT_ARUCO_ORIGINAL", a::DICT_ARUCO_ORIGINAL},
      {"DICT_APRILTAG_16h5", a::DICT_APRILTAG_16h5},
      {"DICT_APRILTAG_25h9", a::DICT_APRILTAG_25h9},
      {"DICT_APRILTAG_36h10", a::DICT_APRILTAG_36h10},
      {"DICT_APRILTAG_36h11", a::DICT_APRILTAG_36h11}};
  return names;
}

/// The dictionary a target's markers come from: DICT_APRILTAG_36h11 for an AprilGrid, the
/// named one for a ChArUco board. \throws std::invalid_argument for a name OpenCV does not
/// have (listing those it has), a target with more markers than the dictionary, or a
/// chessboard.
inline cv::Ptr<cv::aruco::Dictionary> target_dictionary(const CalibrationTarget& target) {
  if (target.type == TargetType::kCheckerboard)
    throw std::invalid_argument("a checkerboard has no marker dictionary");
  const std::string name =
      target.type == TargetType::kAprilGrid ? "DICT_APRILTAG_36h11" : target.dictionary;
  const auto& names = aruco_dictionary_names();
  const auto it =
      std::find_if(names.begin(), names.end(), [&](const auto& n) { return n.first == name; });
  if (it == names.end()) {
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n.first;
    throw std::invalid_argument("dictionary '" + name + "' is not one of OpenCV's (" + known + ")");
  }
  cv::Ptr<cv::aruco::Dictionary> dictionary = cv::aruco::getPredefinedDictionary(it->second);
  const int markers = target.type == TargetType::kAprilGrid
                          ? target.rows * target.cols
                          : (target.rows * target.cols) / 2;  // the white squares
  if (markers > dictionary->bytesList.rows)
    throw std::invalid_argument("the " + std::string(target.type_name()) + " needs " +
                                std::to_string(markers) + " markers, " + name + " has " +
                                std::to_string(dictionary->bytesList.rows));
  return dictionary;
}

/// OpenCV's board object of a ChArUco target (its layout is CalibrationTarget's).
inline cv::Ptr<cv::aruco::CharucoBoard> charuco_board(const CalibrationTarget& target) {
  return cv::aruco::CharucoBoard::create(target.cols, target.rows, float(target.square_size),
                                         float(target.marker_size), target_dictionary(target));
}

/// The detectors tried after `detector` when it finds nothing usable: the type's others that
/// measured as accurate (fishproj_corners), not the slow "apriltag" nor "charuco-homography",
/// whose corners bend with the lens.
inline std::vector<std::string> fallback_detectors(TargetType type) {
  switch (type) {
    case TargetType::kAprilGrid:
      return {"aruco-contour", "aruco", "aruco-subpix"};
    case TargetType::kCharuco:
      return {"charuco"};
    case TargetType::kCheckerboard:
      break;
  }
  return {"sb-accuracy", "sb-exhaustive", "sb", "classic"};
}

/// The detectors TargetDetectionOptions::detector takes for a target type, the default first.
inline std::vector<std::string> target_detectors(TargetType type) {
  switch (type) {
    case TargetType::kAprilGrid:
      return {"aruco-contour", "aruco", "aruco-subpix", "apriltag"};
    case TargetType::kCharuco:
      return {"charuco", "charuco-homography"};
    case TargetType::kCheckerboard:
      break;
  }
  return corner_detectors();
}

/// How detect_target finds a target's corners.
struct TargetDetectionOptions {
  /// One of target_detectors(type); empty: the type's default (its first).
  std::string detector;
  /// cv::cornerSubPix half window after detection: 0 none, > 0 fixed, kAutoWindow per corner
  /// (refine_target_corners with window_fraction); kDefaultWindow: the target type's default.
  static constexpr int kDefaultWindow = -2;
  int subpix_half_window = kDefaultWindow;
  /// The per-corner window's share of the target's clean radius; 0: the type's default
  /// (default_window_fraction).
  double window_fraction = 0;
  /// When the detector finds nothing usable, the type's other detectors are tried.
  bool fallback = true;
  /// The checks: on a chessboard more than max_far_moves corners moved far by the refinement
  /// (CornerOptions::check), on any target a corner off its grid by more than grid_bound of
  /// the pitch (on an AprilGrid or a ChArUco board the corners moved far are left out).
  bool check = true;
  int max_far_moves = 2;
  double grid_bound = kGridCheckBound;
  /// Fewer identified corners than this: the view is not used.
  int min_corners = 8;
};

/// The default cv::cornerSubPix half window of a target type (TargetDetectionOptions).
inline int default_subpix_window(TargetType type) {
  switch (type) {
    case TargetType::kAprilGrid:
      return CornerOptions::kAutoWindow;
    case TargetType::kCharuco:
      return 5;
    case TargetType::kCheckerboard:
      break;
  }
  return CornerOptions::kAutoWindow;
}

/// The default share of the clean radius of a per-corner window (TargetDetectionOptions): a
/// quarter on a chessboard (measured, the README's chessboard table), half on the targets
/// whose clean radius is a gap or a margin rather than a whole square (measured, the
/// AprilGrid and ChArUco table).
inline double default_window_fraction(TargetType type) {
  return type == TargetType::kCheckerboard ? 0.25 : 0.5;
}

/// What detect_target found.
struct TargetDetection {
  TargetObservation observation;  ///< empty ids: nothing usable found
  std::string detector;           ///< the detector that found it
  std::string failure;            ///< when nothing was found: why, in words
  /// Detectors whose corners failed the checks, each with the reason.
  std::vector<std::string> rejected;
  /// Things worth saying about a detection that was kept (foreign or duplicated tags).
  std::vector<std::string> notes;
};

namespace detail {

/// The homography H (pixels = H [x y 1], up to scale) through point pairs of the target's plane
/// and the image, by the normalised DLT; false when the points are (nearly) collinear.
inline bool fit_homography(const std::vector<Eigen::Vector2d>& from,
                           const std::vector<Eigen::Vector2d>& to, Eigen::Matrix3d& H) {
  const std::size_t n = from.size();
  if (n < 4) return false;
  auto normaliser = [](const std::vector<Eigen::Vector2d>& p) {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const auto& q : p) c += q;
    c /= double(p.size());
    double spread = 0;
    for (const auto& q : p) spread += (q - c).norm();
    const double s = spread > 0 ? std::sqrt(2.0) * double(p.size()) / spread : 1.0;
    Eigen::Matrix3d N;
    N << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
    return N;
  };
  const Eigen::Matrix3d Na = normaliser(from), Nb = normaliser(to);
  Eigen::MatrixXd A(Eigen::Index(2 * n), 9);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d a = Na * Eigen::Vector3d(from[i].x(), from[i].y(), 1.0);
    const Eigen::Vector3d b = Nb * Eigen::Vector3d(to[i].x(), to[i].y(), 1.0);
    const auto r = Eigen::Index(2 * i);
    A.row(r) << 0, 0, 0, -a.x(), -a.y(), -1, b.y() * a.x(), b.y() * a.y(), b.y();
    A.row(r + 1) << a.x(), a.y(), 1, 0, 0, 0, -b.x() * a.x(), -b.x() * a.y(), -b.x();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::VectorXd& sv = svd.singularValues();
  // Collinear points leave a second null direction: the two smallest singular values vanish.
  if (!(sv[7] > 1e-9 * sv[0])) return false;
  const Eigen::VectorXd h = svd.matrixV().col(8);
  Eigen::Matrix3d Hn;
  Hn << h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8];
  H = Nb.inverse() * Hn * Na;
  return H.allFinite();
}

/// The image corners of AprilGrid tags in Kalibr's corner ids: OpenCV's marker corners
/// (top left, top right, bottom right, bottom left of its marker image) are, on a tag that
/// Kalibr printed (turned by 180 degrees), its bottom right, bottom left, top left and top
/// right. Tags that are not on the grid, or seen twice, are left out (and noted).
inline TargetObservation aprilgrid_observation(const CalibrationTarget& target,
                                               const std::vector<std::vector<cv::Point2f>>& quads,
                                               const std::vector<int>& tag_ids,
                                               std::vector<std::string>& notes) {
  const int tags = target.rows * target.cols;
  std::vector<int> count(std::size_t(tags), 0);
  for (const int t : tag_ids)
    if (t >= 0 && t < tags) ++count[std::size_t(t)];
  TargetObservation out;
  for (std::size_t k = 0; k < tag_ids.size(); ++k) {
    const int t = tag_ids[k];
    if (t < 0 || t >= tags) {
      notes.push_back("tag " + std::to_string(t) + " is not on the " + std::to_string(target.rows) +
                      "x" + std::to_string(target.cols) + " grid: left out");
      continue;
    }
    if (count[std::size_t(t)] > 1) {
      if (count[std::size_t(t)] != -1)
        notes.push_back("tag " + std::to_string(t) + " seen " +
                        std::to_string(count[std::size_t(t)]) + " times: left out");
      count[std::size_t(t)] = -1;  // noted
      continue;
    }
    const std::array<int, 4> ids = target.tag_corner_ids(t);  // BL, BR, TR, TL
    const std::array<int, 4> from_opencv = {ids[1], ids[0], ids[3], ids[2]};
    for (std::size_t j = 0; j < 4; ++j) {
      out.ids.push_back(from_opencv[j]);
      out.corners.emplace_back(quads[k][j].x, quads[k][j].y);
    }
  }
  return out;
}

/// The offset of cv::aruco::interpolateCornersCharuco's corners from the convention of the
/// marker corners and of fishproj (pixel centres at integer coordinates): OpenCV 4.6 refines
/// them with cv::cornerSubPix as if pixel centres were at half-integers and returns them half
/// a pixel right and down of the corner (measured on rendered boards: (+0.497, +0.492) px on
/// average over 140 corners, fishproj_corners; later OpenCV versions convert around
/// cornerSubPix and are not shifted here).
inline double charuco_pixel_shift() {
#if CV_VERSION_MAJOR == 4 && CV_VERSION_MINOR <= 6
  return 0.5;
#else
  return 0.0;
#endif
}

/// ChArUco corners from the markers next to each one: a homography from the target's plane
/// through the corners of the (up to four) detected markers that touch the corner's squares,
/// evaluated at the corner; corners with fewer than two such markers are left out.
inline TargetObservation charuco_homography_corners(
    const CalibrationTarget& target, const cv::Ptr<cv::aruco::CharucoBoard>& board,
    const std::vector<std::vector<cv::Point2f>>& quads, const std::vector<int>& marker_ids) {
  TargetObservation out;
  const int cols = target.grid_cols();
  for (int id = 0; id < target.num_points(); ++id) {
    const int r = id / cols, c = id % cols;
    // The four squares around inner corner (r, c) are (c..c+1, r..r+1); markers sit in the
    // white ones.
    std::vector<Eigen::Vector2d> from, to;
    int markers = 0;
    for (std::size_t k = 0; k < marker_ids.size(); ++k) {
      const int m = marker_ids[k];
      if (m < 0 || m >= int(board->objPoints.size())) continue;
      const cv::Point3f o = board->objPoints[std::size_t(m)][0];
      const int sx = int(std::floor(o.x / target.square_size));
      const int sy = int(std::floor(o.y / target.square_size));
      if (sx < c || sx > c + 1 || sy < r || sy > r + 1) continue;
      ++markers;
      for (std::size_t j = 0; j < 4; ++j) {
        const cv::Point3f p = board->objPoints[std::size_t(m)][j];
        from.emplace_back(p.x, p.y);
        to.emplace_back(quads[k][j].x, quads[k][j].y);
      }
    }
    if (markers < 2) continue;
    Eigen::Matrix3d H;
    if (!fit_homography(from, to, H)) continue;
    const Eigen::Vector3d b = target.point(id);
    const Eigen::Vector3d q = H * Eigen::Vector3d(b.x(), b.y(), 1.0);
    out.ids.push_back(id);
    out.corners.emplace_back(q.x() / q.z(), q.y() / q.z());
  }
  return out;
}

/// The markers (or tags) a detector finds, with OpenCV's corner refinement of that name.
inline void detect_markers(const cv::Mat& gray, const CalibrationTarget& target,
                           const std::string& detector,
                           std::vector<std::vector<cv::Point2f>>& quads, std::vector<int>& ids) {
  cv::Ptr<cv::aruco::DetectorParameters> params = cv::aruco::DetectorParameters::create();
  if (target.type == TargetType::kAprilGrid) params->markerBorderBits = 2;  // Kalibr's tags
  params->cornerRefinementMethod = detector == "aruco-subpix"    ? cv::aruco::CORNER_REFINE_SUBPIX
                                   : detector == "aruco-contour" ? cv::aruco::CORNER_REFINE_CONTOUR
                                   : detector == "apriltag"      ? cv::aruco::CORNER_REFINE_APRILTAG
                                                                 : cv::aruco::CORNER_REFINE_NONE;
  quads.clear();
  ids.clear();
  cv::aruco::detectMarkers(gray, target_dictionary(target), quads, ids, params);
}

}  // namespace detail

namespace detail {

/// Markers (tags) found in an image: their corners in OpenCV's order and their ids.
struct Markers {
  std::vector<std::vector<cv::Point2f>> quads;
  std::vector<int> ids;
};

/// The checks and the detector list of detect_target, shared by detect_target_with_views.
struct DetectionRun {
  const CalibrationTarget& target;
  const TargetDetectionOptions& options;
  std::vector<std::string> order;  ///< the detectors to try, the chosen one first
  int window = 0;                  ///< the cornerSubPix half window

  DetectionRun(const cv::Mat& gray, const CalibrationTarget& t, const TargetDetectionOptions& o)
      : target(t), options(o) {
    if (gray.empty() || gray.type() != CV_8UC1)
      throw std::invalid_argument("detect_target: the image must be 8-bit grey");
    const std::vector<std::string> known = target_detectors(t.type);
    const std::string chosen = o.detector.empty() ? known.front() : o.detector;
    if (std::find(known.begin(), known.end(), chosen) == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw std::invalid_argument("detector '" + chosen + "' is not one for a " + t.type_name() +
                                  " (" + list + ")");
    }
    window = o.subpix_half_window == TargetDetectionOptions::kDefaultWindow
                 ? default_subpix_window(t.type)
                 : o.subpix_half_window;
    if (window < 0 && window != CornerOptions::kAutoWindow)
      throw std::invalid_argument("detect_target: negative cornerSubPix window");
    order.push_back(chosen);
    if (o.fallback)
      for (const auto& d : fallback_detectors(t.type))
        if (d != chosen) order.push_back(d);
    if (t.type != TargetType::kCheckerboard)
      (void)target_dictionary(t);  // an unknown dictionary is an error, not a failed image
  }

  /// The corners of the markers one detector found, refined and checked; false (with the
  /// reason recorded) when they are too few or fail the checks.
  bool accept(const cv::Mat& gray, const std::string& detector, const Markers& markers,
              TargetDetection& result, std::vector<std::string>& too_few) const {
    std::vector<std::string> notes;
    TargetObservation observation;
    if (target.type == TargetType::kAprilGrid) {
      observation = aprilgrid_observation(target, markers.quads, markers.ids, notes);
    } else if (!markers.ids.empty()) {
      const auto board = charuco_board(target);
      if (detector == "charuco") {
        std::vector<cv::Point2f> corners;
        std::vector<int> ids;
        cv::aruco::interpolateCornersCharuco(markers.quads, markers.ids, gray, board, corners, ids);
        const double shift = charuco_pixel_shift();
        for (std::size_t i = 0; i < ids.size(); ++i) {
          observation.ids.push_back(ids[i]);
          observation.corners.emplace_back(corners[i].x - shift, corners[i].y - shift);
        }
      } else {
        observation = charuco_homography_corners(target, board, markers.quads, markers.ids);
      }
    }
    if (int(observation.ids.size()) < options.min_corners) {
      too_few.push_back(detector + ": " + std::to_string(observation.ids.size()) + " corners");
      return false;
    }
    std::vector<cv::Point2f> points;
    for (const auto& c : observation.corners) points.emplace_back(float(c.x()), float(c.y()));
    if (window != 0)
      refine_target_corners(gray, target, observation.ids, window, points,
                            options.window_fraction > 0 ? options.window_fraction
                                                        : default_window_fraction(target.type));
    observation.corners.resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i)
      observation.corners[i] = Eigen::Vector2d(points[i].x, points[i].y);
    if (int(observation.ids.size()) < options.min_corners) {
      too_few.push_back(detector + ": " + std::to_string(observation.ids.size()) +
                        " corners after cornerSubPix");
      return false;
    }
    if (const std::string problem = coverage_problem(target, observation); !problem.empty()) {
      too_few.push_back(detector + ": " + problem);
      return false;
    }
    // The corners that cornerSubPix moved too far are already left out (refine_target_corners);
    // what remains must fit its grid.
    if (options.check) {
      const std::string problem = grid_problem(target, observation, options.grid_bound);
      if (!problem.empty()) {
        result.rejected.push_back(detector + ": " + problem);
        return false;
      }
    }
    result.observation = std::move(observation);
    result.detector = detector;
    result.notes = std::move(notes);
    return true;
  }

  void fail(TargetDetection& result, const std::vector<std::string>& too_few) const {
    std::string tried;
    for (const auto& d : too_few) tried += (tried.empty() ? "" : ", ") + d;
    result.failure = std::string("no ") + target.type_name() + " with " +
                     std::to_string(options.min_corners) + " or more identified corners";
    if (!tried.empty()) result.failure += " (" + tried + ")";
    for (const auto& r : result.rejected) result.failure += "; rejected " + r;
  }
};

/// detect_target for a chessboard: find_corners, the whole board or nothing.
inline TargetDetection detect_checkerboard(const cv::Mat& gray, const CalibrationTarget& target,
                                           const DetectionRun& run) {
  CornerOptions o;
  o.detector = run.order.front();
  o.subpix_half_window = run.window;
  o.fallback = run.options.fallback;
  o.check = run.options.check;
  o.max_far_moves = run.options.max_far_moves;
  o.grid_bound = run.options.grid_bound;
  const Board board{target.rows, target.cols, target.row_spacing};
  CornerDetection found = find_corners(gray, board, o);
  TargetDetection result;
  result.detector = found.detector;
  result.failure = found.failure;
  result.rejected = found.rejected;
  for (std::size_t i = 0; i < found.corners.size(); ++i) {
    result.observation.ids.push_back(int(i));
    result.observation.corners.push_back(found.corners[i]);
  }
  return result;
}

inline Markers find_markers(const cv::Mat& gray, const CalibrationTarget& target,
                            const std::string& detector) {
  Markers m;
  detect_markers(gray, target, detector, m.quads, m.ids);
  return m;
}

}  // namespace detail

/// The target's corners identified in an 8-bit grey image, or why none are usable.
/// \throws std::invalid_argument for an image that is not 8-bit grey, a detector the target
/// type does not have, a negative window, or a target whose dictionary OpenCV does not have.
inline TargetDetection detect_target(const cv::Mat& gray, const CalibrationTarget& target,
                                     const TargetDetectionOptions& options = {}) {
  const detail::DetectionRun run(gray, target, options);
  if (target.type == TargetType::kCheckerboard)
    return detail::detect_checkerboard(gray, target, run);
  TargetDetection result;
  std::vector<std::string> too_few;
  for (const auto& detector : run.order)
    if (run.accept(gray, detector, detail::find_markers(gray, target, detector), result, too_few))
      return result;
  run.fail(result, too_few);
  return result;
}

/// Perspective views for finding markers where the lens bends them too much for the detector:
/// `count` pinhole views of `fov_deg` looking `polar_deg` off the optical axis at evenly spread
/// azimuths, at the lens's own resolution on its axis (lens_pixels_per_radian), as CropCameras
/// of `model`.
template <class Camera>
std::vector<CropCamera<double>> rim_views(const Camera& model, double polar_deg, double fov_deg,
                                          int count) {
  const double ppr = lens_pixels_per_radian(model);
  const int size = int(std::ceil(2 * ppr * std::tan(0.5 * fov_deg * M_PI / 180)));
  const double polar = polar_deg * M_PI / 180;
  std::vector<CropCamera<double>> views;
  for (int i = 0; i < count; ++i) {
    const double azimuth = 2 * M_PI * (i + 0.5) / count;
    CropCamera<double> view;
    view.camera = AnyCamera<double>(
        Pinhole<double>(Eigen::Vector4d(ppr, ppr, 0.5 * (size - 1), 0.5 * (size - 1))));
    view.width = view.height = size;
    view.R_crop_cam = look_at(Eigen::Vector3d(
        std::sin(polar) * std::cos(azimuth), std::sin(polar) * std::sin(azimuth), std::cos(polar)));
    views.push_back(view);
  }
  return views;
}

/// Where the views of rim_views look: the ring and the views' width for a lens that sees
/// `field_deg` off its axis (half its field of view), and their count.
struct RimViewOptions {
  double fov_deg = 60;
  int count = 8;
  /// The views' centres this far inside the field (degrees).
  double inset_deg = 25;
};

/// detect_target with a camera model of the lens (a first calibration): the markers are also
/// searched in perspective views towards the rim (rim_views, where a fisheye bends them most),
/// their corners mapped back into the image through the views and `model`; a marker the image
/// itself shows is taken from there, one only the views show from the view where it is nearest
/// the centre. The corners are then refined in the image and checked as detect_target does, so
/// that an error of `model` moves them by no more than the refinement corrects. A chessboard is
/// found as by detect_target (whole boards, no model needed). `field_deg`: the lens's half
/// field of view.
template <class Camera>
TargetDetection detect_target_with_views(const cv::Mat& gray, const CalibrationTarget& target,
                                         const Camera& model, double field_deg,
                                         const TargetDetectionOptions& options = {},
                                         const RimViewOptions& rim = {}) {
  const detail::DetectionRun run(gray, target, options);
  if (target.type == TargetType::kCheckerboard)
    return detail::detect_checkerboard(gray, target, run);
  const std::vector<CropCamera<double>> views =
      rim_views(model, field_deg - rim.inset_deg, rim.fov_deg, rim.count);
  std::vector<cv::Mat> view_images;
  for (const auto& view : views) {
    const WarpMap map = make_warp_map(view, model, Eigen::Vector2i(gray.cols, gray.rows));
    cv::Mat image;
    cv::remap(gray, image, interop::to_cv_map_32fc2(map), cv::Mat(), cv::INTER_LINEAR,
              cv::BORDER_CONSTANT, cv::Scalar(0));
    view_images.push_back(image);
  }
  TargetDetection result;
  std::vector<std::string> too_few;
  for (const auto& detector : run.order) {
    detail::Markers markers = detail::find_markers(gray, target, detector);
    // Markers only the views show: from the view where the marker is nearest the centre.
    struct Candidate {
      std::vector<cv::Point2f> quad;
      double distance;
    };
    std::vector<std::pair<int, Candidate>> extra;
    for (std::size_t v = 0; v < views.size(); ++v) {
      const detail::Markers found = detail::find_markers(view_images[v], target, detector);
      const Eigen::Vector2d centre(0.5 * (views[v].width - 1), 0.5 * (views[v].height - 1));
      for (std::size_t k = 0; k < found.ids.size(); ++k) {
        if (std::find(markers.ids.begin(), markers.ids.end(), found.ids[k]) != markers.ids.end())
          continue;
        Candidate c{{}, 0};
        Eigen::Vector2d mean = Eigen::Vector2d::Zero();
        for (const auto& q : found.quads[k]) {
          const auto uv = view_point_to_input(views[v], model, Eigen::Vector2d(q.x, q.y));
          if (!uv) break;
          c.quad.emplace_back(float(uv->x()), float(uv->y()));
          mean += Eigen::Vector2d(q.x, q.y) / 4;
        }
        if (c.quad.size() != 4) continue;
        c.distance = (mean - centre).norm();
        auto it = std::find_if(extra.begin(), extra.end(),
                               [&](const auto& e) { return e.first == found.ids[k]; });
        if (it == extra.end())
          extra.emplace_back(found.ids[k], c);
        else if (c.distance < it->second.distance)
          it->second = c;
      }
    }
    for (auto& [id, c] : extra) {
      markers.ids.push_back(id);
      markers.quads.push_back(std::move(c.quad));
    }
    if (run.accept(gray, detector, markers, result, too_few)) return result;
  }
  run.fail(result, too_few);
  return result;
}

// ---------------------------------------------------------------------------------------------
// Rendering with known truth.

/// The grey levels of a target's print (TargetTexture), as RenderOptions has them.
struct TargetTexture {
  CalibrationTarget target;
  double black = 25, white = 225;
  /// Per marker (tag), its bits in OpenCV's marker image (row by row from the top left, 1 =
  /// white) and their count per side.
  std::vector<cv::Mat> bits;
  int marker_bits = 0;

  TargetTexture(const CalibrationTarget& t, const RenderOptions& o)
      : target(t), black(o.black), white(o.white) {
    if (t.type == TargetType::kCheckerboard) return;
    const cv::Ptr<cv::aruco::Dictionary> d = target_dictionary(t);
    marker_bits = d->markerSize;
    const int markers = t.type == TargetType::kAprilGrid ? t.rows * t.cols : (t.rows * t.cols) / 2;
    for (int m = 0; m < markers; ++m)
      bits.push_back(
          cv::aruco::Dictionary::getBitsFromByteList(d->bytesList.rowRange(m, m + 1), marker_bits));
  }

  /// The level at (x, y) of the target's plane (metres), negative beyond the sheet.
  double operator()(double x, double y) const {
    switch (target.type) {
      case TargetType::kAprilGrid:
        return aprilgrid(x, y);
      case TargetType::kCharuco:
        return charuco(x, y);
      case TargetType::kCheckerboard:
        break;
    }
    return checkerboard(x, y);
  }

 private:
  double bit(int marker, int row, int col) const {
    return bits[std::size_t(marker)].at<std::uint8_t>(row, col) != 0 ? white : black;
  }

  double checkerboard(double x, double y) const {
    const double sx = target.col_spacing, sy = target.row_spacing;
    if (x < -2 * sx || x >= (target.cols + 1) * sx || y < -2 * sy || y >= (target.rows + 1) * sy)
      return -1;
    const int i = int(std::floor(x / sx)), j = int(std::floor(y / sy));
    if (i < -1 || i > target.cols - 1 || j < -1 || j > target.rows - 1) return white;
    return ((i + j) & 1) == 0 ? black : white;
  }

  /// Kalibr's print (kalibr_create_target_pdf): y up, tag t at column t % cols and row
  /// t / cols from the bottom left, a 2-bit black border, its data bits turned by 180 degrees
  /// from OpenCV's marker image, a black square of the gap's size at each tag corner, a white
  /// margin of half a tag around.
  double aprilgrid(double x, double y) const {
    const double s = target.tag_size, g = target.tag_spacing * s, pitch = s + g;
    const double margin = 0.5 * s;
    if (x < -g - margin || y < -g - margin || x >= target.cols * pitch + margin ||
        y >= target.rows * pitch + margin)
      return -1;
    // Column kx: the gap [kx pitch - g, kx pitch), then tag kx [kx pitch, kx pitch + s).
    const double fx = x + g, fy = y + g;
    const int kx = int(std::floor(fx / pitch)), ky = int(std::floor(fy / pitch));
    const double lx = fx - kx * pitch - g, ly = fy - ky * pitch - g;  // < 0: in the gap
    const bool gap_x = lx < 0, gap_y = ly < 0;
    if (gap_x && gap_y)  // a corner square, where four tags (or the grid's edge) meet
      return kx >= 0 && kx <= target.cols && ky >= 0 && ky <= target.rows ? black : white;
    if (gap_x || gap_y || kx < 0 || ky < 0 || kx >= target.cols || ky >= target.rows) return white;
    const int n = marker_bits, cells = n + 4;
    const int col = std::min(cells - 1, int(lx / s * cells));
    const int row = std::min(cells - 1, int((s - ly) / s * cells));  // from the top, as printed
    if (row < 2 || col < 2 || row >= n + 2 || col >= n + 2) return black;
    return bit(ky * target.cols + kx, n - 1 - (row - 2), n - 1 - (col - 2));
  }

  /// OpenCV's CharucoBoard: y down, square (i, j) black where i + j is even, marker k in the
  /// k-th white square row by row from the top left, centred, a 1-bit border, a white margin
  /// of half a square around.
  double charuco(double x, double y) const {
    const double sq = target.square_size;
    if (x < -0.5 * sq || y < -0.5 * sq || x >= (target.cols + 0.5) * sq ||
        y >= (target.rows + 0.5) * sq)
      return -1;
    const int i = int(std::floor(x / sq)), j = int(std::floor(y / sq));
    if (i < 0 || j < 0 || i >= target.cols || j >= target.rows) return white;
    if (((i + j) & 1) == 0) return black;
    const int marker = (j * target.cols + i) / 2;
    const double m = 0.5 * (sq - target.marker_size);
    const double lx = x - i * sq - m, ly = y - j * sq - m;
    if (lx < 0 || ly < 0 || lx >= target.marker_size || ly >= target.marker_size) return white;
    const int n = marker_bits, cells = n + 2;
    const int col = std::min(cells - 1, int(lx / target.marker_size * cells));
    const int row = std::min(cells - 1, int(ly / target.marker_size * cells));
    if (row < 1 || col < 1 || row > n || col > n) return black;
    return bit(marker, row - 1, col - 1);
  }
};

/// The rotation from the pose sampler's frame (the camera looks at the side of the plane its z
/// points away from: x right, y down in view) to the target's: Kalibr's AprilGrid has y up
/// and z towards the viewer, a 180 degree turn about x.
inline Eigen::Matrix3d target_from_view_frame(const CalibrationTarget& target) {
  return target.type == TargetType::kAprilGrid
             ? Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix()
             : Eigen::Matrix3d::Identity();
}

/// Poses T_cam_target drawn as random_planar_poses draws them, for the target's corners (the
/// outline that must be seen too, PoseSampling::outline_squares, only for a checkerboard).
template <class Camera>
std::vector<Eigen::Isometry3d> random_target_poses(const Camera& camera, int width, int height,
                                                   const CalibrationTarget& target,
                                                   const PoseSampling& sampling) {
  const Eigen::Matrix3d F = target_from_view_frame(target);
  PlanarShape shape;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e30), hi = -lo;
  for (const auto& p : target.points()) {
    shape.points.push_back(F * p);
    lo = lo.cwiseMin(F * p);
    hi = hi.cwiseMax(F * p);
  }
  if (target.type == TargetType::kCheckerboard) {
    const Board board{target.rows, target.cols, target.row_spacing};
    shape.outline = board.outline(sampling.outline_squares);
  }
  shape.centre = 0.5 * (lo + hi);
  shape.diagonal = (hi - lo).norm() + 2 * target.pitch();
  std::vector<Eigen::Isometry3d> poses =
      random_planar_poses(camera, width, height, shape, sampling);
  for (auto& T : poses) T.linear() = T.linear() * F;  // F is its own inverse
  return poses;
}

/// An 8-bit grey image of the target seen from T_cam_target.
template <class Camera>
cv::Mat render_target(const Camera& camera, int width, int height, const CalibrationTarget& target,
                      const Eigen::Isometry3d& T_cam_target, const RenderOptions& options) {
  return render_texture(camera, width, height, TargetTexture(target, options), T_cam_target,
                        options);
}

/// Where each of the target's corners is in the image (the truth of a rendering): the
/// corners that project validly, at most max_angle_deg off the axis and inside the image.
template <class Camera>
TargetObservation project_target(const Camera& camera, int width, int height,
                                 const CalibrationTarget& target,
                                 const Eigen::Isometry3d& T_cam_target, double max_angle_deg) {
  TargetObservation out;
  const double cos_max = std::cos(max_angle_deg * M_PI / 180.0);
  for (int id = 0; id < target.num_points(); ++id) {
    const Eigen::Vector3d p = T_cam_target * target.point(id);
    Eigen::Vector2d uv;
    if (!camera.project(p, uv) || p.normalized().z() < cos_max) continue;
    if (uv.x() < -0.5 || uv.y() < -0.5 || uv.x() > width - 0.5 || uv.y() > height - 0.5) continue;
    out.ids.push_back(id);
    out.corners.push_back(uv);
  }
  return out;
}

}  // namespace fishproj::examples
