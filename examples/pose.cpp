// fishproj_pose: absolute 3D human poses in a fisheye image, a video or a folder of images, with a
// real crop network (BlazePose through XNNPACK or OpenCV DNN, or a MeTRAbs-style ONNX model of the
// user's through OpenCV DNN) on person boxes that a detector finds (through re-projected views of
// the lens) or that are given.
//
//   fishproj_pose (--image FILE | --video FILE | --images DIR) --camera FILE
//                 (--detect hog|blazepose|onnx:FILE [--views auto|panorama|pinhole|raw]
//                  [--view-resolution PX_PER_RAD] [--detect-size W[xH]]
//                  [--detect-class N] [--detect-objectness auto|yes|no] | --boxes FILE)
//                 [--up X,Y,Z | --tilt DEG] [--min-presence P]
//                 --out poses.json|poses.jsonl
//                 [--projection ph|ef|ds|cc|ec|hybrid] [--threshold DEG]
//                 [--network lite|full|heavy] [--model FILE --joint-names FILE]
//                 [--runtime opencv|xnnpack] [--network-threads N]
//                 [--overlay overlay.png] [--crops DIR] [--verbose]
//                 [--threads N] [--max-frames N] [--fps F] [--overlay-video out.mp4]
//                 [--tracking on|off] [--detect-interval N] [--smooth on|off]
//
// Per person: the projection (the hybrid rule on the box's MBBA by default), the crop camera
// (aligned to the detector's keypoints where it gives them, else the box's with the world's up
// where it is known), the warp, the network, the 2D joints unprojected through the crop camera,
// the absolute-pose solve, the pose rotated into the input camera's frame. A person whose crop
// cannot be made, whose network run or solve fails, or whose pose's presence is below
// --min-presence is listed under "skipped" with the reason; the others go on. See
// fishproj/pose/pipeline.hpp and examples/common/crop_network.hpp for the conventions;
// examples/common/detector.hpp for the detection and examples/common/stream.hpp for the streams.
//
// --image writes one JSON document; --video and --images one JSON line per frame, in frame
// order, each the shape of the image's document plus "frame" (from 0) and "time_s", or, for a
// frame that could not be read or processed, "frame", "time_s", "image" and "error" (reported on
// stderr too; the stream goes on). Progress on stderr: a bar redrawn in place on a terminal, a
// plain line every 5 s otherwise (logs). --verbose's stage times are for --image only.
//
// Streams follow people from frame to frame (--tracking on, the default; Following below): each
// person gets a "track_id", the detector runs only when DetectSchedule says, the other people
// come from crops made of their last landmarks. --tracking off runs the detector on every frame,
// frames in parallel, without ids.
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fishproj/fishproj.hpp>
#include <fishproj/interop/opencv.hpp>
#include <fishproj/io/formats.hpp>
#include <fishproj/pose/detect_schedule.hpp>
#include <fishproj/pose/landmark_roi.hpp>
#include <fishproj/pose/one_euro.hpp>
#include <fishproj/pose/pipeline.hpp>
#include <fishproj/pose/tracker.hpp>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <string>
#include <tuple>
#include <variant>
#include <vector>

#include "cli.hpp"
#include "crop_network.hpp"
#include "detector_factory.hpp"
#include "pose_output.hpp"
#include "stream.hpp"

#ifndef FISHPROJ_MODEL_DIR
#define FISHPROJ_MODEL_DIR "models"
#endif

namespace {

namespace ex = fishproj::examples;

/// A crop network whose crops keep `up` (input camera frame) up: the world's up for a tilted
/// camera, so that people stand upright in the crops.
template <class Net>
class UprightNetwork {
 public:
  UprightNetwork(Net& net, const Eigen::Vector3d& up) : net_(net), up_(up) {}
  const std::string& name() const { return net_.name(); }
  const std::vector<std::string>& joint_names() const { return net_.joint_names(); }
  fishproj::CropOptions crop_options() const {
    fishproj::CropOptions o = net_.crop_options();
    o.up = up_;
    return o;
  }
  fishproj::CropPrediction predict(const fishproj::ImageView<const std::uint8_t>& crop) {
    return net_.predict(crop);
  }

 private:
  Net& net_;
  Eigen::Vector3d up_;
};

/// What a worker needs to build its network and detector.
struct Settings {
  std::string network_name, model_dir, model_path, joint_names_path, detect_spec;
  int model_size = 256;
  double model_margin = 0.1;
  std::vector<fishproj::Box> boxes;       ///< given boxes, where there is no detector
  ex::DetectOptions detect;               ///< its view.up: the world's up where it is known
  ex::OnnxDetectorOptions onnx_detector;  ///< of --detect onnx:FILE
  fishproj::PeopleOptions people;
  Eigen::Vector3d up = Eigen::Vector3d(0, -1, 0);  ///< the box crops' up, input camera frame
  ex::Runtime runtime = ex::default_runtime();     ///< BlazePose's networks' (runtime.hpp)
  int network_threads = 1;                         ///< threads of one network run
};

/// One frame's people: each with the detector's score (NaN for a given box).
struct FrameOutput {
  std::vector<fishproj::PersonEstimate> people;
  std::vector<double> scores;
  std::vector<fishproj::SkippedPerson> skipped;  ///< the people left out, and why
  std::vector<double> skipped_scores;
  /// With tracking: each person's track id, whether a track's crop found them (else the
  /// detector), and the frame's "tracking" object; empty and null without.
  std::vector<int> track_ids;
  std::vector<char> from_track;
  nlohmann::json tracking;
};

/// The network and the detector of one thread (cv::dnn::Net is not thread-safe).
class Worker {
 public:
  explicit Worker(const Settings& s) : settings_(s), detect_(s.detect) {
    using Network = std::variant<ex::BlazePoseNetwork, ex::OnnxPoseNetwork>;
    if (!s.detect_spec.empty()) {
      detector_ = ex::make_detector(s.detect_spec, s.model_dir, s.onnx_detector, s.runtime,
                                    s.network_threads);
      // Where up is not known, the views come at enough rolls for the detector to find a person
      // at any roll in the image (one for BlazePose's, which finds them at any roll).
      if (!detect_.view.up) detect_.view.rolls_deg = ex::search_rolls(*detector_);
    }
    if (!s.model_path.empty() && s.joint_names_path.empty()) {
      throw std::invalid_argument("--model needs --joint-names");
    }
    network_ = std::make_unique<Network>(
        s.model_path.empty() ? Network(ex::BlazePoseNetwork(s.model_dir, s.network_name, s.runtime,
                                                            s.network_threads))
                             : Network(ex::OnnxPoseNetwork(s.model_path, s.joint_names_path,
                                                           s.model_size, s.model_margin)));
    std::visit(
        [&](auto& net) {
          label_ = net.name();
          names_ = net.joint_names();
        },
        *network_);
  }

  const std::string& network_label() const { return label_; }
  const ex::DetectOptions& detect_options() const { return detect_; }
  const std::vector<std::string>& joint_names() const { return names_; }
  std::string detector_name() const { return detector_ ? detector_->name() : std::string(); }
  double crop_margin() const {
    return std::visit([](const auto& net) { return net.crop_options().margin; }, *network_);
  }

  /// The people in `rgb` (the camera's size, checked by the caller). A given box that no crop
  /// can be made of is an error of the boxes file (std::invalid_argument); everything else that
  /// fails for one person skips that person.
  FrameOutput run(const cv::Mat& rgb, const fishproj::AnyCamera<double>& camera, bool verbose) {
    const std::vector<ex::Detection> detections = detect(rgb, camera, verbose);
    std::vector<fishproj::PersonRegion> regions;
    for (const ex::Detection& d : detections) regions.push_back({d.box, d.roi});
    const fishproj::PeopleEstimate people = estimate(rgb, camera, regions);
    FrameOutput out;
    for (const fishproj::SkippedPerson& k : people.skipped) {
      check_given_box(k);
      out.skipped.push_back(k);
      out.skipped_scores.push_back(detections[k.index].score);
    }
    for (std::size_t i = 0; i < people.people.size(); ++i) {
      const auto& p = people.people[i];
      out.people.push_back(p);
      out.scores.push_back(detections[people.indices[i]].score);
      if (verbose) {
        std::printf(
            "person %zu: %s, MBBA %.1f deg, crop camera %.3f ms, warp %.3f ms, network "
            "%.3f ms, solve %.3f ms\n",
            i, std::string(fishproj::short_name(p.projection)).c_str(),
            p.mbba_rad * 180 / double(EIGEN_PI), p.times.crop_camera_ms, p.times.warp_ms,
            p.times.network_ms, p.times.solve_ms);
      }
    }
    return out;
  }

  /// The detector's people in `rgb`, or the given boxes (score NaN).
  std::vector<ex::Detection> detect(const cv::Mat& rgb, const fishproj::AnyCamera<double>& camera,
                                    bool verbose) {
    std::vector<ex::Detection> detections;
    if (detector_) {
      const auto start = std::chrono::steady_clock::now();
      if (!views_) {  // made once per worker: the layout tests the sensor's rim around each centre
        views_ = ex::detection_views(camera, Eigen::Vector2i(rgb.cols, rgb.rows), detect_);
      }
      detections = ex::detect_fisheye(*detector_, rgb, camera, *views_, detect_);
      if (verbose) {
        std::printf(
            "detection: %s on the %s (%zu views), %zu people, %.1f ms\n", detector_->name().c_str(),
            std::string(ex::to_string(detect_.views)).c_str(), views_->size(), detections.size(),
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                .count());
      }
    } else {
      for (const fishproj::Box& b : settings_.boxes) {
        detections.push_back({b, std::nan(""), {}});
      }
    }
    return detections;
  }

  /// estimate_people() of `regions` in `rgb` with this worker's network.
  fishproj::PeopleEstimate estimate(const cv::Mat& rgb, const fishproj::AnyCamera<double>& camera,
                                    const std::vector<fishproj::PersonRegion>& regions) {
    const auto view = fishproj::interop::view<const std::uint8_t>(rgb);
    fishproj::PeopleEstimate people;
    std::visit(
        [&](auto& net) {
          UprightNetwork upright(net, settings_.up);
          people = fishproj::estimate_people(upright, camera, view, regions, settings_.people);
        },
        *network_);
    return people;
  }

  /// A given box that no crop can be made of is an error of the boxes file.
  /// \throws std::invalid_argument for such a box.
  void check_given_box(const fishproj::SkippedPerson& k) const {
    if (!detector_ && k.bad_region) {
      throw std::invalid_argument("box " + std::to_string(k.index) + " " + ex::box_text(k.box) +
                                  ": " + k.reason);
    }
  }

 private:
  Settings settings_;
  std::unique_ptr<std::variant<ex::BlazePoseNetwork, ex::OnnxPoseNetwork>> network_;
  std::unique_ptr<ex::Detector> detector_;
  ex::DetectOptions detect_;  ///< settings_.detect with the rolls of this detector
  std::optional<std::vector<fishproj::CropCamera<double>>> views_;
  std::string label_;
  std::vector<std::string> names_;
};

using Workers = tbb::enumerable_thread_specific<std::unique_ptr<Worker>>;

/// Options of Following. The defaults were measured on the sample stream (README, "Following
/// people"): the detector every 10 frames (from 10 to 5, 3 more of HOG's 96 people for 14 % more
/// CPU time; to 20, 15 fewer for 17 % less), and the root's One Euro filter at MediaPipe's
/// world-landmark cut-off with a tenth of its beta (0.1 Hz, beta 4, 1 Hz, in metres): the
/// root's jitter 31 % lower at a lag of 39 mm at walking speed, where MediaPipe's beta 40 lowers
/// it by 7 %; the joints around the root with MediaPipe's world-landmark preset.
struct TrackingSettings {
  int detect_interval = 10;  ///< --detect-interval
  bool smooth = true;        ///< --smooth
  fishproj::PoseFilterOptions filter = [] {
    fishproj::PoseFilterOptions o;
    o.root = fishproj::OneEuroParams{0.1, 4.0, 1.0};
    return o;
  }();
};

/// The hips and shoulders of a network's joints (names with "hip" and "shoulder"), for the
/// next crop's region; the scale with the crop's own margin (BlazePose's 0.25) makes the crop's
/// half side 1.5 times the landmarks' widest angle from the hips (MediaPipe's tracking scale).
/// \throws std::invalid_argument where the names have no hips or no shoulders.
fishproj::LandmarkRoiOptions landmark_roi_options(const std::vector<std::string>& names,
                                                  double crop_margin) {
  fishproj::LandmarkRoiOptions o;
  for (std::size_t j = 0; j < names.size(); ++j) {
    std::string name = names[j];
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    if (name.find("hip") != std::string::npos) o.hips.push_back(int(j));
    if (name.find("shoulder") != std::string::npos) o.shoulders.push_back(int(j));
  }
  if (o.hips.empty() || o.shoulders.empty()) {
    throw std::invalid_argument(
        "--tracking on makes each next crop from the hips and shoulders, and the network's joint "
        "names have no 'hip' or no 'shoulder'; give --tracking off");
  }
  o.scale = 1.5 / (1 + crop_margin);
  return o;
}

/// The box of a person's 2D landmarks in input pixels, inside the image; std::nullopt where no
/// landmark maps into the image.
std::optional<fishproj::Box> landmark_box(const fishproj::PersonEstimate& p, int width,
                                          int height) {
  Eigen::Vector2d lo(std::numeric_limits<double>::infinity(),
                     std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  for (Eigen::Index j = 0; j < p.uv_input.cols(); ++j) {
    if (!p.uv_valid[j] || !p.uv_input.col(j).allFinite()) continue;
    lo = lo.cwiseMin(p.uv_input.col(j));
    hi = hi.cwiseMax(p.uv_input.col(j));
  }
  lo = lo.cwiseMax(Eigen::Vector2d(-0.5, -0.5));
  hi = hi.cwiseMin(Eigen::Vector2d(width - 0.5, height - 0.5));
  if (!(hi.x() > lo.x() && hi.y() > lo.y())) return std::nullopt;
  return fishproj::Box{lo.x(), lo.y(), hi.x() - lo.x(), hi.y() - lo.y()};
}

/// \brief Following people over a stream's frames (--tracking on), as MediaPipe does: each
/// followed track's next crop from its landmarks (roi_from_landmarks(), in ray space), the
/// detector when DetectSchedule says (no track, a track lost, every --detect-interval frames),
/// the track ids from Tracker, and with --smooth each track's pose through its PoseFilter.
///
/// One frame at a time, in frame order. Within a frame, the tracks' crops and the detector run
/// side by side on the stream's threads (each on its thread's Worker), then the detected
/// people's crops; the results go into slots of fixed order and Tracker does not depend on the
/// order of its people, so the output is the same for any number of threads.
class Following {
 public:
  Following(const TrackingSettings& settings, const fishproj::LandmarkRoiOptions& roi)
      : settings_(settings),
        roi_(roi),
        schedule_(fishproj::DetectScheduleOptions{settings.detect_interval, 0.5}) {}

  FrameOutput frame(const cv::Mat& rgb, const fishproj::AnyCamera<double>& camera, double time_s,
                    Workers& workers) {
    using Clock = std::chrono::steady_clock;
    const auto start = Clock::now();
    const fishproj::DetectReason reason = schedule_.next();
    const bool detect = reason != fishproj::DetectReason::kNone;
    std::vector<int> ids;
    for (const auto& [id, region] : next_) ids.push_back(id);
    // The tracks' crops and the detector side by side.
    std::vector<fishproj::PeopleEstimate> tracked(ids.size());
    std::vector<ex::Detection> detections;
    tbb::parallel_for(std::size_t(0), ids.size() + (detect ? 1 : 0), [&](std::size_t k) {
      Worker& w = *workers.local();
      if (k < ids.size()) {
        tracked[k] = w.estimate(rgb, camera, {next_.at(ids[k])});
      } else {
        detections = w.detect(rgb, camera, false);
      }
    });
    const auto side_by_side = Clock::now();
    // The detected people's crops.
    std::vector<fishproj::PeopleEstimate> found(detections.size());
    tbb::parallel_for(std::size_t(0), detections.size(), [&](std::size_t k) {
      found[k] = workers.local()->estimate(rgb, camera, {{detections[k].box, detections[k].roi}});
    });

    // Every person of the frame for the tracker: the tracks' first, then the detector's.
    struct Candidate {
      const fishproj::PersonEstimate* person;
      double score;
      int from_track;
    };
    std::vector<Candidate> candidates;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t k = 0; k < ids.size(); ++k) {
      for (const auto& p : tracked[k].people) candidates.push_back({&p, nan, ids[k]});
    }
    FrameOutput out;
    Worker& first = *workers.local();
    for (std::size_t k = 0; k < detections.size(); ++k) {
      for (const fishproj::SkippedPerson& s : found[k].skipped) {
        first.check_given_box(s);
        fishproj::SkippedPerson skipped = s;
        skipped.index = k;
        out.skipped.push_back(skipped);
        out.skipped_scores.push_back(detections[k].score);
      }
      for (const auto& p : found[k].people) candidates.push_back({&p, detections[k].score, -1});
    }
    const auto detected_crops = Clock::now();
    std::vector<fishproj::TrackInput> inputs;
    for (const Candidate& c : candidates) {
      fishproj::TrackInput in;
      in.root_ray = c.person->root_mm();
      in.distance = in.root_ray.norm();
      in.box = c.person->box;
      in.from_track = c.from_track;
      inputs.push_back(in);
    }
    const std::vector<fishproj::TrackAssignment> assigned = tracker_.update(inputs, time_s);

    // The frame's people in track order, each track's next crop, and the smoothed poses.
    std::vector<std::size_t> kept;
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      if (assigned[i].track_id >= 0 && !assigned[i].duplicate) kept.push_back(i);
    }
    std::sort(kept.begin(), kept.end(), [&](std::size_t a, std::size_t b) {
      return assigned[a].track_id < assigned[b].track_id;
    });
    next_.clear();
    int without_crop = 0;
    for (const std::size_t i : kept) {
      const int id = assigned[i].track_id;
      fishproj::PersonEstimate p = *candidates[i].person;
      fishproj::LandmarkRoiOptions o = roi_;
      if (const auto it = up_.find(id); it != up_.end()) o.fallback_up = it->second;
      const auto roi = fishproj::roi_from_landmarks(p.pose.joints, o);
      const auto box = landmark_box(p, rgb.cols, rgb.rows);
      if (roi && box) {
        next_[id] =
            fishproj::PersonRegion{*box, fishproj::RayRoi{roi->center, roi->up, roi->radius}};
        up_[id] = roi->up;
      } else {
        ++without_crop;
      }
      if (settings_.smooth) {
        auto it = filters_.find(id);
        if (it == filters_.end())
          it = filters_.emplace(id, fishproj::PoseFilter(settings_.filter)).first;
        it->second.apply(p.pose.translation_cam, p.pose.joints, time_s);
      }
      out.people.push_back(std::move(p));
      out.scores.push_back(candidates[i].score);
      out.track_ids.push_back(id);
      out.from_track.push_back(candidates[i].from_track >= 0 ? 1 : 0);
    }
    // Forget the state of the tracks the tracker dropped.
    int lost = without_crop;
    const auto live = [&](int id) { return tracker_.find(id) != nullptr; };
    for (const fishproj::Track& t : tracker_.tracks()) lost += t.missed > 0 ? 1 : 0;
    for (auto it = up_.begin(); it != up_.end();)
      it = live(it->first) ? std::next(it) : up_.erase(it);
    for (auto it = filters_.begin(); it != filters_.end();) {
      it = live(it->first) ? std::next(it) : filters_.erase(it);
    }
    schedule_.record({detect, int(next_.size()), lost});
    ++frames_;
    if (detect) ++detector_frames_;
    const auto ms = [](Clock::duration d) {
      return std::chrono::duration<double, std::milli>(d).count();
    };
    (detect ? ms_detect_ : ms_track_) += ms(side_by_side - start);
    ms_found_ += ms(detected_crops - side_by_side);
    ms_tracker_ += ms(Clock::now() - detected_crops);
    out.tracking = {{"detector", fishproj::to_string(reason)},
                    {"tracks", tracker_.tracks().size()},
                    {"lost", lost}};
    return out;
  }

  std::size_t frames() const { return frames_; }
  std::size_t detector_frames() const { return detector_frames_; }
  /// Wall time over all frames, ms: the detector beside the tracks' crops on the frames it ran
  /// on, the tracks' crops alone on the others, the detected people's crops, the rest (the
  /// tracker, the next regions, the filters).
  std::array<double, 4> times_ms() const { return {ms_detect_, ms_track_, ms_found_, ms_tracker_}; }

 private:
  TrackingSettings settings_;
  fishproj::LandmarkRoiOptions roi_;
  fishproj::Tracker tracker_;
  fishproj::DetectSchedule schedule_;
  std::map<int, fishproj::PersonRegion> next_;  ///< each followed track's next crop
  std::map<int, Eigen::Vector3d> up_;           ///< each track's last crop up (for fallback_up)
  std::map<int, fishproj::PoseFilter> filters_;
  std::size_t frames_ = 0, detector_frames_ = 0;
  double ms_detect_ = 0, ms_track_ = 0, ms_found_ = 0, ms_tracker_ = 0;
};

/// poses.json's document of one frame, with the detector and each person's score.
nlohmann::json frame_json(const std::string& source, const fishproj::io::CameraCalibration& calib,
                          const Worker& worker, const Settings& settings, const FrameOutput& f) {
  nlohmann::json doc =
      ex::poses_json(source, calib, worker.network_label(), worker.joint_names(), f.people);
  doc["runtime"] = settings.model_path.empty() ? ex::to_string(settings.runtime) : "opencv";
  if (settings.detect_spec.empty()) {
    doc["detector"] = nullptr;  // the boxes were given
  } else {
    const ex::DetectOptions& d = worker.detect_options();
    doc["detector"] = {{"name", worker.detector_name()},
                       {"spec", settings.detect_spec},
                       {"views", std::string(ex::to_string(d.views))},
                       {"rolls_deg", d.view.up ? std::vector<double>{} : d.view.rolls_deg}};
  }
  const auto score = [](double s) {
    return std::isfinite(s) ? nlohmann::json(s) : nlohmann::json(nullptr);
  };
  for (std::size_t i = 0; i < f.people.size(); ++i) {
    doc["people"][i]["score"] = score(f.scores[i]);
    doc["people"][i]["crop"] = f.people[i].roi ? "aligned" : "box";
    if (i < f.track_ids.size()) {
      doc["people"][i]["track_id"] = f.track_ids[i];
      doc["people"][i]["source"] = f.from_track[i] ? "track" : "detector";
      if (f.from_track[i]) doc["people"][i]["crop"] = "landmarks";
    }
  }
  if (!f.tracking.is_null()) doc["tracking"] = f.tracking;
  if (settings.detect.view.up) {
    const Eigen::Vector3d& up = *settings.detect.view.up;
    doc["up"] = {up.x(), up.y(), up.z()};
  } else {
    doc["up"] = nullptr;  // not known
  }
  if (!f.skipped.empty()) {
    doc["skipped"] = nlohmann::json::array();
    for (std::size_t i = 0; i < f.skipped.size(); ++i) {
      const fishproj::Box& b = f.skipped[i].box;
      doc["skipped"].push_back({{"box", {b.x, b.y, b.width, b.height}},
                                {"score", score(f.skipped_scores[i])},
                                {"reason", f.skipped[i].reason}});
    }
  }
  return doc;
}

/// The frame as RGB, checked against the camera's size.
cv::Mat to_rgb(const cv::Mat& bgr, const fishproj::io::CameraCalibration& calib) {
  if (bgr.cols != calib.width || bgr.rows != calib.height) {
    throw std::invalid_argument("the image is " + std::to_string(bgr.cols) + "x" +
                                std::to_string(bgr.rows) + ", the camera " +
                                std::to_string(calib.width) + "x" + std::to_string(calib.height));
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

/// The overlay of the image part only (a video's frames keep one size), BGR.
cv::Mat video_overlay(const cv::Mat& rgb, const fishproj::AnyCamera<double>& camera,
                      const std::vector<fishproj::PersonEstimate>& people) {
  const cv::Mat overlay = ex::draw_overlay(rgb, camera, people);
  cv::Mat bgr;
  cv::cvtColor(overlay(cv::Rect(0, 0, rgb.cols, rgb.rows)), bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

void write_png(const std::string& path, const cv::Mat& rgb) {
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  if (!cv::imwrite(path, bgr)) throw std::runtime_error("cannot write '" + path + "'");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Absolute 3D human poses in fisheye images, videos and folders of images"};
  // An option given twice takes its last value (a wrapper script's defaults, then the user's).
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  std::string image_path, video_path, images_dir, camera_path, boxes_path, out_path;
  std::string projection_name = "hybrid", overlay_path, crops_dir, overlay_video_path;
  std::string views_name = "auto";
  Settings s;
  s.network_name = "full";
  s.model_dir = FISHPROJ_MODEL_DIR;
  double threshold_deg = 110.0, view_resolution = 0, tilt_deg = 0, images_fps = 10;
  double min_presence = fishproj::PeopleOptions().min_presence;
  std::string up_text;
  int camera_index = 0, threads = 0, network_threads = 1;
  std::string runtime_name = ex::to_string(s.runtime);
  std::size_t max_frames = 0;
  bool verbose = false;
  auto* image_opt = app.add_option("--image", image_path, "input fisheye image");
  auto* video_opt = app.add_option("--video", video_path, "input fisheye video (JSON lines out)");
  auto* images_opt =
      app.add_option("--images", images_dir, "folder of fisheye images, one frame each");
  app.add_option("--camera", camera_path, "calibration file (basalt JSON, Kalibr or OpenCV YAML)")
      ->required();
  app.add_option("--camera-index", camera_index, "camera of a multi-camera file")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  auto* boxes_opt = app.add_option("--boxes", boxes_path, "JSON list of [x, y, w, h] person boxes");
  auto* detect_opt = app.add_option("--detect", s.detect_spec,
                                    std::string("find the people: ") + ex::detector_specs());
  app.add_option("--views", views_name,
                 "where --detect looks: panorama, pinhole, raw, or auto (panorama where the "
                 "world's up is known, pinhole where it is not)")
      ->check(CLI::IsMember({"auto", "panorama", "pinhole", "raw"}))
      ->capture_default_str();
  double pinhole_fov = fishproj::ViewOptions().pinhole_fov_deg;
  app.add_option("--pinhole-fov", pinhole_fov, "the pinhole views' field of view, degrees")
      ->capture_default_str();
  app.add_option("--view-resolution", view_resolution,
                 "the views' pixels per radian (0: the lens's own on its axis)")
      ->check(ex::finite_non_negative())
      ->capture_default_str();
  auto* up_opt = app.add_option(
      "--up", up_text,
      "the world's up direction in the camera's frame (x right, y down, z forward), X,Y,Z: the "
      "views are levelled by it and the box crops keep it up (default: not known)");
  auto* tilt_opt = app.add_option(
      "--tilt", tilt_deg,
      "shorthand for --up: the camera's optical axis this many degrees below the horizon, "
      "-90 (looking straight up) to 90 (straight down), without roll");
  app.add_option("--min-presence", min_presence,
                 "poses whose presence score is below this, in [0, 1], are skipped")
      ->capture_default_str();
  std::string detect_size, detect_objectness = "auto";
  auto* detect_size_opt = app.add_option("--detect-size", detect_size,
                                         "--detect onnx: the model's input, W or WxH pixels (640)");
  auto* detect_class_opt =
      app.add_option("--detect-class", s.onnx_detector.class_index,
                     "--detect onnx: the person class (-1: the objectness alone)")
          ->capture_default_str();
  auto* detect_objectness_opt =
      app.add_option("--detect-objectness", detect_objectness,
                     "--detect onnx: rows with an object score after the box: auto (from the "
                     "output's layout: YOLOv5's [1, N, 5 + C] yes, YOLOv8's [1, 4 + C, N] no), "
                     "yes, no")
          ->capture_default_str();
  app.add_option("--out", out_path, "poses JSON to write (JSON lines for --video, --images)")
      ->required();
  app.add_option("--projection", projection_name, "ph, ef, ds, cc, ec or hybrid")
      ->capture_default_str();
  app.add_option("--threshold", threshold_deg, "hybrid threshold (MBBA, degrees)")
      ->check(ex::finite_positive())
      ->capture_default_str();
  app.add_option("--network", s.network_name, "BlazePose variant: lite, full, heavy")
      ->capture_default_str();
  app.add_option("--model-dir", s.model_dir, "folder of the BlazePose ONNX models")
      ->capture_default_str();
  app.add_option("--runtime", runtime_name,
                 ex::runtime_help() + " (--model and --detect onnx run in OpenCV DNN)")
      ->capture_default_str();
  app.add_option("--network-threads", network_threads,
                 "threads of one XNNPACK network run (its pthreadpool)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  auto* model_opt = app.add_option("--model", s.model_path, "a MeTRAbs-style ONNX model instead");
  app.add_option("--joint-names", s.joint_names_path, "--model's joint names, one a line")
      ->needs(model_opt);
  app.add_option("--model-size", s.model_size, "--model's square input size")
      ->needs(model_opt)
      ->capture_default_str();
  app.add_option("--model-margin", s.model_margin, "--model's crop margin around the box")
      ->needs(model_opt)
      ->check(ex::finite_non_negative())
      ->capture_default_str();
  app.add_option("--overlay", overlay_path, "--image: overlay PNG to write")->needs(image_opt);
  app.add_option("--crops", crops_dir, "--image: folder to write each person's crop to")
      ->needs(image_opt);
  fishproj::AntiAlias anti_alias = fishproj::PersonOptions().warp.anti_alias;
  app.add_option("--anti-alias", anti_alias, "the crops' anti-aliasing: none, supersample, pyramid")
      ->transform(CLI::CheckedTransformer(ex::anti_alias_names(), CLI::ignore_case))
      ->capture_default_str();
  app.add_flag("--verbose", verbose, "print the time of each stage per person");
  app.add_option("--threads", threads,
                 "streams: frames in parallel; --image: OpenCV's threads (0: all cores)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--max-frames", max_frames, "streams: at most this many frames (0: all)")
      ->capture_default_str();
  app.add_option("--fps", images_fps, "--images: frames per second, for time_s")
      ->check(ex::finite_positive())
      ->capture_default_str();
  auto* overlay_video_opt =
      app.add_option("--overlay-video", overlay_video_path,
                     "streams: overlay video to write (.mp4: mp4v, .avi: MJPG)");
  std::string tracking_name = "on", smooth_name = "on";
  TrackingSettings tracking_settings;
  auto* tracking_opt =
      app.add_option(
             "--tracking", tracking_name,
             "streams: follow people from frame to frame (each next crop from the landmarks, the "
             "detector when a track is lost and every --detect-interval frames, track ids), on or "
             "off")
          ->capture_default_str();
  auto* interval_opt =
      app.add_option("--detect-interval", tracking_settings.detect_interval,
                     "--tracking on: the detector runs at least every N frames (1: every frame)")
          ->capture_default_str();
  auto* smooth_opt =
      app.add_option("--smooth", smooth_name,
                     "--tracking on: One Euro filter on each track's root_mm "
                     "(0.1 Hz, beta 4, 1 Hz in m) and its joints' xyz_mm around it "
                     "(MediaPipe's world landmarks' 0.1 Hz, beta 40, 1 Hz), on or off")
          ->capture_default_str();
  FISHPROJ_CLI_PARSE(app, argc, argv);

  try {
    const int inputs =
        int(image_opt->count() > 0) + int(video_opt->count() > 0) + int(images_opt->count() > 0);
    if (inputs != 1) {
      throw std::invalid_argument("give exactly one of --image, --video, --images");
    }
    if ((boxes_opt->count() > 0) == (detect_opt->count() > 0)) {
      throw std::invalid_argument(
          "give exactly one of --boxes (person boxes in a file) and --detect (" +
          std::string(ex::detector_specs()) + ")");
    }
    if (!ex::is_onnx_spec(s.detect_spec) &&
        detect_size_opt->count() + detect_class_opt->count() + detect_objectness_opt->count() > 0) {
      throw std::invalid_argument(
          "--detect-size, --detect-class and --detect-objectness are for --detect onnx:FILE");
    }
    if (!detect_size.empty()) {
      std::tie(s.onnx_detector.input_width, s.onnx_detector.input_height) =
          ex::parse_input_size(detect_size);
    }
    s.onnx_detector.objectness = ex::parse_objectness(detect_objectness);
    const bool streaming = image_opt->count() == 0;
    if (!streaming && overlay_video_opt->count() > 0) {
      throw std::invalid_argument("--overlay-video is for --video and --images");
    }
    if (tracking_name != "on" && tracking_name != "off") {
      throw std::invalid_argument("--tracking must be on or off, not '" + tracking_name + "'");
    }
    if (smooth_name != "on" && smooth_name != "off") {
      throw std::invalid_argument("--smooth must be on or off, not '" + smooth_name + "'");
    }
    if (!streaming && tracking_opt->count() + interval_opt->count() + smooth_opt->count() > 0) {
      throw std::invalid_argument(
          "--tracking, --detect-interval and --smooth are for --video and --images (one image "
          "has no frames to follow people through)");
    }
    const bool tracking = streaming && tracking_name == "on";
    if (!tracking &&
        (interval_opt->count() > 0 || (smooth_opt->count() > 0 && smooth_name == "on"))) {
      throw std::invalid_argument("--detect-interval and --smooth on need --tracking on");
    }
    if (tracking_settings.detect_interval < 1) {
      throw std::invalid_argument("--detect-interval must be at least 1, not " +
                                  std::to_string(tracking_settings.detect_interval));
    }
    tracking_settings.smooth = tracking && smooth_name == "on";
    s.runtime = ex::parse_runtime(runtime_name);
    s.network_threads = network_threads;
    // Streams run frames in parallel, where OpenCV's own threads would compete with them; one
    // image runs the detector and the network on --threads of OpenCV's threads (0: all cores;
    // OpenCV's -1 is its default, one per core).
    cv::setNumThreads(streaming ? 1 : threads == 0 ? -1 : threads);
    // Camera.
    const auto calibrations = fishproj::io::read_calibration(camera_path);
    if (camera_index >= int(calibrations.size())) {
      throw std::invalid_argument(camera_path + " has " + std::to_string(calibrations.size()) +
                                  " camera(s); no --camera-index " + std::to_string(camera_index));
    }
    const fishproj::io::CameraCalibration& calib = calibrations[std::size_t(camera_index)];
    const fishproj::AnyCamera<double>& camera = calib.camera;
    // Options.
    fishproj::PersonOptions& person = s.people.person;
    person.rule = fishproj::HybridRule::degrees(threshold_deg);
    person.warp.anti_alias = anti_alias;
    std::string upper = projection_name;
    std::transform(upper.begin(), upper.end(), upper.begin(),
                   [](unsigned char c) { return char(std::toupper(c)); });
    if (upper != "HYBRID") person.projection = fishproj::parse_projection(upper);
    if (!(min_presence >= 0 && min_presence <= 1)) {
      throw std::invalid_argument("--min-presence must be in [0, 1], not " +
                                  std::to_string(min_presence));
    }
    s.people.min_presence = min_presence;
    s.detect.view.pixels_per_radian = view_resolution;
    if (!(pinhole_fov > 0 && pinhole_fov <= 170)) {
      throw std::invalid_argument("--pinhole-fov must be in (0, 170] degrees, not " +
                                  std::to_string(pinhole_fov));
    }
    s.detect.view.pinhole_fov_deg = pinhole_fov;
    if (up_opt->count() > 0 && tilt_opt->count() > 0) {
      throw std::invalid_argument("give at most one of --up and --tilt");
    }
    if (up_opt->count() > 0) s.detect.view.up = ex::parse_up(up_text);
    if (tilt_opt->count() > 0) {
      if (!(tilt_deg >= -90 && tilt_deg <= 90)) {
        throw std::invalid_argument("--tilt must be in [-90, 90] degrees, not " +
                                    std::to_string(tilt_deg));
      }
      s.detect.view.up = fishproj::up_for_tilt(tilt_deg * double(EIGEN_PI) / 180);
    }
    if (s.detect.view.up) s.up = s.detect.view.up->normalized();
    // A panorama is level where the world's up is known; where it is not, pinhole views hold a
    // person at any roll as well as at any other (measured, README).
    if (views_name == "auto") views_name = s.detect.view.up ? "panorama" : "pinhole";
    s.detect.views = ex::parse_detect_views(views_name);
    if (!boxes_path.empty()) s.boxes = ex::read_boxes(boxes_path);

    if (!streaming) {
      if (verbose) std::printf("OpenCV threads: %d\n", cv::getNumThreads());
      const cv::Mat bgr = cv::imread(image_path, cv::IMREAD_COLOR);
      if (bgr.empty()) throw std::invalid_argument("cannot read image '" + image_path + "'");
      const cv::Mat rgb = to_rgb(bgr, calib);
      Worker worker(s);
      const FrameOutput f = worker.run(rgb, camera, verbose);
      for (std::size_t i = 0; i < f.skipped.size(); ++i) {
        std::fprintf(stderr, "fishproj_pose: skipped %s: %s\n",
                     ex::box_text(f.skipped[i].box).c_str(), f.skipped[i].reason.c_str());
      }
      std::ofstream out(out_path);
      out << frame_json(image_path, calib, worker, s, f).dump(1) << "\n";
      if (!out) throw std::runtime_error("cannot write '" + out_path + "'");
      if (!crops_dir.empty()) {
        std::filesystem::create_directories(crops_dir);
        for (std::size_t i = 0; i < f.people.size(); ++i) {
          write_png(crops_dir + "/person_" + std::to_string(i) + ".png",
                    fishproj::interop::to_mat(f.people[i].crop_rgb.view()));
        }
      }
      if (!overlay_path.empty()) write_png(overlay_path, ex::draw_overlay(rgb, camera, f.people));
      for (std::size_t i = 0; i < f.people.size(); ++i) {
        const auto& p = f.people[i];
        char score[32] = "";
        if (std::isfinite(f.scores[i]))
          std::snprintf(score, sizeof score, ", score %.2f", f.scores[i]);
        std::printf("person %zu: %s crop (%s), MBBA %.1f deg, presence %.2f, root at %.2f m%s\n", i,
                    std::string(fishproj::short_name(p.projection)).c_str(),
                    p.roi ? "aligned" : "box", p.mbba_rad * 180 / double(EIGEN_PI),
                    p.prediction.presence, p.root_mm().norm() / 1000, score);
      }
      std::printf("%zu people -> %s%s%s\n", f.people.size(), out_path.c_str(),
                  overlay_path.empty() ? "" : ", ", overlay_path.c_str());
      return 0;
    }

    // Streams. The source opens first: an empty folder or an unreadable video is an error
    // before any model is loaded; one worker is built here so that a missing model is one too.
    std::unique_ptr<ex::stream::FrameSource> source;
    if (!video_path.empty()) {
      source = std::make_unique<ex::stream::VideoSource>(video_path, max_frames);
    } else {
      source = std::make_unique<ex::stream::FolderSource>(images_dir, images_fps, max_frames);
    }
    auto first = std::make_unique<Worker>(s);
    tbb::enumerable_thread_specific<std::unique_ptr<Worker>> workers(
        [&s] { return std::make_unique<Worker>(s); });
    std::unique_ptr<Following> following;
    if (tracking) {
      following = std::make_unique<Following>(
          tracking_settings, landmark_roi_options(first->joint_names(), first->crop_margin()));
    }
    workers.local() = std::move(first);
    const bool want_overlay = !overlay_video_path.empty();
    const auto process = [&](const ex::stream::Frame& frame) {
      const cv::Mat rgb = to_rgb(frame.bgr, calib);
      Worker& worker = *workers.local();
      const FrameOutput f = following ? following->frame(rgb, camera, frame.time_s, workers)
                                      : worker.run(rgb, camera, false);
      ex::stream::FrameResult r;
      r.json = frame_json(frame.source, calib, worker, s, f);
      if (want_overlay) r.overlay_bgr = video_overlay(rgb, camera, f.people);
      return r;
    };
    std::ofstream out(out_path);
    if (!out) throw std::runtime_error("cannot write '" + out_path + "'");
    cv::VideoWriter video;
    if (want_overlay) {
      const std::string ext = std::filesystem::path(overlay_video_path).extension().string();
      const int fourcc = ext == ".avi" ? cv::VideoWriter::fourcc('M', 'J', 'P', 'G')
                                       : cv::VideoWriter::fourcc('m', 'p', '4', 'v');
      if (!video.open(overlay_video_path, fourcc, source->fps(),
                      cv::Size(calib.width, calib.height))) {
        throw std::runtime_error("cannot write video '" + overlay_video_path + "'");
      }
    }
    const bool terminal = isatty(fileno(stderr)) != 0;
    ex::stream::Progress progress(source->size(), terminal);
    const auto write = [&](const ex::stream::FrameResult& r) {
      out << ex::stream::frame_line(r).dump() << "\n";
      if (!out) throw std::runtime_error("cannot write '" + out_path + "'");
      if (!r.json.empty() && r.json.contains("skipped")) {
        for (const auto& w : r.json["skipped"]) {
          progress.message("frame " + std::to_string(r.index) + ": skipped " + w["box"].dump() +
                           ": " + w["reason"].get<std::string>());
        }
      }
      if (want_overlay) {
        // A frame without a result keeps the video's timing: its pixels, or black.
        if (!r.overlay_bgr.empty()) {
          video.write(r.overlay_bgr);
        } else {
          video.write(cv::Mat(calib.height, calib.width, CV_8UC3, cv::Scalar(0, 0, 0)));
        }
      }
    };
    const auto summary =
        ex::stream::run_stream(*source, process, write, threads, &progress, following != nullptr);
    progress.finish();
    std::printf("%zu frames (%zu with errors) in %.2f s, %.2f frames/s -> %s%s%s\n", summary.frames,
                summary.errors, summary.seconds,
                summary.seconds > 0 ? double(summary.frames) / summary.seconds : 0.0,
                out_path.c_str(), want_overlay ? ", " : "", overlay_video_path.c_str());
    if (following && following->frames() > 0) {
      const std::size_t nd = following->detector_frames(), n = following->frames();
      const auto t = following->times_ms();
      const auto per = [](double ms, std::size_t k) { return k > 0 ? ms / double(k) : 0.0; };
      std::printf(
          "tracking: the detector ran on %zu of %zu frames; wall time a frame: detector beside "
          "the tracks' crops %.1f ms (on its frames), tracks' crops alone %.1f ms (on the "
          "others), detected people's crops %.1f ms, tracker and next crops %.2f ms\n",
          nd, n, per(t[0], nd), per(t[1], n - nd), per(t[2], n), per(t[3], n));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fishproj_pose: %s\n", e.what());
    return 1;
  }
  return 0;
}
