// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// The BlazePose person detector (MediaPipe's pose_detection.tflite, converted to
/// models/blazepose_detector.onnx by scripts/setup_models.sh) behind the Detector interface.
///
/// The model (checked by tests/python/test_converter.py and tests/test_detect_blazepose.cpp):
///  - input `input`, float32 NCHW [1, 3, 224, 224], RGB scaled to [-1, 1];
///  - `regressors` [1, 2254, 12] and `scores` [1, 2254, 1] (logits), one row per SSD anchor;
///  - anchors: MediaPipe's SsdAnchorsCalculator for pose detection (5 layers of strides 8, 16,
///    32, 32, 32 on the 224 input, one aspect ratio plus the interpolated one, fixed size 1):
///    28 x 28 cells x 2 anchors, 14 x 14 x 2, 7 x 7 x 6 (the three stride-32 layers share
///    cells), row-major over the cells; an anchor sits at the cell centre
///    ((x + 0.5) / cells, (y + 0.5) / cells) of the input;
///  - a row is (dx, dy, w, h) of a box, then (dx, dy) of 4 keypoints, in input pixels with the
///    pixel edge at 0, the centre and keypoints offsets from the anchor. The box is a square
///    around the head; the keypoints are (MediaPipe's naming) 0: the hips' midpoint, 1: a point
///    on the circle around the whole body centred there (the radius gives the person's scale,
///    the direction from 0 to 1 is "up" along the body), 2: the shoulders' midpoint, 3: a point
///    on the circle around the upper body. On basketball1.png 0 lands at the hips, 1 at the
///    head's top, 2 at the shoulders' height, 3 above the head.
///
/// Decoding follows MediaPipe's pose detection graph: logits clipped to +-100 and passed
/// through the sigmoid; anchors scoring at least min_score (0.5) kept; weighted non-maximum
/// suppression on the face boxes at IoU nms_iou (0.3): the best candidate and all overlapping it
/// more form a cluster whose box and keypoints are its members' score-weighted mean, with the
/// best one's score. The person boxes built from them (below) then go through
/// merge_detections() at person_merge_iou (0.5).
///
/// The image is letterboxed into the input (aspect kept, centred, the bands pad_value in the
/// input's range: 0, mid grey, by default; MediaPipe's graph pads with -1, black, which on the
/// samples gave the same detections, README "Person detection through views"). The detector finds
/// people who fill much of its input (on the views of tests/test_detect_blazepose.cpp a person 230
/// px tall scores 0.33 in a 501 px square and 0.92 in a 320 px one), so it runs on tiles, each
/// letterboxed alone, and the candidates of all tiles are suppressed together. Per entry s of
/// `tile_scales`: square tiles of side s x the image's short side, overlapping by at least
/// `tile_overlap` of their side, evenly spread from edge to edge over both axes; for s = 1 the
/// whole image as one tile unless its long side exceeds `max_aspect` times the short one (the
/// panorama views). Tiles whose pixels are all zero (outside the lens in the views) are skipped.
///
/// The person box: the model gives no body box, so it is built from keypoints 0 and 1 as
/// MediaPipe builds its region of interest: centred on the hips' midpoint, 2 r long along the
/// body's axis (r = the circle's radius, from 0 to 1) and 2 r box_aspect across it (a standing
/// person's box is about 0.35 to 0.45 times as wide as tall; MediaPipe's square ROI is
/// box_aspect = 1), the axis-aligned bounding box of that rectangle, clipped to the image.
/// Detection::keypoints holds the four keypoints in image pixels; Detection::score the
/// sigmoid score. Pixel convention: centres at integer coordinates (OpenCV's).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "detector.hpp"
#include "onnx_detector.hpp"
#include "runtime.hpp"

namespace fishproj::examples {

/// Options of BlazePoseDetector.
struct BlazePoseDetectorOptions {
  double min_score = 0.5;   ///< MediaPipe's min_score_thresh
  double nms_iou = 0.3;     ///< MediaPipe's min_suppression_threshold (weighted)
  double box_aspect = 0.4;  ///< person box width / height (see the file's comment)
  /// Tile sides as shares of the image's short side, each in (0, 1] (see the file's comment).
  std::vector<double> tile_scales{1.0, 0.6};
  /// At scale 1, images whose long side exceeds max_aspect times the short one are tiled
  /// (0: never).
  double max_aspect = 1.5;
  double tile_overlap = 0.5;  ///< tiles overlap by at least this share of their side
  /// After suppression, person boxes overlapping a better one by more than this IoU are
  /// dropped (merge_detections()).
  double person_merge_iou = 0.5;
  /// The letterbox bands in the input's range [-1, 1] (see the file's comment).
  double pad_value = 0.0;
};

/// One decoded candidate of the detector, in image pixels (pixel centres at integers).
struct BlazePoseCandidate {
  Box face;
  double score = 0;
  std::array<Eigen::Vector2d, 4> keypoints;
};

/// The BlazePose person detector through OpenCV DNN or XNNPACK. Thread-safe: one network, its
/// runs serialised.
class BlazePoseDetector : public Detector {
 public:
  static constexpr int kSize = 224;
  static constexpr int kAnchors = 2254;

  /// `model_path`: models/blazepose_detector.onnx of scripts/setup_models.sh, run by `runtime`
  /// (runtime.hpp; XNNPACK with `threads` threads a run).
  /// \throws std::runtime_error naming the set-up script for a missing model, OpenCV's reason
  /// for an unreadable one; std::invalid_argument for options out of range.
  explicit BlazePoseDetector(const std::string& model_path, BlazePoseDetectorOptions options = {},
                             Runtime runtime = Runtime::kOpenCV, int threads = 1)
      : options_(options) {
    const std::string how = "make it with: bash scripts/setup_models.sh";
    if (runtime == Runtime::kXnnpack) {
      try {
        xnn_ = std::make_unique<XnnpackModel>(
            detail::load_xnnpack(model_path, {"regressors", "scores"}, threads, how));
      } catch (const std::runtime_error& e) {
        throw std::runtime_error(std::string("BlazePoseDetector: ") + e.what());
      }
    } else {
      net_ = detail::read_detector_onnx(model_path, "BlazePoseDetector", how);
    }
    if (!(options_.box_aspect > 0) || !(options_.nms_iou > 0 && options_.nms_iou <= 1) ||
        !(options_.tile_overlap >= 0 && options_.tile_overlap < 1) ||
        !(options_.max_aspect == 0 || options_.max_aspect >= 1) || options_.tile_scales.empty() ||
        !(options_.pad_value >= -1 && options_.pad_value <= 1) ||
        std::any_of(options_.tile_scales.begin(), options_.tile_scales.end(),
                    [](double t) { return !(t > 0 && t <= 1); })) {
      throw std::invalid_argument("BlazePoseDetector: options out of range");
    }
  }

  /// The anchor centres in input pixels (pixel edge at 0), in the model's row order.
  static const std::vector<Eigen::Vector2d>& anchors() {
    static const std::vector<Eigen::Vector2d> a = [] {
      std::vector<Eigen::Vector2d> out;
      for (const auto& [stride, per_cell] : {std::pair{8, 2}, std::pair{16, 2}, std::pair{32, 6}}) {
        const int cells = kSize / stride;
        for (int y = 0; y < cells; ++y) {
          for (int x = 0; x < cells; ++x) {
            for (int k = 0; k < per_cell; ++k) {
              out.emplace_back((x + 0.5) * kSize / cells, (y + 0.5) * kSize / cells);
            }
          }
        }
      }
      return out;
    }();
    return a;
  }

  /// The candidates after suppression, in image pixels, by falling score.
  /// \throws std::invalid_argument for an empty or non-8-bit-RGB image.
  std::vector<BlazePoseCandidate> candidates(const cv::Mat& rgb) const {
    if (rgb.empty() || rgb.type() != CV_8UC3) {
      throw std::invalid_argument("BlazePoseDetector: the image must be 8-bit RGB");
    }
    std::vector<BlazePoseCandidate> all;
    for (const cv::Rect& tile : tiles(rgb.cols, rgb.rows)) {
      // All black: outside the lens in the views (nobody to find).
      if (cv::norm(rgb(tile), cv::NORM_INF) == 0) continue;
      for (BlazePoseCandidate c : run(rgb(tile))) {
        const Eigen::Vector2d d(tile.x, tile.y);
        c.face.x += d.x();
        c.face.y += d.y();
        for (Eigen::Vector2d& k : c.keypoints) k += d;
        all.push_back(c);
      }
    }
    return weighted_nms(std::move(all), options_.nms_iou);
  }

  std::vector<Detection> detect(const cv::Mat& rgb) const override {
    std::vector<Detection> out;
    for (const BlazePoseCandidate& c : candidates(rgb)) {
      Detection d;
      d.box = detail::clip_box(person_box(c, options_.box_aspect), rgb.cols, rgb.rows);
      if (!(d.box.width > 0) || !(d.box.height > 0)) continue;
      d.score = c.score;
      d.keypoints.assign(c.keypoints.begin(), c.keypoints.end());
      out.push_back(std::move(d));
    }
    // Tiles of different sizes can give one person face boxes that overlap too little to be
    // suppressed together; their person boxes overlap more.
    return merge_detections(std::move(out), options_.person_merge_iou);
  }

  std::string name() const override { return "blazepose"; }
  /// Any roll: the detector predicts the body's axis (keypoint 0 -> 1) and finds the photo's
  /// full-view person rolled by each of 0, 45, ..., 315 deg (score 0.91-0.96; and on a ceiling
  /// camera, tests/test_detect_blazepose.cpp).
  double rotation_tolerance_deg() const override { return 180; }
  const BlazePoseDetectorOptions& options() const { return options_; }

  /// The person box of a candidate (the file's comment), not clipped.
  static Box person_box(const BlazePoseCandidate& c, double box_aspect) {
    const Eigen::Vector2d hip = c.keypoints[0];
    const Eigen::Vector2d along = c.keypoints[1] - hip;  // r times the body's up
    const Eigen::Vector2d across = box_aspect * Eigen::Vector2d(-along.y(), along.x());
    Eigen::Vector2d lo = hip, hi = hip;
    for (const double a : {-1.0, 1.0}) {
      for (const double b : {-1.0, 1.0}) {
        const Eigen::Vector2d p = hip + a * along + b * across;
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
    }
    return Box{lo.x(), lo.y(), hi.x() - lo.x(), hi.y() - lo.y()};
  }

  /// MediaPipe's weighted non-maximum suppression (the file's comment).
  static std::vector<BlazePoseCandidate> weighted_nms(std::vector<BlazePoseCandidate> c,
                                                      double iou) {
    std::stable_sort(
        c.begin(), c.end(),
        [](const BlazePoseCandidate& a, const BlazePoseCandidate& b) { return a.score > b.score; });
    std::vector<BlazePoseCandidate> out;
    std::vector<bool> used(c.size(), false);
    for (std::size_t i = 0; i < c.size(); ++i) {
      if (used[i]) continue;
      double weight = 0;
      Eigen::Vector4d box = Eigen::Vector4d::Zero();
      std::array<Eigen::Vector2d, 4> kp;
      kp.fill(Eigen::Vector2d::Zero());
      for (std::size_t j = i; j < c.size(); ++j) {
        if (used[j] || (j != i && box_iou(c[i].face, c[j].face) <= iou)) continue;
        used[j] = true;
        const double w = c[j].score;
        weight += w;
        box += w * Eigen::Vector4d(c[j].face.x, c[j].face.y, c[j].face.width, c[j].face.height);
        for (std::size_t k = 0; k < kp.size(); ++k) kp[k] += w * c[j].keypoints[k];
      }
      BlazePoseCandidate m;
      box /= weight;
      m.face = Box{box[0], box[1], box[2], box[3]};
      m.score = c[i].score;
      for (std::size_t k = 0; k < kp.size(); ++k) m.keypoints[k] = kp[k] / weight;
      out.push_back(m);
    }
    return out;
  }

 private:
  /// Positions of `count` windows of `side` evenly spread over [0, length - side].
  static std::vector<int> spread(int length, int side, double overlap) {
    if (length <= side) return {0};
    const double step = side * (1 - overlap);
    const int n = 1 + int(std::ceil((length - side) / step));
    std::vector<int> out;
    for (int i = 0; i < n; ++i)
      out.push_back(int(std::lround(double(length - side) * i / (n - 1))));
    return out;
  }

  /// The tiles of the file's comment.
  std::vector<cv::Rect> tiles(int width, int height) const {
    const int short_side = std::min(width, height), long_side = std::max(width, height);
    std::vector<cv::Rect> out;
    for (const double scale : options_.tile_scales) {
      if (scale == 1.0 &&
          (options_.max_aspect == 0 || long_side <= options_.max_aspect * short_side)) {
        out.emplace_back(0, 0, width, height);
        continue;
      }
      const int side = std::max(1, int(std::lround(scale * short_side)));
      for (const int y : spread(height, side, options_.tile_overlap)) {
        for (const int x : spread(width, side, options_.tile_overlap)) {
          out.emplace_back(x, y, std::min(side, width - x), std::min(side, height - y));
        }
      }
    }
    return out;
  }

  /// The candidates of one letterboxed run, before suppression, in image pixels.
  std::vector<BlazePoseCandidate> run(const cv::Mat& rgb) const {
    const Letterbox lb =
        letterbox(rgb, kSize, kSize, cv::Scalar::all(127.5 * (1 + options_.pad_value)));
    std::vector<cv::Mat> outs;
    try {
      if (xnn_) {
        const std::lock_guard<std::mutex> lock(mutex_);
        detail::fill_input(lb.input.data, lb.input.cols, lb.input.rows, lb.input.step, *xnn_,
                           1.0 / 127.5, 127.5);
        xnn_->run();
        for (std::size_t i = 0; i < xnn_->output_count(); ++i) {
          outs.push_back(
              cv::Mat(1, int(xnn_->output_size(i)), CV_32F, const_cast<float*>(xnn_->output(i)))
                  .clone());
        }
      } else {
        const cv::Mat blob =
            cv::dnn::blobFromImage(lb.input, 1.0 / 127.5, cv::Size(),
                                   cv::Scalar(127.5, 127.5, 127.5), false, false, CV_32F);
        const std::lock_guard<std::mutex> lock(mutex_);
        net_.setInput(blob, "input");
        net_.forward(outs, std::vector<std::string>{"regressors", "scores"});
      }
    } catch (const cv::Exception& e) {
      throw std::runtime_error(
          std::string("BlazePoseDetector: the model does not run as the person detector of "
                      "scripts/setup_models.sh (input 'input', outputs 'regressors', 'scores'): ") +
          e.what());
    }
    if (outs.size() != 2 || outs[0].type() != CV_32F || outs[1].type() != CV_32F ||
        outs[0].total() != std::size_t(kAnchors) * 12 || outs[1].total() != std::size_t(kAnchors)) {
      throw std::runtime_error(
          "BlazePoseDetector: the model's outputs are not regressors [1, 2254, 12] and scores "
          "[1, 2254, 1] float32 (is it models/blazepose_detector.onnx of "
          "scripts/setup_models.sh?)");
    }
    const float* reg = outs[0].ptr<float>();
    const float* logit = outs[1].ptr<float>();
    const auto& anchor = anchors();
    std::vector<BlazePoseCandidate> out;
    for (int i = 0; i < kAnchors; ++i) {
      const double score = sigmoid_clipped(double(logit[i]));
      if (!(score >= options_.min_score)) continue;
      const float* r = reg + std::size_t(i) * 12;
      const Eigen::Vector2d a = anchor[std::size_t(i)];
      // Input pixels with the edge at 0 -> pixel centres at integers -> image pixels.
      const auto point = [&](int k) {
        return lb.to_image(
            Eigen::Vector2d(a.x() + double(r[k]) - 0.5, a.y() + double(r[k + 1]) - 0.5));
      };
      BlazePoseCandidate c;
      c.score = score;
      const Eigen::Vector2d centre = point(0);
      const double w = double(r[2]) / lb.scale_x, h = double(r[3]) / lb.scale_y;
      c.face = Box{centre.x() - w / 2, centre.y() - h / 2, w, h};
      for (int k = 0; k < 4; ++k) c.keypoints[std::size_t(k)] = point(4 + 2 * k);
      out.push_back(c);
    }
    return out;
  }

  static double sigmoid_clipped(double logit) {
    return 1.0 / (1.0 + std::exp(-std::clamp(logit, -100.0, 100.0)));
  }

  BlazePoseDetectorOptions options_;
  mutable std::mutex mutex_;
  mutable cv::dnn::Net net_;
  std::unique_ptr<XnnpackModel> xnn_;
};

}  // namespace fishproj::examples
