// fishproj_make_sample: the sample fisheye image of fishproj_pose, made from opencv-doc's
// basketball1.png (a pinhole photo of 60 degrees horizontal field of view, see
// examples/common/sample.hpp) rotated about the camera centre into the mv_2p4mp_195 lens, with
// its camera file and person boxes; with --video, the sample stream: opencv-doc's vtest.avi
// (people walking, filmed from above) re-rendered into the same lens looking down at the scene;
// and, with --experiment, the consistency experiment's table (Markdown) and the picture of the
// five crops at the widest angle.
//
//   fishproj_make_sample --out data/sample            # basketball_ds.png, camera.json, boxes.json
//   fishproj_make_sample --video vtest_ds.avi --frames 40
//   fishproj_make_sample --experiment --table t.md --picture crops.png [--network full]
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fishproj/interop/opencv.hpp>
#include <fishproj/io/formats.hpp>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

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

void make_sample(const cv::Mat& rgb, const std::string& dir) {
  std::filesystem::create_directories(dir);
  const Eigen::Matrix3d R = sample::sample_rotation();
  const auto fish = sample::render_fisheye(fishproj::interop::view<const std::uint8_t>(rgb), R);
  write_png(dir + "/basketball_ds.png", fishproj::interop::to_mat(fish.view()));
  fishproj::io::CameraCalibration calib;
  calib.camera = sample::fisheye_camera();
  calib.width = sample::fisheye_size().x();
  calib.height = sample::fisheye_size().y();
  fishproj::io::write_calibration(dir + "/camera.json", {calib});
  nlohmann::json boxes = nlohmann::json::array();
  for (const fishproj::Box& photo_box : {sample::full_view_box(), sample::close_up_box()}) {
    const fishproj::Box b = sample::fisheye_box(photo_box, R);
    const auto r = [](double v) { return std::round(v * 10) / 10; };
    boxes.push_back({r(b.x), r(b.y), r(b.width), r(b.height)});
  }
  std::ofstream(dir + "/boxes.json") << boxes.dump() << "\n";
  std::printf("%s/basketball_ds.png, camera.json, boxes.json %s\n", dir.c_str(),
              boxes.dump().c_str());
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The sample fisheye image of fishproj_pose and its consistency experiment"};
  std::string photo_path = sample::kPhotoPath, out_dir = "data/sample", table, picture;
  std::string model_dir = FISHPROJ_MODEL_DIR, network = "full";
  std::string video_in = kVideoPath, video_out;
  int frames = 40;
  double tilt_deg = 20, pan_deg = 40;
  bool run_experiment = false;
  app.add_option("--photo", photo_path, "the photo")->capture_default_str();
  app.add_option("--out", out_dir, "folder of the sample")->capture_default_str();
  app.add_flag("--experiment", run_experiment, "run the consistency experiment instead");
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
  CLI11_PARSE(app, argc, argv);
  try {
    cv::setNumThreads(1);
    if (!video_out.empty()) {
      make_video(video_in, video_out, frames, tilt_deg, pan_deg);
      return 0;
    }
    const cv::Mat rgb = read_photo(photo_path);
    if (run_experiment) {
      experiment(rgb, model_dir, network, anti_alias, table, picture);
    } else {
      make_sample(rgb, out_dir);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fishproj_make_sample: %s\n", e.what());
    return 1;
  }
  return 0;
}
