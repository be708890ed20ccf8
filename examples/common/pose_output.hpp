// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// fishproj_pose's files: the boxes it reads, the poses.json it writes and its overlay picture.
#pragma once

#include <cmath>
#include <cstdio>
#include <fishproj/camera/any_camera.hpp>
#include <fishproj/interop/opencv.hpp>
#include <fishproj/io/calibration.hpp>
#include <fishproj/pose/pipeline.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "crop_network.hpp"

namespace fishproj::examples {

inline std::string box_text(const Box& b) {
  char text[128];
  std::snprintf(text, sizeof text, "[%g, %g, %g, %g]", b.x, b.y, b.width, b.height);
  return text;
}

/// A JSON list of [x, y, w, h] boxes in image pixels (top-left corner and size).
/// \throws std::invalid_argument naming the file and what is wrong.
inline std::vector<Box> read_boxes(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot read boxes file '" + path + "'");
  std::stringstream text;
  text << in.rdbuf();
  const auto fail = [&](const std::string& what) {
    return std::invalid_argument("boxes file '" + path + "': " + what +
                                 " (expected a JSON list of [x, y, w, h])");
  };
  const nlohmann::json doc = nlohmann::json::parse(text.str(), nullptr, false);
  if (doc.is_discarded()) throw fail("not valid JSON");
  if (!doc.is_array()) throw fail("not a list");
  std::vector<Box> boxes;
  for (std::size_t i = 0; i < doc.size(); ++i) {
    const auto& b = doc[i];
    if (!b.is_array() || b.size() != 4)
      throw fail("box " + std::to_string(i) + " is not 4 numbers");
    double v[4];
    for (std::size_t k = 0; k < 4; ++k) {
      if (!b[k].is_number()) throw fail("box " + std::to_string(i) + " is not 4 numbers");
      v[k] = b[k].get<double>();
    }
    if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !(v[2] > 0) || !(v[3] > 0) ||
        !std::isfinite(v[2]) || !std::isfinite(v[3])) {
      throw fail("box " + std::to_string(i) + " needs finite numbers and a positive size");
    }
    boxes.push_back(Box{v[0], v[1], v[2], v[3]});
  }
  if (boxes.empty()) throw fail("no box");
  return boxes;
}

/// poses.json: the image, the camera, the network and per person its box, projection, MBBA,
/// presence, root and joints (uv in input pixels, xyz in mm in the input camera frame).
inline nlohmann::json poses_json(const std::string& image, const io::CameraCalibration& calib,
                                 const std::string& network, const std::vector<std::string>& names,
                                 const std::vector<PersonEstimate>& people) {
  using nlohmann::json;
  const auto params = calib.camera.params();
  json doc;
  doc["image"] = image;
  doc["camera"] = {{"model", std::string(calib.camera.name())},
                   {"width", calib.width},
                   {"height", calib.height},
                   {"params", std::vector<double>(params.data(), params.data() + params.size())}};
  doc["network"] = network;
  doc["people"] = json::array();
  for (const PersonEstimate& p : people) {
    json person;
    person["box"] = {p.box.x, p.box.y, p.box.width, p.box.height};
    person["projection"] = std::string(short_name(p.projection));
    person["mbba_deg"] = p.mbba_rad * 180.0 / double(EIGEN_PI);
    person["presence"] = p.prediction.presence;
    const Eigen::Vector3d root = p.root_mm();
    person["root_mm"] = {root.x(), root.y(), root.z()};
    json joints = json::array();
    for (Eigen::Index j = 0; j < p.pose.joints.cols(); ++j) {
      json joint;
      joint["name"] = std::size_t(j) < names.size() ? names[std::size_t(j)] : std::to_string(j);
      if (p.uv_valid[j]) {
        joint["uv"] = {p.uv_input(0, j), p.uv_input(1, j)};
      } else {
        joint["uv"] = nullptr;  // the crop pixel has no input pixel
      }
      joint["xyz_mm"] = {p.pose.joints(0, j), p.pose.joints(1, j), p.pose.joints(2, j)};
      joint["confidence"] = p.prediction.confidence[j];
      joints.push_back(joint);
    }
    person["joints"] = joints;
    doc["people"].push_back(person);
  }
  return doc;
}

namespace detail {
inline cv::Scalar person_colour(std::size_t i) {
  static const cv::Scalar colours[] = {{255, 80, 60},  {60, 200, 255}, {120, 255, 90},
                                       {255, 200, 40}, {220, 90, 255}, {255, 255, 255}};
  return colours[i % 6];
}
/// Bones between the points that exist.
inline void draw_skeleton(cv::Mat& canvas, const Eigen::Matrix2Xd& uv,
                          const Eigen::Array<bool, 1, Eigen::Dynamic>& valid, cv::Scalar colour,
                          int thickness) {
  const auto pt = [&](int j) { return cv::Point2d(uv(0, j), uv(1, j)); };
  const bool body = uv.cols() == BlazePoseNetwork::kJoints;
  if (body) {
    for (const auto& [a, b] : blazepose_bones()) {
      if (valid[a] && valid[b]) cv::line(canvas, pt(a), pt(b), colour, thickness, cv::LINE_AA);
    }
  }
  for (Eigen::Index j = 0; j < uv.cols(); ++j) {
    if (valid[j]) cv::circle(canvas, pt(int(j)), thickness + 1, colour, cv::FILLED, cv::LINE_AA);
  }
}
}  // namespace detail

/// The input image (RGB) with each person's absolute 3D skeleton projected through `camera`,
/// its box, projection and distance; below it, a strip of the crops with the network's 2D joints.
template <class Camera>
cv::Mat draw_overlay(const cv::Mat& rgb, const Camera& camera,
                     const std::vector<PersonEstimate>& people) {
  const int tile = 256, gap = 6;
  const int strip = people.empty() ? 0 : tile + 2 * gap;
  const int width = std::max(rgb.cols, int(people.size()) * (tile + gap) + gap);
  cv::Mat canvas(rgb.rows + strip, width, CV_8UC3, cv::Scalar(30, 30, 30));
  rgb.copyTo(canvas(cv::Rect(0, 0, rgb.cols, rgb.rows)));
  const int thick = std::max(2, rgb.cols / 600);
  for (std::size_t i = 0; i < people.size(); ++i) {
    const PersonEstimate& p = people[i];
    const cv::Scalar colour = detail::person_colour(i);
    const Eigen::Index n = p.pose.joints.cols();
    Eigen::Matrix2Xd uv(2, n);
    Eigen::Array<bool, 1, Eigen::Dynamic> valid(1, n);
    for (Eigen::Index j = 0; j < n; ++j) {
      Eigen::Vector2d q;
      valid[j] = camera.project(Eigen::Vector3d(p.pose.joints.col(j)), q);
      uv.col(j) = q;
    }
    cv::Mat image_part = canvas(cv::Rect(0, 0, rgb.cols, rgb.rows));
    detail::draw_skeleton(image_part, uv, valid, colour, thick);
    cv::rectangle(image_part, cv::Rect2d(p.box.x, p.box.y, p.box.width, p.box.height), colour,
                  thick);
    char label[96];
    std::snprintf(label, sizeof label, "%zu %s %.2f m", i,
                  std::string(short_name(p.projection)).c_str(), p.root_mm().norm() / 1000);
    const cv::Point at(int(std::max(0.0, p.box.x)), int(std::max(30.0, p.box.y - 10)));
    cv::putText(image_part, label, at, cv::FONT_HERSHEY_SIMPLEX, 0.5 + rgb.cols / 1600.0, colour,
                thick, cv::LINE_AA);
    // The crop with the network's own 2D joints.
    cv::Mat crop = interop::to_mat(p.crop_rgb.view()).clone();
    Eigen::Array<bool, 1, Eigen::Dynamic> all =
        Eigen::Array<bool, 1, Eigen::Dynamic>::Constant(1, p.prediction.uv_crop.cols(), true);
    detail::draw_skeleton(crop, p.prediction.uv_crop, all, colour, 1);
    cv::putText(crop, std::to_string(i) + " " + std::string(short_name(p.projection)),
                cv::Point(6, 22), cv::FONT_HERSHEY_SIMPLEX, 0.7, colour, 2, cv::LINE_AA);
    cv::Mat scaled;
    cv::resize(crop, scaled, cv::Size(tile, tile), 0, 0, cv::INTER_AREA);
    scaled.copyTo(canvas(cv::Rect(gap + int(i) * (tile + gap), rgb.rows + gap, tile, tile)));
  }
  return canvas;
}

}  // namespace fishproj::examples
