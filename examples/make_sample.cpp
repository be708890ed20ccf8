// fishproj_make_sample: the sample fisheye images of fishproj_pose, made from opencv-doc's
// photos (pinhole photos of 60 degrees horizontal field of view, see
// examples/common/sample.hpp) rotated about the camera centre into fisheye lenses, with their
// camera files and person boxes: basketball1.png in the mv_2p4mp_195 lens, level, and
// basketball2.png in the mv_5p1mp_185 lens looking straight down from a ceiling; with --video,
// the sample stream: opencv-doc's vtest.avi (people walking, filmed from above) re-rendered into
// the first lens looking down at the scene; with --experiment, the consistency experiment's
// table (Markdown) and the picture of the five crops at the widest angle; with --rolled, the
// rolled consistency experiment's table (box and aligned crops, means over box jitters); with
// --detection-study, the detection tables: per scene (the two samples and a ceiling camera
// seeing 8 people), detector, view set and orientation, the views, the people found once, the
// duplicates and the time, and the merging rules compared on the same detections.
//
//   fishproj_make_sample --out data/sample   # basketball_ds.png, camera.json, boxes.json,
//                                            # ceiling_ds.png, ceiling_camera.json,
//                                            ceiling_boxes.json
//   fishproj_make_sample --video vtest_ds.avi --frames 40
//   fishproj_make_sample --experiment --table t.md --picture crops.png [--network full]
//   fishproj_make_sample --rolled --table rolled.md [--network full]
//   fishproj_make_sample --detection-study --table detection.md
#include <CLI/CLI.hpp>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fishproj/interop/opencv.hpp>
#include <fishproj/io/formats.hpp>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <tuple>
#include <vector>

#include "blazepose_detector.hpp"
#include "cli.hpp"
#include "consistency.hpp"
#include "crop_network.hpp"
#include "sample.hpp"

#ifndef FISHPROJ_MODEL_DIR
#define FISHPROJ_MODEL_DIR "models"
#endif

namespace {

namespace sample = fishproj::examples::sample;

cv::Mat read_photo(const std::string& path) {
  const cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);  // grey -> 3 equal channels
  if (bgr.empty()) {
    throw std::invalid_argument("cannot read the photo '" + path +
                                "' (Debian's opencv-doc package; bash scripts/setup.sh)");
  }
  if (bgr.cols != sample::kPhotoWidth || bgr.rows != sample::kPhotoHeight) {
    throw std::invalid_argument("the photo must be 640x480");
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

void write_png(const std::string& path, const cv::Mat& rgb) {
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  if (!cv::imwrite(path, bgr)) throw std::runtime_error("cannot write '" + path + "'");
}

/// One sample: `photo` in `lens` under R, with its camera file and the boxes of `photo_boxes`
/// (`name`.png, `prefix`camera.json, `prefix`boxes.json in `dir`).
void write_sample(const cv::Mat& photo, const sample::Lens& lens, const Eigen::Matrix3d& R,
                  const std::vector<fishproj::Box>& photo_boxes, const std::string& dir,
                  const std::string& name, const std::string& prefix) {
  const auto fish =
      sample::render_into(fishproj::interop::view<const std::uint8_t>(photo), lens, R);
  write_png(dir + "/" + name + ".png", fishproj::interop::to_mat(fish.view()));
  fishproj::io::CameraCalibration calib;
  calib.camera = lens.camera;
  calib.width = lens.size.x();
  calib.height = lens.size.y();
  fishproj::io::write_calibration(dir + "/" + prefix + "camera.json", {calib});
  nlohmann::json boxes = nlohmann::json::array();
  for (const fishproj::Box& photo_box : photo_boxes) {
    const fishproj::Box b = sample::fisheye_box_in(lens, photo_box, R);
    const auto r = [](double v) { return std::round(v * 10) / 10; };
    boxes.push_back({r(b.x), r(b.y), r(b.width), r(b.height)});
  }
  std::ofstream(dir + "/" + prefix + "boxes.json") << boxes.dump() << "\n";
  std::printf("%s/%s.png, %scamera.json, %sboxes.json %s\n", dir.c_str(), name.c_str(),
              prefix.c_str(), prefix.c_str(), boxes.dump().c_str());
}

void make_sample(const cv::Mat& rgb, const cv::Mat& ceiling_rgb, const std::string& dir) {
  std::filesystem::create_directories(dir);
  write_sample(rgb, sample::lens_named(sample::kLensName), sample::sample_rotation(),
               {sample::full_view_box(), sample::close_up_box()}, dir, "basketball_ds", "");
  write_sample(ceiling_rgb, sample::ceiling_lens(), sample::ceiling_rotation(),
               {sample::ceiling_left_box(), sample::ceiling_right_box()}, dir, "ceiling_ds",
               "ceiling_");
}

/// Where Debian's opencv-doc installs the video (768x576, 10 frames/s, 795 frames).
const char* kVideoPath = "/usr/share/doc/opencv-doc/examples/data/vtest.avi";

/// The video's frames as a pinhole camera: its field of view is not known; 60 degrees
/// horizontally is taken, as for the photo (fx = fy = 384 / tan 30 deg = 665.1 px).
fishproj::Pinhole<double> video_camera(int width, int height) {
  const double f = (width / 2.0) / std::tan(30.0 * double(EIGEN_PI) / 180.0);
  return fishproj::Pinhole<double>(Eigen::Vector4d(f, f, (width - 1) / 2.0, (height - 1) / 2.0));
}

/// R_fish_video: the fisheye's axis `tilt_deg` below the video camera's and turned `pan_deg`
/// to the right of it, without roll (its x axis stays level in the video's frame, as look_at()
/// makes it): the video's axis lies `tilt_deg` above the fisheye's and `pan_deg` to its left,
/// so the people walk through the fisheye's upper left, where they lean. The video's own frame
/// counts as level (its people stand upright in it), so the fisheye looks `tilt_deg` down:
/// fishproj_pose --tilt.
Eigen::Matrix3d video_rotation(double tilt_deg, double pan_deg) {
  const double t = tilt_deg * double(EIGEN_PI) / 180, p = pan_deg * double(EIGEN_PI) / 180;
  // The fisheye's axis in the video's frame (y down).
  return fishproj::look_at(
      Eigen::Vector3d(std::sin(p) * std::cos(t), std::sin(t), std::cos(p) * std::cos(t)));
}

/// The video, read from `path` or, where Debian installed it compressed, from `path`.gz
/// (unpacked next to `out` while it is opened).
cv::VideoCapture open_video(const std::string& path, const std::string& out) {
  std::string readable = path;
  if (!std::filesystem::exists(path) && std::filesystem::exists(path + ".gz")) {
    readable = out + ".source.avi";
    const std::string command = "gzip -dc '" + path + ".gz' > '" + readable + "'";
    if (std::system(command.c_str()) != 0) {
      throw std::runtime_error("cannot unpack '" + path + ".gz'");
    }
  }
  cv::VideoCapture capture;
  if (std::filesystem::exists(readable)) capture.open(readable);
  if (readable != path) std::filesystem::remove(readable);  // open already; the file can go
  if (!capture.isOpened()) {
    throw std::invalid_argument("cannot read the video '" + path +
                                "' (Debian's opencv-doc package; bash scripts/setup.sh)");
  }
  return capture;
}

/// The sample stream: `frames` frames of the video (0: all) rendered into the sample's lens
/// (the whole lens as the "crop" camera of each frame, as for the photo); MJPG in .avi, mp4v
/// otherwise, at the video's frame rate.
void make_video(const std::string& video_path, const std::string& out, int frames, double tilt_deg,
                double pan_deg) {
  const std::filesystem::path parent = std::filesystem::path(out).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
  cv::VideoCapture capture = open_video(video_path, out);
  double fps = capture.get(cv::CAP_PROP_FPS);
  if (!(fps > 0 && fps < 1000)) fps = 10;
  const Eigen::Vector2i size = sample::fisheye_size();
  const bool avi = std::filesystem::path(out).extension() == ".avi";
  cv::VideoWriter writer(out,
                         avi ? cv::VideoWriter::fourcc('M', 'J', 'P', 'G')
                             : cv::VideoWriter::fourcc('m', 'p', '4', 'v'),
                         fps, cv::Size(size.x(), size.y()));
  if (!writer.isOpened()) throw std::runtime_error("cannot write video '" + out + "'");
  fishproj::CropCamera<double> fish;
  fish.camera = sample::fisheye_camera();
  fish.R_crop_cam = video_rotation(tilt_deg, pan_deg);
  fish.width = size.x();
  fish.height = size.y();
  fish.projection = fishproj::Projection::kDoubleSphere;
  fishproj::WarpOptions options;
  options.anti_alias = fishproj::AntiAlias::kSupersample;
  int n = 0;
  for (cv::Mat bgr; (frames <= 0 || n < frames) && capture.read(bgr) && !bgr.empty(); ++n) {
    cv::Mat rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    const auto img = fishproj::warp_crop(fishproj::interop::view<const std::uint8_t>(rgb), fish,
                                         video_camera(rgb.cols, rgb.rows), options);
    cv::Mat fish_bgr;
    cv::cvtColor(fishproj::interop::to_mat(img.view()), fish_bgr, cv::COLOR_RGB2BGR);
    writer.write(fish_bgr);
  }
  if (n == 0) throw std::runtime_error("the video '" + video_path + "' has no frame");
  std::printf(
      "%s: %d frames of %dx%d at %.0f frames/s (fisheye %.0f deg down, %.0f deg to the "
      "right of the video's camera)\n",
      out.c_str(), n, size.x(), size.y(), fps, tilt_deg, pan_deg);
}

void experiment(const cv::Mat& rgb, const std::string& model_dir, const std::string& variant,
                fishproj::AntiAlias anti_alias, const std::string& table_path,
                const std::string& picture_path) {
  namespace consistency = fishproj::examples::consistency;
  fishproj::examples::BlazePoseNetwork net(model_dir, variant);
  const auto photo = fishproj::interop::view<const std::uint8_t>(rgb);
  const fishproj::PersonEstimate ref = consistency::reference(net, photo);
  const double widest = sample::widest_angle_deg();
  std::fprintf(stderr, "widest angle %.1f deg\n", widest);
  std::printf("the reference's own 2D joints lie up to %.1f photo px outside the box\n",
              consistency::outside_by(ref.uv_input, sample::full_view_box()));
  std::string table =
      "| angle | MBBA | method | MPJPE (mm) | A-MPJPE (mm) | 2D (photo px) | outside box (px) |\n"
      "|---|---|---|---|---|---|---|\n";
  std::vector<consistency::Row> last;
  for (const double angle : {0.0, 30.0, 60.0, widest, 75.0}) {
    std::fprintf(stderr, "angle %.1f deg\n", angle);
    fishproj::PersonOptions options;
    options.warp.anti_alias = anti_alias;
    const auto rows = consistency::run_angle(net, photo, ref, angle, options);
    for (const auto& row : rows) {
      char line[256];
      std::snprintf(line, sizeof line, "| %.1f°%s | %.1f° | %s | %.1f | %.1f | %.1f | %.1f |\n",
                    row.angle_deg, row.cut ? " (cut)" : "", row.mbba_deg, row.method.c_str(),
                    row.mpjpe, row.a_mpjpe, row.error_2d, row.outside_px);
      table += line;
    }
    if (angle == widest) last = rows;
  }
  std::printf("%s", table.c_str());
  if (!table_path.empty()) std::ofstream(table_path) << table;
  if (!picture_path.empty()) {
    // The five crops at the widest angle, with the network's 2D joints.
    const int tile = 256, gap = 4, band = 30;
    cv::Mat canvas(tile + band, 5 * (tile + gap) - gap, CV_8UC3, cv::Scalar(30, 30, 30));
    for (int i = 0; i < 5; ++i) {
      const auto& e = last[std::size_t(i)].estimate;
      cv::Mat crop = fishproj::interop::to_mat(e.crop_rgb.view()).clone();
      for (Eigen::Index j = 0; j < e.prediction.uv_crop.cols(); ++j) {
        cv::circle(crop, cv::Point2d(e.prediction.uv_crop(0, j), e.prediction.uv_crop(1, j)), 3,
                   cv::Scalar(255, 80, 60), cv::FILLED, cv::LINE_AA);
      }
      crop.copyTo(canvas(cv::Rect(i * (tile + gap), band, tile, tile)));
      char label[64];
      std::snprintf(label, sizeof label, "%s  %.0f mm", last[std::size_t(i)].method.c_str(),
                    last[std::size_t(i)].mpjpe);
      cv::putText(canvas, label, cv::Point(i * (tile + gap) + 6, 21), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                  cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    }
    write_png(picture_path, canvas);
  }
}

void rolled_experiment(const cv::Mat& rgb, const std::string& model_dir, const std::string& variant,
                       fishproj::AntiAlias anti_alias, const std::string& table_path) {
  namespace consistency = fishproj::examples::consistency;
  // The default runtime (XNNPACK where built; within 1e-4 of OpenCV DNN's outputs).
  const auto runtime = fishproj::examples::default_runtime();
  fishproj::examples::BlazePoseNetwork net(model_dir, variant, runtime);
  const fishproj::examples::BlazePoseDetector detector(model_dir + "/blazepose_detector.onnx", {},
                                                       runtime);
  const auto photo = fishproj::interop::view<const std::uint8_t>(rgb);
  const fishproj::PersonEstimate ref = consistency::reference(net, photo);
  // The detector on the photo: its best detection is the full-view person (checked).
  const auto found = detector.detect(rgb);
  if (found.empty() || fishproj::box_iou(found.front().box, sample::full_view_box()) < 0.5) {
    throw std::runtime_error("the detector does not find the photo's full-view person");
  }
  const std::array<Eigen::Vector2d, 2> keypoints{found.front().keypoints[0],
                                                 found.front().keypoints[1]};
  const double scatter = consistency::photo_scatter(net, photo, ref);
  std::printf(
      "the network's scatter on the photo (PH crops of the jittered boxes against the "
      "reference): %.1f mm MPJPE\n",
      scatter);
  fishproj::PersonOptions options;
  options.warp.anti_alias = anti_alias;
  std::string table =
      "| angle | roll | projection | box, image up | box, world up | aligned |\n"
      "|---|---|---|---:|---:|---:|\n";
  std::map<std::string, std::array<double, 3>> means;
  for (const double angle : {30.0, 60.0}) {
    for (const double roll : {0.0, 90.0, 180.0, 270.0}) {
      std::fprintf(stderr, "angle %.0f deg, roll %.0f deg\n", angle, roll);
      const auto rows = consistency::run_rolled(net, photo, ref, keypoints, angle, roll, options);
      for (std::size_t i = 0; i < rows.size(); i += 3) {
        // Each crop's mean MPJPE over the jitters, with its own scatter under them.
        char line[256];
        std::snprintf(line, sizeof line,
                      "| %.0f°%s | %.0f° | %s | %.1f (%.1f) | %.1f (%.1f) | %.1f (%.1f) |\n", angle,
                      rows[i].cut ? " (cut)" : "", roll,
                      std::string(fishproj::short_name(rows[i].projection)).c_str(), rows[i].mpjpe,
                      rows[i].scatter, rows[i + 1].mpjpe, rows[i + 1].scatter, rows[i + 2].mpjpe,
                      rows[i + 2].scatter);
        table += line;
        auto& m = means[std::string(fishproj::short_name(rows[i].projection))];
        for (std::size_t k = 0; k < 3; ++k) m[k] += rows[i + k].mpjpe / 8;
      }
    }
  }
  table += "\n| projection | box, image up | box, world up | aligned |\n|---|---:|---:|---:|\n";
  for (const fishproj::Projection p : fishproj::kProjections) {
    const auto& m = means[std::string(fishproj::short_name(p))];
    char line[128];
    std::snprintf(line, sizeof line, "| %s (mean of 8) | %.1f | %.1f | %.1f |\n",
                  std::string(fishproj::short_name(p)).c_str(), m[0], m[1], m[2]);
    table += line;
  }
  std::printf("%s", table.c_str());
  if (!table_path.empty()) std::ofstream(table_path) << table;
}

/// One scene of the detection study: a fisheye image, its lens, the world's up and the true
/// boxes of its people.
struct StudyScene {
  std::string name;
  sample::Lens lens;
  cv::Mat rgb;
  Eigen::Vector3d up;
  std::vector<fishproj::Box> truth;
};

/// The person of `truth` whose box centre's ray lies nearest `box`'s, within 12 deg; -1 for
/// none (a box on nobody).
int person_of(const StudyScene& scene, const fishproj::Box& box) {
  Eigen::Vector3d c;
  if (!scene.lens.camera.unproject(box.center(), c)) return -1;
  int best = -1;
  double nearest = 12 * EIGEN_PI / 180;
  for (std::size_t k = 0; k < scene.truth.size(); ++k) {
    Eigen::Vector3d t;
    if (!scene.lens.camera.unproject(scene.truth[k].center(), t)) continue;
    const double a = fishproj::angle_between(c, t);
    if (a < nearest) {
      nearest = a;
      best = int(k);
    }
  }
  return best;
}

struct Count {
  int found = 0, duplicates = 0, others = 0, lost = 0;
};

/// The people found once, the extra detections of one, the detections of nobody, and the
/// people some raw detection found that merging lost (merged into another person).
Count count(const StudyScene& scene, const std::vector<fishproj::examples::Detection>& raw,
            const std::vector<std::size_t>& kept) {
  std::vector<int> per(scene.truth.size(), 0), seen(scene.truth.size(), 0);
  Count c;
  for (const auto& d : raw) {
    const int k = person_of(scene, d.box);
    if (k >= 0) seen[std::size_t(k)] = 1;
  }
  for (const std::size_t i : kept) {
    const int k = person_of(scene, raw[i].box);
    if (k < 0) {
      ++c.others;
    } else {
      ++per[std::size_t(k)];
    }
  }
  for (std::size_t k = 0; k < per.size(); ++k) {
    c.found += per[k] > 0;
    c.duplicates += std::max(0, per[k] - 1);
    c.lost += seen[k] && !per[k];
  }
  return c;
}

void detection_study(const cv::Mat& rgb, const cv::Mat& ceiling_rgb, const std::string& model_dir,
                     double pixels_per_radian, const std::string& table_path) {
  namespace ex = fishproj::examples;
  const auto photo = fishproj::interop::view<const std::uint8_t>(rgb);
  std::vector<StudyScene> scenes;
  const auto mat = [](const fishproj::Image<std::uint8_t>& img) {
    return fishproj::interop::to_mat(img.view()).clone();
  };
  {
    const sample::Lens lens = sample::lens_named(sample::kLensName);
    const Eigen::Matrix3d R = sample::sample_rotation();
    scenes.push_back({"level sample (2 people)",
                      lens,
                      mat(sample::render_into(photo, lens, R)),
                      Eigen::Vector3d(0, -1, 0),
                      {sample::fisheye_box_in(lens, sample::full_view_box(), R, false),
                       sample::fisheye_box_in(lens, sample::close_up_box(), R, false)}});
  }
  {
    const sample::Lens lens = sample::ceiling_lens();
    const Eigen::Matrix3d R = sample::ceiling_rotation();
    scenes.push_back({"ceiling sample (2 people)",
                      lens,
                      mat(sample::render_into(
                          fishproj::interop::view<const std::uint8_t>(ceiling_rgb), lens, R)),
                      sample::ceiling_up(),
                      {sample::fisheye_box_in(lens, sample::ceiling_left_box(), R, false),
                       sample::fisheye_box_in(lens, sample::ceiling_right_box(), R, false)}});
  }
  {
    const sample::Lens lens = sample::ceiling_lens();
    const auto rotations = sample::ceiling_ring(8, 45);
    StudyScene s{"ceiling, 8 people at 8 rolls",
                 lens,
                 mat(sample::render_people(photo, lens, rotations)),
                 sample::ceiling_up(),
                 {}};
    for (const auto& R : rotations) {
      s.truth.push_back(sample::fisheye_box_in(lens, sample::full_view_box(), R));
    }
    scenes.push_back(s);
  }
  // BlazePose's detector in the default runtime (XNNPACK where built), as fishproj_pose runs it.
  const ex::BlazePoseDetector blazepose(model_dir + "/blazepose_detector.onnx", {},
                                        ex::default_runtime());
  const ex::HogDetector hog;
  struct Merge {
    const char* name;
    fishproj::MergeOptions options;
  };
  std::vector<Merge> merges;
  for (const double t : {0.3, 0.5, 0.7}) {
    fishproj::MergeOptions o;
    o.rule = fishproj::MergeRule::kSmallerBoxOverlap;
    o.min_overlap = t;
    merges.push_back({t == 0.3   ? "boxes, IoS > 0.3"
                      : t == 0.5 ? "boxes, IoS > 0.5"
                                 : "boxes, IoS > 0.7",
                      o});
  }
  for (const double share : {0.25, 0.5, 1.0}) {
    fishproj::MergeOptions o;
    o.rule = fishproj::MergeRule::kKeypointRays;
    o.max_center_share = share;
    o.max_radius_ratio = 2.0;
    merges.push_back({share == 0.25  ? "rays, 0.25 r, ratio 2"
                      : share == 0.5 ? "rays, 0.5 r, ratio 2"
                                     : "rays, 1 r, ratio 2",
                      o});
  }
  {
    fishproj::MergeOptions o;
    o.rule = fishproj::MergeRule::kKeypointRays;
    merges.push_back({"rays, 0.5 r, ratio 1.5", o});
  }
  std::vector<Count> merge_totals(merges.size() + 1);
  std::string table =
      "| scene | detector | views | up | views | people found | duplicates | others | "
      "time |\n|---|---|---|---|---:|---:|---:|---:|---:|\n";
  fishproj::WarpOptions warp;
  warp.anti_alias = fishproj::AntiAlias::kSupersample;
  for (const StudyScene& scene : scenes) {
    for (const bool use_hog : {false, true}) {
      const ex::Detector& detector = use_hog ? static_cast<const ex::Detector&>(hog) : blazepose;
      for (const auto& [set_name, set, fov] :
           {std::tuple{"panorama", ex::DetectViews::kPanorama, 90.0},
            std::tuple{"pinhole 90°", ex::DetectViews::kPinhole, 90.0},
            std::tuple{"pinhole 120°", ex::DetectViews::kPinhole, 120.0}}) {
        for (const bool known : {true, false}) {
          ex::DetectOptions o;
          o.views = set;
          o.view.pinhole_fov_deg = fov;
          o.view.pixels_per_radian = pixels_per_radian;
          if (known) {
            o.view.up = scene.up;
          } else {
            o.view.rolls_deg = ex::search_rolls(detector);
          }
          // HOG with 12 rolls through pinhole views: hundreds of views; left out.
          if (use_hog && !known && set == ex::DetectViews::kPinhole) continue;
          std::fprintf(stderr, "%s, %s, %s, up %s\n", scene.name.c_str(), detector.name().c_str(),
                       set_name, known ? "known" : "unknown");
          const auto start = std::chrono::steady_clock::now();
          const auto views = ex::detection_views(scene.lens.camera, scene.lens.size, o);
          const double layout_ms =
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                  .count();
          // The raw detections of every view, mapped back (what detect_fisheye() merges).
          const auto t0 = std::chrono::steady_clock::now();
          std::vector<ex::Detection> raw =
              ex::detect_in_views(detector, scene.rgb, scene.lens.camera, views, o);
          const double detect_ms =
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                  .count();
          std::vector<fishproj::MergeCandidate> candidates;
          for (ex::Detection& d : raw) {
            if (d.keypoints.size() >= 2) {
              d.roi =
                  fishproj::roi_from_keypoints(scene.lens.camera, d.keypoints[0], d.keypoints[1]);
            }
            candidates.push_back({d.box, d.score, d.roi});
          }
          for (std::size_t m = 0; m <= merges.size(); ++m) {
            std::vector<std::size_t> kept;
            if (m < merges.size()) {
              kept = fishproj::merge_people(candidates, merges[m].options);
            } else {
              // The former greedy IoU > 0.5, by falling score.
              std::vector<std::size_t> order(raw.size());
              std::iota(order.begin(), order.end(), std::size_t(0));
              std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
                return raw[a].score > raw[b].score;
              });
              for (const std::size_t i : order) {
                if (std::none_of(kept.begin(), kept.end(), [&](std::size_t k) {
                      return fishproj::box_iou(raw[k].box, raw[i].box) > 0.5;
                    })) {
                  kept.push_back(i);
                }
              }
            }
            const Count c = count(scene, raw, kept);
            merge_totals[m].found += c.found;
            merge_totals[m].duplicates += c.duplicates;
            merge_totals[m].others += c.others;
            merge_totals[m].lost += c.lost;
            if (m == 1) {  // the default
              char line[320];
              std::snprintf(
                  line, sizeof line, "| %s | %s | %s | %s | %zu | %d of %zu | %d | %d | %.1f s |\n",
                  scene.name.c_str(), detector.name().c_str(), set_name,
                  known ? "known" : (use_hog ? "12 rolls" : "not known"), views.size(), c.found,
                  scene.truth.size(), c.duplicates, c.others, (layout_ms + detect_ms) / 1000);
              table += line;
              std::fprintf(stderr, "%s", line);
            }
          }
        }
      }
    }
  }
  table +=
      "\n| merging | people found | duplicates | people merged into another | others |\n"
      "|---|---:|---:|---:|---:|\n";
  for (std::size_t m = 0; m <= merges.size(); ++m) {
    char line[256];
    std::snprintf(line, sizeof line, "| %s | %d | %d | %d | %d |\n",
                  m < merges.size() ? merges[m].name : "boxes, IoU > 0.5 (the former rule)",
                  merge_totals[m].found, merge_totals[m].duplicates, merge_totals[m].lost,
                  merge_totals[m].others);
    table += line;
  }
  std::printf("%s", table.c_str());
  if (!table_path.empty()) std::ofstream(table_path) << table;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The sample fisheye image of fishproj_pose and its consistency experiment"};
  std::string photo_path = sample::kPhotoPath, out_dir = "data/sample", table, picture;
  std::string model_dir = FISHPROJ_MODEL_DIR, network = "full";
  std::string video_in = kVideoPath, video_out;
  int frames = 40;
  double tilt_deg = 20, pan_deg = 40;
  bool run_experiment = false, run_rolled = false, run_detection = false;
  std::string ceiling_photo_path = sample::kCeilingPhotoPath;
  app.add_option("--photo", photo_path, "the photo")->capture_default_str();
  app.add_option("--ceiling-photo", ceiling_photo_path, "the ceiling sample's photo")
      ->capture_default_str();
  app.add_option("--out", out_dir, "folder of the sample")->capture_default_str();
  app.add_flag("--experiment", run_experiment, "run the consistency experiment instead");
  app.add_flag("--rolled", run_rolled, "run the rolled consistency experiment instead");
  app.add_flag("--detection-study", run_detection,
               "measure the view sets and the merging rules instead");
  double view_resolution = 0;
  app.add_option("--view-resolution", view_resolution,
                 "--detection-study: the views' pixels per radian (0: the lens's own on its axis)")
      ->check(fishproj::examples::finite_non_negative())
      ->capture_default_str();
  app.add_option("--table", table, "experiment: Markdown table to write");
  app.add_option("--picture", picture, "experiment: PNG of the crops at the widest angle");
  app.add_option("--model-dir", model_dir, "folder of the BlazePose models")->capture_default_str();
  app.add_option("--network", network, "lite, full or heavy")->capture_default_str();
  fishproj::AntiAlias anti_alias = fishproj::PersonOptions().warp.anti_alias;
  app.add_option("--anti-alias", anti_alias,
                 "experiment: the fisheye crops' anti-aliasing "
                 "(none, supersample, pyramid; the reference is supersampled)")
      ->transform(CLI::CheckedTransformer(fishproj::examples::anti_alias_names(), CLI::ignore_case))
      ->capture_default_str();
  app.add_option("--video", video_out, "make the sample stream instead (.avi: MJPG, else mp4v)");
  app.add_option("--video-source", video_in, "--video: the video to re-render")
      ->capture_default_str();
  app.add_option("--frames", frames, "--video: the number of frames (0: all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--tilt", tilt_deg, "--video: the fisheye's axis below the video camera's (deg)")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
  app.add_option("--pan", pan_deg, "--video: the fisheye's axis right of the video camera's (deg)")
      ->check(CLI::Range(-60.0, 60.0))
      ->capture_default_str();
  FISHPROJ_CLI_PARSE(app, argc, argv);
  try {
    cv::setNumThreads(1);
    if (!video_out.empty()) {
      make_video(video_in, video_out, frames, tilt_deg, pan_deg);
      return 0;
    }
    const cv::Mat rgb = read_photo(photo_path);
    if (run_experiment) {
      experiment(rgb, model_dir, network, anti_alias, table, picture);
    } else if (run_rolled) {
      rolled_experiment(rgb, model_dir, network, anti_alias, table);
    } else if (run_detection) {
      detection_study(rgb, read_photo(ceiling_photo_path), model_dir, view_resolution, table);
    } else {
      make_sample(rgb, read_photo(ceiling_photo_path), out_dir);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fishproj_make_sample: %s\n", e.what());
    return 1;
  }
  return 0;
}
