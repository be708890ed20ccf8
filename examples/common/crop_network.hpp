// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Crop networks for fishproj::estimate_person() over OpenCV's DNN module: BlazePose's landmark
/// model converted to ONNX (models/blazepose_{lite,full,heavy}.onnx, made by
/// scripts/setup_models.sh; it also runs in XNNPACK, runtime.hpp), and a MeTRAbs-style ONNX
/// model of the user's.
///
/// BlazePose (conventions in docs/network.md, checked by tests/test_pipeline_blazepose.cpp):
///  - input `input`, float32 NCHW [1, 3, 256, 256], RGB scaled to [0, 1];
///  - `landmarks` [1, 195]: 39 x (x, y, z, visibility, presence); x, y in input pixels with the
///    pixel edge at 0 (pixel centres at 0.5, so crop pixel = x - 0.5 here), z on the scale of x;
///    visibility and presence are logits (sigmoid gives a probability); the first 33 are the
///    body landmarks, the rest auxiliary;
///  - `presence` [1, 1]: the pose-presence score;
///  - `world_landmarks` [1, 117]: 39 x (x, y, z) in metres from the hips' midpoint, axes of the
///    crop camera (x right, y down, z forward).
///  The crop it was trained on is square and centred on the hips with the body inside 1 / 1.25 of
///  it: here the box centre stands in for the hips and the box's longer side spans 1 / 1.25 of
///  the crop (CropOptions::margin = 0.25), for every projection.
///
/// The user's model (`--model FILE`): input float32 NCHW [1, 3, S, S], RGB in [0, 1]; outputs in
/// the order of the graph: [1, J, 2] crop pixels (pixel centres at integers), [1, J, 3] metric
/// 3D in mm relative to any root in the crop camera's axes (x right, y down, z forward), and
/// optionally [1, J] confidences in [0, 1]; the joint names come from a text file, one a line.
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fishproj/pose/pipeline.hpp>
#include <fstream>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "onnx_model.hpp"
#include "runtime.hpp"

namespace fishproj::examples {

/// BlazePose's 33 body landmarks, in its order.
inline const std::vector<std::string>& blazepose_joint_names() {
  static const std::vector<std::string> names{
      "nose",        "left_eye_inner",  "left_eye",        "left_eye_outer", "right_eye_inner",
      "right_eye",   "right_eye_outer", "left_ear",        "right_ear",      "mouth_left",
      "mouth_right", "left_shoulder",   "right_shoulder",  "left_elbow",     "right_elbow",
      "left_wrist",  "right_wrist",     "left_pinky",      "right_pinky",    "left_index",
      "right_index", "left_thumb",      "right_thumb",     "left_hip",       "right_hip",
      "left_knee",   "right_knee",      "left_ankle",      "right_ankle",    "left_heel",
      "right_heel",  "left_foot_index", "right_foot_index"};
  return names;
}

/// The bones drawn in overlays (BlazePose's connections of the body, without the face).
inline const std::vector<std::pair<int, int>>& blazepose_bones() {
  static const std::vector<std::pair<int, int>> bones{
      {11, 12}, {11, 13}, {13, 15}, {12, 14}, {14, 16}, {11, 23}, {12, 24}, {23, 24},
      {23, 25}, {25, 27}, {27, 29}, {29, 31}, {27, 31}, {24, 26}, {26, 28}, {28, 30},
      {30, 32}, {28, 32}, {15, 19}, {16, 20}, {0, 2},   {0, 5},   {2, 7},   {5, 8}};
  return bones;
}

inline double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

namespace detail {

/// The crop as a float32 NCHW [1, 3, H, W] blob, RGB in [0, 1].
inline cv::Mat to_blob(const ImageView<const std::uint8_t>& crop) {
  const cv::Mat rgb(crop.height, crop.width, CV_8UC3, const_cast<std::uint8_t*>(crop.data),
                    std::size_t(crop.stride));
  return cv::dnn::blobFromImage(rgb, 1.0 / 255.0, cv::Size(), cv::Scalar(), false, false, CV_32F);
}

}  // namespace detail

/// BlazePose's landmark model through OpenCV DNN.
class BlazePoseNetwork {
 public:
  /// `variant` is lite, full or heavy; the model is `<model_dir>/blazepose_<variant>.onnx`, run
  /// by `runtime` (runtime.hpp; XNNPACK with `threads` threads a run).
  /// \throws std::runtime_error naming the set-up command when the file is missing.
  BlazePoseNetwork(const std::string& model_dir, const std::string& variant,
                   Runtime runtime = Runtime::kOpenCV, int threads = 1)
      : name_("blazepose_" + variant) {
    if (variant != "lite" && variant != "full" && variant != "heavy") {
      throw std::invalid_argument("unknown BlazePose network '" + variant +
                                  "' (known: lite, full, heavy)");
    }
    const std::string path = model_dir + "/" + name_ + ".onnx";
    const std::string how = "make it with: bash scripts/setup_models.sh";
    if (runtime == Runtime::kXnnpack) {
      xnn_ = std::make_unique<XnnpackModel>(detail::load_xnnpack(path, kOutputs, threads, how));
    } else {
      net_ = detail::load_onnx(path, how);
    }
  }

  const std::string& name() const { return name_; }
  const std::vector<std::string>& joint_names() const { return blazepose_joint_names(); }

  CropOptions crop_options() const {
    CropOptions o;
    o.width = o.height = kSize;
    o.margin = 0.25;
    return o;
  }

  CropPrediction predict(const ImageView<const std::uint8_t>& crop) {
    if (crop.width != kSize || crop.height != kSize || crop.channels != 3) {
      throw std::invalid_argument("BlazePose takes a 256x256 RGB crop");
    }
    const std::vector<cv::Mat> outs = forward(crop);
    const auto check = [&](int i, int total, const char* what) {
      if (int(outs[std::size_t(i)].total()) != total || outs[std::size_t(i)].type() != CV_32F) {
        throw std::runtime_error(name_ + ": output '" + what + "' has " +
                                 std::to_string(outs[std::size_t(i)].total()) +
                                 " values, expected " + std::to_string(total) +
                                 " float32 (the layout of docs/network.md)");
      }
    };
    check(0, kAll * 5, "landmarks");
    check(1, 1, "presence");
    check(2, kAll * 3, "world_landmarks");
    const float* lm = outs[0].ptr<float>();
    const float* world = outs[2].ptr<float>();
    CropPrediction p;
    p.uv_crop.resize(2, kJoints);
    p.offsets_mm.resize(3, kJoints);
    p.confidence.resize(kJoints);
    for (int j = 0; j < kJoints; ++j) {
      // Pixel edge at 0 in BlazePose's output, pixel centres at integers here.
      p.uv_crop.col(j) << double(lm[5 * j]) - 0.5, double(lm[5 * j + 1]) - 0.5;
      p.offsets_mm.col(j) << 1000.0 * double(world[3 * j]), 1000.0 * double(world[3 * j + 1]),
          1000.0 * double(world[3 * j + 2]);
      p.confidence[j] = sigmoid(double(lm[5 * j + 3]));
    }
    p.presence = double(outs[1].ptr<float>()[0]);
    if (!p.uv_crop.allFinite() || !p.offsets_mm.allFinite() || !std::isfinite(p.presence)) {
      throw std::runtime_error(name_ + ": the network's output is not finite");
    }
    return p;
  }

  /// The raw outputs of the last predict() are not kept; run() gives them for the tests.
  std::vector<cv::Mat> run(const ImageView<const std::uint8_t>& crop) {
    std::vector<cv::Mat> outs = forward(crop);
    for (auto& o : outs) o = o.clone();
    return outs;
  }

  Runtime runtime() const { return xnn_ ? Runtime::kXnnpack : Runtime::kOpenCV; }

  static constexpr int kSize = 256;
  static constexpr int kJoints = 33;  ///< body landmarks
  static constexpr int kAll = 39;     ///< with the auxiliary ones

 private:
  inline static const std::vector<std::string> kOutputs{"landmarks", "presence", "world_landmarks"};

  /// The outputs of one run (XNNPACK's: views of its buffers, valid until the next run).
  std::vector<cv::Mat> forward(const ImageView<const std::uint8_t>& crop) {
    std::vector<cv::Mat> outs;
    if (!xnn_) {
      net_.setInput(detail::to_blob(crop), "input");
      net_.forward(outs, kOutputs);
      return outs;
    }
    detail::fill_input(crop.data, crop.width, crop.height, std::size_t(crop.stride), *xnn_,
                       1.0 / 255.0, 0.0);
    xnn_->run();
    for (std::size_t i = 0; i < xnn_->output_count(); ++i) {
      outs.emplace_back(1, int(xnn_->output_size(i)), CV_32F, const_cast<float*>(xnn_->output(i)));
    }
    return outs;
  }

  std::string name_;
  cv::dnn::Net net_;
  std::unique_ptr<XnnpackModel> xnn_;
};

/// A MeTRAbs-style ONNX crop model of the user's (layout at the top of this file).
class OnnxPoseNetwork {
 public:
  /// \throws std::runtime_error for a missing or unreadable model or joint-name file.
  OnnxPoseNetwork(const std::string& model_path, const std::string& joint_names_path,
                  int input_size, double margin)
      : size_(input_size), margin_(margin) {
    if (input_size < 16 || input_size > 4096) {
      throw std::invalid_argument("the model's input size must be in [16, 4096]");
    }
    net_ = detail::load_onnx(model_path, "");
    name_ = std::filesystem::path(model_path).stem().string();
    std::ifstream in(joint_names_path);
    if (!in) throw std::runtime_error("cannot read joint names '" + joint_names_path + "'");
    for (std::string line; std::getline(in, line);) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (!line.empty()) names_.push_back(line);
    }
    if (names_.empty()) throw std::runtime_error("'" + joint_names_path + "' names no joint");
  }

  const std::string& name() const { return name_; }
  const std::vector<std::string>& joint_names() const { return names_; }

  CropOptions crop_options() const {
    CropOptions o;
    o.width = o.height = size_;
    o.margin = margin_;
    return o;
  }

  CropPrediction predict(const ImageView<const std::uint8_t>& crop) {
    net_.setInput(detail::to_blob(crop));
    std::vector<cv::Mat> outs;
    net_.forward(outs, net_.getUnconnectedOutLayersNames());
    const int j = int(names_.size());
    const auto bad = [&](const std::string& what) {
      return NetworkLayoutError(name_ + ": the output layout does not match: " + what +
                                " (expected [1, J, 2] pixels, [1, J, 3] mm and optionally "
                                "[1, J] confidences with J = " +
                                std::to_string(j) + " joint names)");
    };
    if (outs.size() < 2 || outs.size() > 3) {
      throw bad("the model has " + std::to_string(outs.size()) + " outputs");
    }
    for (std::size_t i = 0; i < outs.size(); ++i) {
      const int want = j * (i == 0 ? 2 : i == 1 ? 3 : 1);
      if (int(outs[i].total()) != want || outs[i].depth() != CV_32F) {
        throw bad("output " + std::to_string(i) + " has " + std::to_string(outs[i].total()) +
                  " values, not " + std::to_string(want) + " float32");
      }
    }
    CropPrediction p;
    p.uv_crop =
        Eigen::Map<const Eigen::Matrix<float, 2, Eigen::Dynamic>>(outs[0].ptr<float>(), 2, j)
            .cast<double>();
    p.offsets_mm =
        Eigen::Map<const Eigen::Matrix<float, 3, Eigen::Dynamic>>(outs[1].ptr<float>(), 3, j)
            .cast<double>();
    p.confidence =
        outs.size() == 3
            ? Eigen::Map<const Eigen::RowVectorXf>(outs[2].ptr<float>(), j).cast<double>().eval()
            : Eigen::RowVectorXd::Ones(j);
    p.presence = 1.0;  // such models have no presence score
    if (!p.uv_crop.allFinite() || !p.offsets_mm.allFinite() || !p.confidence.allFinite()) {
      throw std::runtime_error(name_ + ": the network's output is not finite");
    }
    return p;
  }

 private:
  int size_;
  double margin_;
  std::string name_;
  std::vector<std::string> names_;
  cv::dnn::Net net_;
};

}  // namespace fishproj::examples
