// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Person detection on fisheye images through re-projected views (fishproj/warp/views.hpp): a
/// detector interface (an RGB image in; person boxes with scores, optionally keypoints, out),
/// OpenCV's HOG people detector behind it, and detect_fisheye(), which renders the views with
/// the library's warp, detects in each, carries the boxes and keypoints back into fisheye pixels
/// through the models and merges one person's detections into one (fishproj/warp/merge.hpp).
///
/// Pixel convention: pixel centres at integer coordinates (OpenCV's), so an OpenCV rectangle
/// (x, y, w, h) covering pixels x .. x + w - 1 is the Box (x - 0.5, y - 0.5, w, h).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <fishproj/interop/opencv.hpp>
#include <fishproj/warp/fused_warp.hpp>
#include <fishproj/warp/merge.hpp>
#include <fishproj/warp/roi.hpp>
#include <fishproj/warp/views.hpp>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace fishproj::examples {

/// One person found in an image: its box, a score (higher is surer; its scale depends on the
/// detector) and, where the detector gives them, keypoints in the same pixels; detect_fisheye()
/// adds the region of interest of keypoints 0 and 1 (the hips' midpoint and the body's circle
/// point of BlazePose's detector) in the fisheye's rays.
struct Detection {
  Box box;
  double score = 0;
  std::vector<Eigen::Vector2d> keypoints;
  std::optional<RayRoi> roi = std::nullopt;
};

/// A person detector: an 8-bit RGB image in, the people in it out.
class Detector {
 public:
  virtual ~Detector() = default;
  virtual std::vector<Detection> detect(const cv::Mat& rgb) const = 0;
  virtual std::string name() const = 0;
  /// How far a person may be rolled from upright in the image (degrees) and still be found: 180
  /// for a detector that finds people at any roll. By default 15, for detectors trained on
  /// upright people (HOG, measured: it finds the photo's full-view person rolled by up to 15-20
  /// deg and none at 25; a YOLO-style detector of the user's is assumed to be alike).
  virtual double rotation_tolerance_deg() const { return 15; }
};

/// The rolls at which a view set is searched where the world's up is not known, so that a
/// person at any roll in the image is within the detector's tolerance of one: {0} for a
/// detector that finds people at any roll, else every 2 x tolerance degrees (12 rolls, every 30
/// deg, for 15).
inline std::vector<double> search_rolls(const Detector& detector) {
  const double tolerance = detector.rotation_tolerance_deg();
  if (!(tolerance < 180)) return {0.0};
  const int n = int(std::ceil(360 / (2 * std::max(tolerance, 1.0)) - 1e-9));
  std::vector<double> rolls;
  for (int i = 0; i < n; ++i) rolls.push_back(360.0 * i / n);
  return rolls;
}

/// OpenCV's HOG people detector (Dalal-Triggs, cv::HOGDescriptor::getDefaultPeopleDetector():
/// a linear SVM on 64 x 128 windows of upright pedestrians). Windows at stride 8 over an image
/// pyramid of factor 1.05, grouped by OpenCV (at least 2 overlapping hits); the score is the
/// SVM margin. People smaller than about 100 px tall are below its window. The window holds a
/// margin around the person; each box is shrunk to its central 80 % x 80 %, 7 % below its top,
/// as OpenCV's own samples/cpp/peopledetect.cpp does.
class HogDetector : public Detector {
 public:
  explicit HogDetector(double hit_threshold = 0.0) : hit_threshold_(hit_threshold) {
    hog_.setSVMDetector(cv::HOGDescriptor::getDefaultPeopleDetector());
  }
  std::vector<Detection> detect(const cv::Mat& rgb) const override {
    if (rgb.empty() || rgb.type() != CV_8UC3) {
      throw std::invalid_argument("HogDetector: the image must be 8-bit RGB");
    }
    cv::Mat grey;
    cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
    std::vector<cv::Rect> rects;
    std::vector<double> weights;
    if (grey.cols < hog_.winSize.width || grey.rows < hog_.winSize.height) return {};
    hog_.detectMultiScale(grey, rects, weights, hit_threshold_, cv::Size(8, 8), cv::Size(0, 0),
                          1.05, 2.0);
    std::vector<Detection> out;
    for (std::size_t i = 0; i < rects.size(); ++i) {
      const cv::Rect& r = rects[i];
      out.push_back({Box{r.x - 0.5 + 0.1 * r.width, r.y - 0.5 + 0.07 * r.height, 0.8 * r.width,
                         0.8 * r.height},
                     i < weights.size() ? weights[i] : 0.0,
                     {}});
    }
    return out;
  }
  std::string name() const override { return "hog"; }

 private:
  cv::HOGDescriptor hog_;
  double hit_threshold_;
};

/// Greedy non-maximum suppression: the detections by falling score, each kept unless it
/// overlaps a kept one by more than `max_iou` (intersection over union).
inline std::vector<Detection> merge_detections(std::vector<Detection> detections,
                                               double max_iou = 0.5) {
  std::stable_sort(detections.begin(), detections.end(),
                   [](const Detection& a, const Detection& b) { return a.score > b.score; });
  std::vector<Detection> kept;
  for (Detection& d : detections) {
    const bool duplicate = std::any_of(kept.begin(), kept.end(), [&](const Detection& k) {
      return box_iou(k.box, d.box) > max_iou;
    });
    if (!duplicate) kept.push_back(std::move(d));
  }
  return kept;
}

/// Where detection runs: on the fisheye image itself, or on views of it.
enum class DetectViews { kRaw, kPanorama, kPinhole };

/// Parses "raw", "panorama", "pinhole". \throws std::invalid_argument.
inline DetectViews parse_detect_views(std::string_view name) {
  if (name == "raw") return DetectViews::kRaw;
  if (name == "panorama") return DetectViews::kPanorama;
  if (name == "pinhole") return DetectViews::kPinhole;
  throw std::invalid_argument("unknown view set '" + std::string(name) +
                              "' (known: raw, panorama, pinhole)");
}

inline std::string_view to_string(DetectViews v) {
  switch (v) {
    case DetectViews::kRaw:
      return "raw";
    case DetectViews::kPanorama:
      return "panorama";
    case DetectViews::kPinhole:
      return "pinhole";
  }
  return "?";
}

/// Options of detect_fisheye().
struct DetectOptions {
  DetectViews views = DetectViews::kPanorama;
  /// The views (their set is taken from `views`; up and the rolls as the caller sets them,
  /// search_rolls() for an unknown up). Its pixels_per_radian also scales the raw image: the
  /// fisheye is resized by pixels_per_radian / lens_pixels_per_radian() before detection, so
  /// that all three see the image centre at the same resolution (0: no resizing).
  ViewOptions view;
  /// One person's detections merged into one (merge_people(): by the keypoints' rays where the
  /// detector gives them, else by the intersection over the smaller box).
  MergeOptions merge;
};

/// The views of `options` for `camera` (make_views() with the set of options.views; none for
/// the raw image): make them once per camera and pass them to detect_fisheye().
template <class Camera>
std::vector<CropCamera<typename Camera::Scalar>> detection_views(const Camera& camera,
                                                                 const Eigen::Vector2i& size,
                                                                 const DetectOptions& options) {
  if (options.views == DetectViews::kRaw) return {};
  ViewOptions vo = options.view;
  vo.set = options.views == DetectViews::kPanorama ? ViewSet::kPanorama : ViewSet::kPinhole;
  return make_views(camera, size, vo);
}

/// One person's detections merged into one by options.merge (merge_people()), by falling
/// score; each detection's region of interest is made from its keypoints 0 and 1 here.
template <class Camera>
std::vector<Detection> merge_fisheye_detections(std::vector<Detection> all, const Camera& camera,
                                                const MergeOptions& options) {
  std::vector<MergeCandidate> candidates;
  for (Detection& d : all) {
    if (d.keypoints.size() >= 2) d.roi = roi_from_keypoints(camera, d.keypoints[0], d.keypoints[1]);
    candidates.push_back({d.box, d.score, d.roi});
  }
  std::vector<Detection> kept;
  for (const std::size_t i : merge_people(candidates, options)) kept.push_back(std::move(all[i]));
  return kept;
}

/// \brief What `detector` finds in the fisheye image `rgb` (8-bit RGB) of `camera` through
/// `views` (detection_views(); empty for the raw image), each view's detections carried into
/// fisheye pixels, not merged. Boxes that map back to nothing (outside the lens or the sensor)
/// are dropped, keypoints that cannot be mapped are NaN.
/// \throws std::invalid_argument for an image that is not 8-bit RGB.
template <class Camera>
std::vector<Detection> detect_in_views(
    const Detector& detector, const cv::Mat& rgb, const Camera& camera,
    const std::vector<CropCamera<typename Camera::Scalar>>& views, const DetectOptions& options) {
  if (rgb.empty() || rgb.type() != CV_8UC3) {
    throw std::invalid_argument("detect_fisheye: the image must be 8-bit RGB");
  }
  const Eigen::Vector2i size(rgb.cols, rgb.rows);
  std::vector<Detection> all;
  if (options.views == DetectViews::kRaw) {
    const double s = options.view.pixels_per_radian > 0
                         ? options.view.pixels_per_radian / lens_pixels_per_radian(camera)
                         : 1.0;
    cv::Mat scaled = rgb;
    if (s != 1.0) cv::resize(rgb, scaled, cv::Size(), s, s, cv::INTER_AREA);
    // Scaled pixel centres: x_s = (x + 0.5) * s' - 0.5 with s' = scaled size / size.
    const double sx = double(scaled.cols) / rgb.cols, sy = double(scaled.rows) / rgb.rows;
    for (Detection d : detector.detect(scaled)) {
      d.box = Box{(d.box.x + 0.5) / sx - 0.5, (d.box.y + 0.5) / sy - 0.5, d.box.width / sx,
                  d.box.height / sy};
      for (Eigen::Vector2d& k : d.keypoints) {
        k = Eigen::Vector2d((k.x() + 0.5) / sx - 0.5, (k.y() + 0.5) / sy - 0.5);
      }
      all.push_back(std::move(d));
    }
    return all;
  }
  const auto src = interop::view<const std::uint8_t>(rgb);
  WarpOptions warp;
  warp.anti_alias = AntiAlias::kSupersample;
  for (const auto& v : views) {
    const Image<std::uint8_t> img = warp_crop(src, v, camera, warp);
    const cv::Mat mat = interop::to_mat(img.view());
    for (Detection d : detector.detect(mat)) {
      const auto box = view_box_to_input(v, camera, size, d.box);
      if (!box) continue;
      d.box = *box;
      for (Eigen::Vector2d& k : d.keypoints) {
        k = view_point_to_input(v, camera, k).value_or(Eigen::Vector2d::Constant(std::nan("")));
      }
      all.push_back(std::move(d));
    }
  }
  return all;
}

/// The people `detector` finds in the fisheye image `rgb` of `camera` through `views`, one
/// detection per person: detect_in_views() merged by merge_fisheye_detections().
/// \throws std::invalid_argument as detect_in_views().
template <class Camera>
std::vector<Detection> detect_fisheye(const Detector& detector, const cv::Mat& rgb,
                                      const Camera& camera,
                                      const std::vector<CropCamera<typename Camera::Scalar>>& views,
                                      const DetectOptions& options) {
  return merge_fisheye_detections(detect_in_views(detector, rgb, camera, views, options), camera,
                                  options.merge);
}

/// detect_fisheye() with the views made for this call (detection_views()).
/// \throws std::invalid_argument as detect_fisheye() and where make_views() throws.
template <class Camera>
std::vector<Detection> detect_fisheye(const Detector& detector, const cv::Mat& rgb,
                                      const Camera& camera, const DetectOptions& options = {}) {
  return detect_fisheye(detector, rgb, camera,
                        detection_views(camera, Eigen::Vector2i(rgb.cols, rgb.rows), options),
                        options);
}

}  // namespace fishproj::examples
