// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Loading an ONNX model into OpenCV DNN (CPU, OpenCV's own backend), for the crop networks
/// (crop_network.hpp) and the detectors (onnx_detector.hpp, blazepose_detector.hpp).
#pragma once

#include <filesystem>
#include <opencv2/dnn.hpp>
#include <stdexcept>
#include <string>

namespace fishproj::examples::detail {

/// The model at `path`; a missing file names `how_to_make` (when not empty), an unreadable one
/// OpenCV's reason. \throws std::runtime_error.
inline cv::dnn::Net load_onnx(const std::string& path, const std::string& how_to_make) {
  if (!std::filesystem::is_regular_file(path)) {
    throw std::runtime_error("model '" + path + "' not found" +
                             (how_to_make.empty() ? std::string() : "; " + how_to_make));
  }
  try {
    cv::dnn::Net net = cv::dnn::readNetFromONNX(path);
    if (net.empty()) throw std::runtime_error("empty network");
    net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    return net;
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot load ONNX model '" + path + "': " + e.what());
  }
}

}  // namespace fishproj::examples::detail
