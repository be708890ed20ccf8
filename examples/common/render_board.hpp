// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Synthetic calibration data through any fishproj camera: chessboard poses spread over the
/// field of view (strongly oblique ones near its edge included), the board's inner corners
/// projected with optional Gaussian noise, rendered chessboard images, and the corner
/// detection that fishproj_calibrate and the tests run on such images.
///
/// Rendering: image points are unprojected to rays, each ray is intersected with the board's
/// plane and the board's texture is evaluated analytically at the hit point (squares, a white
/// margin one square wide, a grey background). Pixels where the texture changes are averaged
/// over s x s sub-pixel samples (anti-aliasing), then the image is blurred and grey-level
/// noise added. Pixels whose
/// ray is more than max_angle off the optical axis are black, like the outside of a fisheye's
/// image circle. Pixel centres are at integer coordinates (OpenCV's convention), sub-pixel
/// sample k of s at offset (k + 0.5) / s - 0.5. Every random number comes from a seeded
/// std::mt19937.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fishproj/calib/target.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace fishproj::examples {

/// A chessboard of rows x cols inner corners (OpenCV's pattern size is (cols, rows)), squares
/// of `square` metres. Corner (r, c) is at (c * square, r * square, 0) in the board frame.
struct Board {
  int rows = 6;
  int cols = 9;
  double square = 0.04;

  /// The inner corners row by row (the order of cv::findChessboardCornersSB's output).
  std::vector<Eigen::Vector3d> points() const {
    std::vector<Eigen::Vector3d> p;
    p.reserve(std::size_t(rows) * std::size_t(cols));
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) p.emplace_back(c * square, r * square, 0.0);
    return p;
  }
  /// The board's outline, `margin` squares outside the outermost inner corners, sampled with
  /// `per_side` points per side.
  std::vector<Eigen::Vector3d> outline(double margin, int per_side = 16) const {
    const double x0 = -margin * square, x1 = (cols - 1 + margin) * square;
    const double y0 = -margin * square, y1 = (rows - 1 + margin) * square;
    std::vector<Eigen::Vector3d> p;
    for (int i = 0; i < per_side; ++i) {
      const double a = double(i) / per_side;
      p.emplace_back(x0 + a * (x1 - x0), y0, 0.0);
      p.emplace_back(x1, y0 + a * (y1 - y0), 0.0);
      p.emplace_back(x1 - a * (x1 - x0), y1, 0.0);
      p.emplace_back(x0, y1 - a * (y1 - y0), 0.0);
    }
    return p;
  }
  Eigen::Vector3d centre() const {
    return Eigen::Vector3d(0.5 * (cols - 1) * square, 0.5 * (rows - 1) * square, 0.0);
  }
  double diagonal() const { return std::hypot(cols + 1, rows + 1) * square; }
};

/// How board poses are drawn.
struct PoseSampling {
  int num_views = 20;
  /// Largest angle (degrees) off the optical axis of any corner: the lens's half field of view.
  double max_angle_deg = 90.0;
  /// Share of views placed near the edge of the field of view and strongly tilted.
  double oblique_share = 0.35;
  /// Corners (and the outline, see below) must lie this many pixels inside the image.
  double margin_px = 4.0;
  /// When > 0, the board's outline this many squares outside the corners must be visible too
  /// (for rendering: the detector needs the outer squares and a white margin).
  double outline_squares = 0.0;
  /// Range of the angle (degrees) the board subtends, which sets its distance.
  double min_size_deg = 30.0;
  double max_size_deg = 70.0;
  std::uint32_t seed = 1;
  /// Share of views of which only part is seen (for targets whose corners are identified one
  /// by one): the board's centre is drawn near or beyond the edge of what the image sees (up
  /// to 10 degrees past max_angle_deg), the board is larger (partial_size_scale), and the view
  /// is kept when between partial_min_share and partial_max_share of its points are visible
  /// and one of those is at least partial_min_angle_deg off the axis. Drawn after the whole
  /// views' draws, so that the whole views are the same with and without partial ones.
  double partial_share = 0.0;
  double partial_min_share = 0.2;
  double partial_max_share = 0.8;
  double partial_min_angle_deg = 80.0;
  double partial_size_scale = 1.3;
};

/// Board poses T_cam_board (p_cam = T * p_board) with every corner validly projected inside the
/// image, at most max_angle_deg off the axis and seen at most 80 degrees off the board's
/// normal. \throws std::runtime_error when no such pose is found for a view.
template <class Camera>
std::vector<Eigen::Isometry3d> random_board_poses(const Camera& camera, int width, int height,
                                                  const Board& board, const PoseSampling& s);

/// What the pose sampling needs to know of a planar target: its points (corners), the outline
/// that must be visible too (PoseSampling::outline_squares; may be empty), its centre and the
/// length of its diagonal (metres).
struct PlanarShape {
  std::vector<Eigen::Vector3d> points, outline;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double diagonal = 0;
};

/// random_board_poses for any planar shape; with PoseSampling::partial_share > 0 the partial
/// views follow the whole ones. \throws std::runtime_error when no pose is found for a view.
template <class Camera>
std::vector<Eigen::Isometry3d> random_planar_poses(const Camera& camera, int width, int height,
                                                   const PlanarShape& shape, const PoseSampling& s);

/// The board's corners seen from pose T_cam_board, with N(0, noise_px^2) added to each
/// coordinate. \throws std::runtime_error when a corner does not project validly.
template <class Camera>
std::vector<Eigen::Vector2d> project_corners(const Camera& camera, const Board& board,
                                             const Eigen::Isometry3d& T_cam_board, double noise_px,
                                             std::mt19937& rng);

struct RenderOptions {
  int supersample = 4;           ///< s x s samples per pixel where the texture changes
  double blur_sigma = 0.5;       ///< Gaussian blur after sampling (pixels; 0: none)
  double noise_sigma = 0.5;      ///< grey-level noise after blurring (0..255 scale; 0: none)
  double max_angle_deg = 180.0;  ///< rays further off the axis are black
  double black = 25, white = 225, background = 120;
  std::uint32_t seed = 1;
};

/// An 8-bit grey image of the board seen from T_cam_board.
template <class Camera>
cv::Mat render_board(const Camera& camera, int width, int height, const Board& board,
                     const Eigen::Isometry3d& T_cam_board, const RenderOptions& options);

/// An 8-bit grey image of a planar texture seen from T_cam_plane: `texture(x, y)` is the grey
/// level at the point (x, y, 0) of the plane (metres), or a negative number where the sheet
/// ends (the background shows there). The texture must be piecewise constant (the
/// supersampling looks for its edges).
template <class Camera, class Texture>
cv::Mat render_texture(const Camera& camera, int width, int height, const Texture& texture,
                       const Eigen::Isometry3d& T_cam_plane, const RenderOptions& options);

/// How the chessboard's inner corners are found in an image. The default is the most accurate
/// of the options measured by fishproj_corners (the README's corner table): SB with
/// cv::CALIB_CB_ACCURACY, refined by cv::cornerSubPix in a window sized per corner. A fixed
/// window moves corners of a strongly curved board away from where they are: a small one
/// under blur, a large one where the squares are small and their edges curved.
struct CornerOptions {
  /// "sb-accuracy": cv::findChessboardCornersSB with CALIB_CB_ACCURACY; "sb": SB without flags;
  /// "sb-exhaustive": SB with CALIB_CB_EXHAUSTIVE | CALIB_CB_ACCURACY; "classic":
  /// cv::findChessboardCorners (adaptive threshold, normalised image).
  std::string detector = "sb-accuracy";
  /// cv::cornerSubPix in a (2 h + 1)^2 window after detection; 0: none; kAutoWindow: per
  /// corner, see refine_corners.
  static constexpr int kAutoWindow = -1;
  int subpix_half_window = kAutoWindow;
  /// When the detector misses the board, the other detectors are tried (SB variants first,
  /// with the same refinement): they find boards in different images.
  bool fallback = true;
  /// Corners that fail the checks count as not found (and the next detector is tried): more
  /// than max_far_moves corners that cornerSubPix moved by more than a third of their window
  /// (the detector put them off the saddle), or a corner off the position its grid neighbours
  /// give it by more than grid_bound of the square (fishproj::check_grid).
  bool check = true;
  int max_far_moves = 2;
  double grid_bound = kGridCheckBound;
};

/// The names CornerOptions::detector takes.
inline std::vector<std::string> corner_detectors() {
  return {"sb-accuracy", "sb", "sb-exhaustive", "classic"};
}

/// What find_corners found: the corners, or why there are none.
struct CornerDetection {
  std::vector<Eigen::Vector2d> corners;  ///< row by row; empty when the board was not found
  std::string detector;                  ///< the detector that found them
  std::string failure;                   ///< when empty: why, in words
  /// Detectors whose corners failed the checks (CornerOptions::check), each with the reason.
  std::vector<std::string> rejected;
};

namespace detail {

inline cv::TermCriteria subpix_criteria() {
  return cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4);
}

}  // namespace detail

/// What a corner refinement did: how many corners it refined, how many it could not (window
/// under 3 px), how many it moved by more than it may (see refine_target_corners) and the
/// largest such move.
struct RefineStats {
  int refined = 0;
  int skipped = 0;
  int moved_far = 0;
  double max_far_move_px = 0;
};

/// cv::cornerSubPix on the corners `found` of a target (found[i] is the corner with id ids[i],
/// see fishproj::CalibrationTarget) with half window `half_window` (> 0), or for
/// CornerOptions::kAutoWindow a window per corner: the largest half window up to 5 px within
/// `fraction` of the target's clean radius (CalibrationTarget::clean_radius: the part of the
/// target around a corner that shows nothing but its X junction) in pixels, measured from the
/// corner's nearest identified grid neighbours, so that the window holds one saddle of
/// straight-enough edges.
///
/// A move is too far when it exceeds a third of the half window on a chessboard (whose
/// detectors put corners within a tenth of a pixel: a larger move is the refinement leaving
/// the corner), the whole half window on a target whose corners come from marker outlines
/// (those are a few pixels off, measured: fishproj_corners). Chessboard corners that would move
/// too far, or whose window is under 3 px, stay where the detector put them; the corners of a
/// target with identified corners are left out then (`ids` and `found` lose them), as they
/// are left out when their window is under 3 px with CornerOptions::kAutoWindow.
inline RefineStats refine_target_corners(const cv::Mat& gray, const CalibrationTarget& target,
                                         std::vector<int>& ids, int half_window,
                                         std::vector<cv::Point2f>& found, double fraction = 0.25) {
  RefineStats stats;
  const bool drop = target.identifies_corners();
  const double far_share = drop ? 1.0 : 1.0 / 3.0;
  const std::vector<cv::Point2f> detected = found;
  std::vector<bool> keep(found.size(), true);
  auto far = [&](std::size_t i, double h) {
    const cv::Point2f moved = found[i] - detected[i];
    const double d = std::hypot(double(moved.x), double(moved.y));
    if (d <= far_share * h) return false;
    ++stats.moved_far;
    stats.max_far_move_px = std::max(stats.max_far_move_px, d);
    return true;
  };
  if (half_window > 0) {
    cv::cornerSubPix(gray, found, cv::Size(half_window, half_window), cv::Size(-1, -1),
                     detail::subpix_criteria());
    stats.refined = int(found.size());
    for (std::size_t i = 0; i < found.size(); ++i)
      if (far(i, half_window) && drop) keep[i] = false;
  } else {
    const int rows = target.grid_rows(), cols = target.grid_cols();
    std::vector<int> index(std::size_t(target.num_points()), -1);
    for (std::size_t i = 0; i < ids.size(); ++i) index[std::size_t(ids[i])] = int(i);
    const double clean = fraction * target.clean_radius();
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const int r = ids[i] / cols, c = ids[i] % cols;
      double scale = 1e30;  // pixels per metre towards the nearest neighbour in the image
      auto neighbour = [&](int rr, int cc) {
        if (rr < 0 || cc < 0 || rr >= rows || cc >= cols) return;
        const int j = index[std::size_t(rr * cols + cc)];
        if (j < 0) return;
        const cv::Point2f d = detected[std::size_t(j)] - detected[i];
        const double metres = (target.point(rr * cols + cc) - target.point(ids[i])).norm();
        scale = std::min(scale, std::hypot(double(d.x), double(d.y)) / metres);
      };
      neighbour(r - 1, c), neighbour(r + 1, c), neighbour(r, c - 1), neighbour(r, c + 1);
      const int h = std::min(5, int(clean * scale));
      if (h < 3) {
        ++stats.skipped;
        if (drop) keep[i] = false;
        continue;
      }
      std::vector<cv::Point2f> one{detected[i]};
      cv::cornerSubPix(gray, one, cv::Size(h, h), cv::Size(-1, -1), detail::subpix_criteria());
      found[i] = one[0];
      ++stats.refined;
      if (far(i, h)) {
        if (drop) keep[i] = false;
        found[i] = detected[i];
      }
    }
  }
  if (drop) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < found.size(); ++i)
      if (keep[i]) ids[n] = ids[i], found[n++] = found[i];
    ids.resize(n);
    found.resize(n);
  }
  return stats;
}

/// refine_target_corners for a whole chessboard `found` (row by row, board.cols per row).
inline RefineStats refine_corners(const cv::Mat& gray, const Board& board, int half_window,
                                  std::vector<cv::Point2f>& found) {
  std::vector<int> ids(found.size());
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = int(i);
  return refine_target_corners(
      gray, CalibrationTarget::checkerboard(board.rows, board.cols, board.square), ids, half_window,
      found);
}

namespace detail {

/// Why corners found on a target fail the checks of CornerOptions (an empty string when they
/// pass): too many corners the refinement moved far, or a corner off its grid.
inline std::string refine_problem(const RefineStats& stats, const CornerOptions& options) {
  if (stats.moved_far <= options.max_far_moves) return {};
  char s[160];
  std::snprintf(s, sizeof s,
                "cornerSubPix moved %d corners by more than a third of their window (up to %.1f "
                "px): the detector put them off the corner",
                stats.moved_far, stats.max_far_move_px);
  return s;
}

inline std::string grid_problem(const CalibrationTarget& target,
                                const TargetObservation& observation, double bound) {
  const GridCheck check = check_grid(target, observation, bound);
  if (check.ok()) return {};
  return std::to_string(check.bad) + " of " + std::to_string(check.checked) +
         " corners off their grid: " + check.message;
}

inline std::string corner_problem(const Board& board, const std::vector<cv::Point2f>& found,
                                  const RefineStats& stats, const CornerOptions& options) {
  if (std::string problem = refine_problem(stats, options); !problem.empty()) return problem;
  TargetObservation observation;
  for (std::size_t i = 0; i < found.size(); ++i) {
    observation.ids.push_back(int(i));
    observation.corners.emplace_back(found[i].x, found[i].y);
  }
  return grid_problem(CalibrationTarget::checkerboard(board.rows, board.cols, board.square),
                      observation, options.grid_bound);
}

inline bool run_corner_detector(const cv::Mat& gray, const Board& board,
                                const std::string& detector, std::vector<cv::Point2f>& found) {
  const cv::Size pattern(board.cols, board.rows);
  if (detector == "classic")
    return cv::findChessboardCorners(gray, pattern, found,
                                     cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
  const int flags = detector == "sb"              ? 0
                    : detector == "sb-accuracy"   ? cv::CALIB_CB_ACCURACY
                    : detector == "sb-exhaustive" ? cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY
                                                  : -1;
  if (flags < 0) throw std::invalid_argument("unknown corner detector '" + detector + "'");
  return cv::findChessboardCornersSB(gray, pattern, found, flags);
}

}  // namespace detail

/// The board's inner corners in an 8-bit grey image, row by row (the order of Board::points()
/// up to the 180 degree turn that the board's symmetry allows), with the detector that found
/// them, or the reason none was found. \throws std::invalid_argument for an unknown detector,
/// a negative window or an image that is not 8-bit grey.
inline CornerDetection find_corners(const cv::Mat& gray, const Board& board,
                                    const CornerOptions& options = {}) {
  if (gray.empty() || gray.type() != CV_8UC1)
    throw std::invalid_argument("find_corners: the image must be 8-bit grey");
  if (options.subpix_half_window < 0 && options.subpix_half_window != CornerOptions::kAutoWindow)
    throw std::invalid_argument("find_corners: negative cornerSubPix window");
  std::vector<std::string> order{options.detector};
  if (options.fallback)
    for (const auto& d : {"sb-accuracy", "sb-exhaustive", "sb", "classic"})
      if (d != options.detector) order.emplace_back(d);
  CornerDetection result;
  std::vector<cv::Point2f> found;
  for (const auto& detector : order) {
    if (!detail::run_corner_detector(gray, board, detector, found)) continue;
    RefineStats stats;
    if (options.subpix_half_window != 0)
      stats = refine_corners(gray, board, options.subpix_half_window, found);
    if (options.check) {
      const std::string problem = detail::corner_problem(board, found, stats, options);
      if (!problem.empty()) {
        result.rejected.push_back(detector + ": " + problem);
        continue;
      }
    }
    for (const auto& p : found) result.corners.emplace_back(p.x, p.y);
    result.detector = detector;
    return result;
  }
  std::string tried;
  for (const auto& d : order) tried += (tried.empty() ? "" : ", ") + d;
  double lo = 0, hi = 0;
  cv::minMaxLoc(gray, &lo, &hi);
  result.failure = "no complete " + std::to_string(board.rows) + "x" + std::to_string(board.cols) +
                   " board found (tried " + tried + ")";
  for (const auto& r : result.rejected) result.failure += "; rejected " + r;
  if (hi - lo < 60)
    result.failure +=
        "; grey levels span only " + std::to_string(int(hi - lo)) + " of 255: too little contrast";
  return result;
}

/// find_corners' corners alone: empty when the board was not found.
inline std::vector<Eigen::Vector2d> detect_corners(const cv::Mat& gray, const Board& board,
                                                   const CornerOptions& options = {}) {
  return find_corners(gray, board, options).corners;
}

// ---------------------------------------------------------------------------------------------

namespace detail {

/// True when every point projects validly, lies margin_px inside the image, at most max_angle
/// off the axis and at most 80 degrees off the board normal `normal`.
template <class Camera>
bool all_visible(const Camera& camera, int width, int height, const Eigen::Isometry3d& T,
                 const std::vector<Eigen::Vector3d>& points, double max_angle, double margin_px) {
  const Eigen::Vector3d normal = T.linear().col(2);
  const double cos_grazing = std::cos(80.0 * M_PI / 180.0);
  for (const auto& p : points) {
    const Eigen::Vector3d q = T * p;
    Eigen::Vector2d uv;
    if (!camera.project(q, uv)) return false;
    if (uv.x() < margin_px || uv.y() < margin_px || uv.x() > width - 1 - margin_px ||
        uv.y() > height - 1 - margin_px)
      return false;
    const Eigen::Vector3d d = q.normalized();
    if (std::acos(std::clamp(d.z(), -1.0, 1.0)) > max_angle) return false;
    if (std::abs(d.dot(normal)) < cos_grazing) return false;
  }
  return true;
}

}  // namespace detail

namespace detail {

/// The number of `points` that project validly, lie margin_px inside the image, at most
/// max_angle off the axis and at most 80 degrees off the plane's normal, and the largest angle
/// off the axis among them.
template <class Camera>
int count_visible(const Camera& camera, int width, int height, const Eigen::Isometry3d& T,
                  const std::vector<Eigen::Vector3d>& points, double max_angle, double margin_px,
                  double* widest = nullptr) {
  const Eigen::Vector3d normal = T.linear().col(2);
  const double cos_grazing = std::cos(80.0 * M_PI / 180.0);
  int visible = 0;
  for (const auto& p : points) {
    const Eigen::Vector3d q = T * p;
    Eigen::Vector2d uv;
    if (!camera.project(q, uv)) continue;
    if (uv.x() < margin_px || uv.y() < margin_px || uv.x() > width - 1 - margin_px ||
        uv.y() > height - 1 - margin_px)
      continue;
    const Eigen::Vector3d d = q.normalized();
    const double angle = std::acos(std::clamp(d.z(), -1.0, 1.0));
    if (angle > max_angle || std::abs(d.dot(normal)) < cos_grazing) continue;
    ++visible;
    if (widest) *widest = std::max(*widest, angle);
  }
  return visible;
}

/// A rotation that faces the viewing direction `dir` (plane z along it), rolled by `roll` about
/// it, then tilted by `tilt` about an axis at `tilt_axis_angle`, perpendicular to it.
inline Eigen::Matrix3d facing(const Eigen::Vector3d& dir, double tilt, double tilt_axis_angle,
                              double roll) {
  const Eigen::Vector3d any =
      std::abs(dir.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d bx = any.cross(dir).normalized();
  Eigen::Matrix3d face;
  face << bx, dir.cross(bx), dir;
  const Eigen::Vector3d tilt_axis =
      std::cos(tilt_axis_angle) * face.col(0) + std::sin(tilt_axis_angle) * face.col(1);
  return Eigen::AngleAxisd(tilt, tilt_axis).toRotationMatrix() * face *
         Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

}  // namespace detail

template <class Camera>
std::vector<Eigen::Isometry3d> random_board_poses(const Camera& camera, int width, int height,
                                                  const Board& board, const PoseSampling& s) {
  return random_planar_poses(camera, width, height,
                             PlanarShape{board.points(), board.outline(s.outline_squares),
                                         board.centre(), board.diagonal()},
                             s);
}

template <class Camera>
std::vector<Eigen::Isometry3d> random_planar_poses(const Camera& camera, int width, int height,
                                                   const PlanarShape& shape,
                                                   const PoseSampling& s) {
  std::mt19937 rng(s.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double max_angle = s.max_angle_deg * M_PI / 180.0;
  // The largest angle off the axis seen anywhere on the image border (the sensor may cut the
  // lens's image circle), at most max_angle.
  double reach = 0;
  for (int i = 0; i <= 256; ++i) {
    const double a = i / 256.0;
    const Eigen::Vector2d border[4] = {{a * (width - 1), 0.0},
                                       {a * (width - 1), height - 1.0},
                                       {0.0, a * (height - 1)},
                                       {width - 1.0, a * (height - 1)}};
    for (const auto& uv : border) {
      Eigen::Vector3d ray;
      if (camera.unproject(uv, ray))
        reach = std::max(reach, std::acos(std::clamp(ray.z(), -1.0, 1.0)));
    }
  }
  reach = std::min(reach, max_angle);
  const auto& corners = shape.points;
  const auto& outline = shape.outline;
  const int num_partial = int(std::lround(s.partial_share * s.num_views));
  const int num_whole = s.num_views - num_partial;
  const int num_oblique = int(std::lround(s.oblique_share * num_whole));
  std::vector<Eigen::Isometry3d> poses;
  for (int view = 0; view < num_whole; ++view) {
    // Spread the oblique views through the sequence rather than bunching them at its end.
    const bool oblique = (view * num_oblique) / num_whole != ((view + 1) * num_oblique) / num_whole;
    bool found = false;
    for (int attempt = 0; attempt < 20000 && !found; ++attempt) {
      // The board's centre: through a random pixel, near the edge of what the image sees for an
      // oblique view, in its inner part otherwise.
      Eigen::Vector3d dir;
      // One draw a statement: the order of a function's arguments is the compiler's, and the
      // poses must be the same whichever compiled them (v is drawn first, u second).
      const double v_draw = unit(rng);
      const double u_draw = unit(rng);
      const Eigen::Vector2d centre_uv(u_draw * (width - 1), v_draw * (height - 1));
      if (!camera.unproject(centre_uv, dir)) continue;
      const double theta = std::acos(std::clamp(dir.z(), -1.0, 1.0));
      if (oblique ? theta < 0.7 * reach : theta > 0.6 * reach) continue;
      // Oblique boards are smaller, so that they fit between the centre and the edge.
      const double shrink = oblique ? 0.6 : 1.0;
      const double size =
          shrink * (s.min_size_deg + (s.max_size_deg - s.min_size_deg) * unit(rng)) * M_PI / 180.0;
      const double distance = shape.diagonal / (2.0 * std::tan(0.5 * size));
      // Facing the camera (board z along the viewing ray), rolled, then tilted about an axis
      // perpendicular to the ray.
      const double tilt = (oblique ? 35.0 + 30.0 * unit(rng) : 30.0 * unit(rng)) * M_PI / 180.0;
      const double tilt_axis_angle = 2.0 * M_PI * unit(rng);
      const double roll = 2.0 * M_PI * unit(rng);
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = detail::facing(dir, tilt, tilt_axis_angle, roll);
      T.translation() = distance * dir - T.linear() * shape.centre;
      found = detail::all_visible(camera, width, height, T, corners, max_angle, s.margin_px) &&
              (s.outline_squares <= 0.0 || outline.empty() ||
               detail::all_visible(camera, width, height, T, outline, max_angle, s.margin_px));
      if (found) poses.push_back(T);
    }
    if (!found) throw std::runtime_error("random_board_poses: no visible pose found");
  }
  // Partial views: the centre near the edge of what the image sees, or past the lens's rim.
  const double min_angle = s.partial_min_angle_deg * M_PI / 180.0;
  const double theta_max = max_angle + 10.0 * M_PI / 180.0;
  for (int view = 0; view < num_partial; ++view) {
    bool found = false;
    for (int attempt = 0; attempt < 20000 && !found; ++attempt) {
      const double theta = 0.8 * reach + (theta_max - 0.8 * reach) * unit(rng);
      const double phi = 2.0 * M_PI * unit(rng);
      const Eigen::Vector3d dir(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                                std::cos(theta));
      const double size = std::min(
          2.6, s.partial_size_scale *
                   (s.min_size_deg + (s.max_size_deg - s.min_size_deg) * unit(rng)) * M_PI / 180.0);
      const double distance = shape.diagonal / (2.0 * std::tan(0.5 * size));
      const double tilt = 50.0 * unit(rng) * M_PI / 180.0;
      const double tilt_axis_angle = 2.0 * M_PI * unit(rng);
      const double roll = 2.0 * M_PI * unit(rng);
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = detail::facing(dir, tilt, tilt_axis_angle, roll);
      T.translation() = distance * dir - T.linear() * shape.centre;
      double widest = 0;
      const int visible =
          detail::count_visible(camera, width, height, T, corners, max_angle, s.margin_px, &widest);
      const double share = double(visible) / double(corners.size());
      found = share >= s.partial_min_share && share <= s.partial_max_share && widest >= min_angle;
      if (found) poses.push_back(T);
    }
    if (!found) throw std::runtime_error("random_planar_poses: no partial view found");
  }
  return poses;
}

template <class Camera>
std::vector<Eigen::Vector2d> project_corners(const Camera& camera, const Board& board,
                                             const Eigen::Isometry3d& T_cam_board, double noise_px,
                                             std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<Eigen::Vector2d> uv;
  for (const auto& p : board.points()) {
    Eigen::Vector2d q;
    if (!camera.project(T_cam_board * p, q))
      throw std::runtime_error("project_corners: a corner does not project");
    if (noise_px > 0.0) {
      const double dv = noise(rng);  // one draw a statement, v first (see random_board_poses)
      const double du = noise(rng);
      q += noise_px * Eigen::Vector2d(du, dv);
    }
    uv.push_back(q);
  }
  return uv;
}

template <class Camera>
cv::Mat render_board(const Camera& camera, int width, int height, const Board& board,
                     const Eigen::Isometry3d& T_cam_board, const RenderOptions& o) {
  const double sq = board.square;
  // The printed sheet: the squares span one square beyond the inner corners, the white margin
  // one more.
  const double sheet_x0 = -2 * sq, sheet_x1 = (board.cols + 1) * sq;
  const double sheet_y0 = -2 * sq, sheet_y1 = (board.rows + 1) * sq;
  auto texture = [&](double x, double y) -> double {
    if (x < sheet_x0 || x >= sheet_x1 || y < sheet_y0 || y >= sheet_y1) return -1.0;
    const int i = int(std::floor(x / sq)), j = int(std::floor(y / sq));
    if (i < -1 || i > board.cols - 1 || j < -1 || j > board.rows - 1) return o.white;
    return ((i + j) & 1) == 0 ? o.black : o.white;
  };
  return render_texture(camera, width, height, texture, T_cam_board, o);
}

template <class Camera, class Texture>
cv::Mat render_texture(const Camera& camera, int width, int height, const Texture& texture,
                       const Eigen::Isometry3d& T_cam_board, const RenderOptions& o) {
  const Eigen::Matrix3d R = T_cam_board.linear();
  const Eigen::Vector3d t = T_cam_board.translation();
  const Eigen::Vector3d normal = R.col(2);
  const double plane = normal.dot(t);  // the board plane: normal . p = plane
  const double cos_max = std::cos(o.max_angle_deg * M_PI / 180.0);

  // The grey level seen at image point uv: black outside the lens's field of view.
  auto sample = [&](double u, double v) -> double {
    Eigen::Vector3d ray;
    if (!camera.unproject(Eigen::Vector2d(u, v), ray) || ray.z() < cos_max) return 0.0;
    const double denom = normal.dot(ray);
    const double lambda = plane / denom;
    if (!(std::abs(denom) > 1e-12) || !(lambda > 0.0)) return o.background;
    const Eigen::Vector3d b = R.transpose() * (lambda * ray - t);
    const double level = texture(b.x(), b.y());
    return level < 0 ? o.background : level;
  };

  // Adaptive supersampling: the texture is piecewise constant, so a pixel is sampled s x s times
  // only where the samples at its corners, or at those of a neighbour, differ (a neighbour too,
  // so that the tip of a square poking into a pixel between its corners is not missed).
  cv::Mat corner(height + 1, width + 1, CV_64F);
  for (int v = 0; v <= height; ++v)
    for (int u = 0; u <= width; ++u) corner.at<double>(v, u) = sample(u - 0.5, v - 0.5);
  cv::Mat edge(height, width, CV_8U);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const double c = corner.at<double>(v, u);
      edge.at<std::uint8_t>(v, u) = c != corner.at<double>(v, u + 1) ||
                                    c != corner.at<double>(v + 1, u) ||
                                    c != corner.at<double>(v + 1, u + 1);
    }
  cv::dilate(edge, edge, cv::Mat::ones(3, 3, CV_8U));
  const int s = std::max(1, o.supersample);
  cv::Mat image(height, width, CV_32F);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      double value = corner.at<double>(v, u);
      if (edge.at<std::uint8_t>(v, u) != 0) {
        value = 0.0;
        for (int a = 0; a < s; ++a)
          for (int b = 0; b < s; ++b)
            value += sample(u + (b + 0.5) / s - 0.5, v + (a + 0.5) / s - 0.5);
        value /= s * s;
      }
      image.at<float>(v, u) = float(value);
    }
  }
  if (o.blur_sigma > 0.0) cv::GaussianBlur(image, image, cv::Size(0, 0), o.blur_sigma);
  if (o.noise_sigma > 0.0) {
    std::mt19937 rng(o.seed);
    std::normal_distribution<float> noise(0.0f, float(o.noise_sigma));
    for (int v = 0; v < height; ++v) {
      float* row = image.ptr<float>(v);
      for (int u = 0; u < width; ++u) row[u] += noise(rng);
    }
  }
  cv::Mat out;
  image.convertTo(out, CV_8U);  // rounds and saturates to [0, 255]
  return out;
}

}  // namespace fishproj::examples
