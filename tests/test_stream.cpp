// The frame streams of fishproj_pose (examples/common/stream.hpp) with a fake per-frame
// function instead of the network: order, threads, broken frames, the sources' errors and the
// progress display; and the detector factory (examples/common/detector_factory.hpp).
#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "detector_factory.hpp"
#include "stream.hpp"

namespace {

namespace stream = fishproj::examples::stream;
namespace fs = std::filesystem;

/// `n` frames of 8 x 8 pixels, frame i filled with the value i.
class CountingSource : public stream::FrameSource {
 public:
  explicit CountingSource(std::size_t n) : n_(n) {}
  bool next(stream::Frame& f) override {
    if (i_ >= n_) return false;
    f.index = i_;
    f.time_s = double(i_) / 10;
    f.source = "frame" + std::to_string(i_);
    f.bgr = cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(double(i_)));
    ++i_;
    return true;
  }
  std::size_t size() const override { return n_; }
  double fps() const override { return 10; }

 private:
  std::size_t n_, i_ = 0;
};

/// A fresh empty folder under the test output folder.
fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(FISHPROJ_TEST_OUTPUT_DIR) / "stream" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

/// The message of what `f` throws as E ("" where it throws nothing).
template <class E, class F>
std::string thrown(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "";
}

/// Runs a 20-frame stream whose per-frame work takes longest for the first frames (so that they
/// finish last with 2 threads) and returns its lines; `max_running` gets the most frames that
/// were in the per-frame work at once.
std::vector<std::string> run_counting(int threads, int& max_running) {
  CountingSource source(20);
  std::atomic<int> running{0}, most{0};
  std::vector<std::string> lines;
  const auto process = [&](const stream::Frame& f) {
    const int now = ++running;
    for (int m = most; now > m && !most.compare_exchange_weak(m, now);) {
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2 * (20 - int(f.index))));
    stream::FrameResult r;
    r.json["value"] = int(f.bgr.at<cv::Vec3b>(0, 0)[0]);
    --running;
    return r;
  };
  const auto summary = stream::run_stream(
      source, process,
      [&](const stream::FrameResult& r) { lines.push_back(stream::frame_line(r).dump()); },
      threads);
  EXPECT_EQ(summary.frames, 20u);
  EXPECT_EQ(summary.errors, 0u);
  max_running = most;
  return lines;
}

/// 20 frames give 20 lines in frame order, each with its frame's index, time and result, and
/// the same lines with 1 and with 2 threads; with 2 threads two frames were in the work at once
/// (the first frames sleep longest, so they also finished out of order), with 1 never.
TEST(Stream, TwentyFramesInOrderTheSameWithOneAndTwoThreads) {
  int most1 = 0, most2 = 0;
  const auto one = run_counting(1, most1);
  const auto two = run_counting(2, most2);
  ASSERT_EQ(one.size(), 20u);
  for (std::size_t i = 0; i < one.size(); ++i) {
    const auto line = nlohmann::json::parse(one[i]);
    EXPECT_EQ(line["frame"], i);
    EXPECT_DOUBLE_EQ(line["time_s"].get<double>(), double(i) / 10);
    EXPECT_EQ(line["value"], int(i));
    EXPECT_FALSE(line.contains("error"));
  }
  EXPECT_EQ(one, two);
  EXPECT_EQ(most1, 1);
  EXPECT_EQ(most2, 2);
}

/// With in_order (a tracker's frames), the per-frame work sees one frame at a time, in frame
/// order, also with 2 threads, and the same lines come out; a tbb::parallel_for inside it runs
/// on both of the stream's threads (a frame's people in parallel).
TEST(Stream, InOrderWorkSeesOneFrameAtATimeInOrder) {
  for (const int threads : {1, 2}) {
    CountingSource source(12);
    std::atomic<int> running{0}, most{0}, inner{0}, most_inner{0};
    std::vector<std::size_t> seen;
    std::vector<std::string> lines;
    const auto count = [](std::atomic<int>& now, std::atomic<int>& max) {
      const int n = ++now;
      for (int m = max; n > m && !max.compare_exchange_weak(m, n);) {
      }
    };
    const auto process = [&](const stream::Frame& f) {
      count(running, most);
      seen.push_back(f.index);
      std::this_thread::sleep_for(std::chrono::milliseconds(2 * (12 - int(f.index))));
      tbb::parallel_for(0, 2, [&](int) {
        count(inner, most_inner);
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        --inner;
      });
      stream::FrameResult r;
      r.json["value"] = int(f.bgr.at<cv::Vec3b>(0, 0)[0]);
      --running;
      return r;
    };
    stream::run_stream(
        source, process,
        [&](const stream::FrameResult& r) { lines.push_back(stream::frame_line(r).dump()); },
        threads, nullptr, true);
    ASSERT_EQ(lines.size(), 12u) << threads << " threads";
    for (std::size_t i = 0; i < lines.size(); ++i) {
      EXPECT_EQ(seen[i], i);
      EXPECT_EQ(nlohmann::json::parse(lines[i])["value"], int(i));
    }
    EXPECT_EQ(most, 1) << threads << " threads";
    EXPECT_EQ(most_inner, threads);
  }
}

/// A folder's files in name order; one that is not an image is a frame with an error (reported,
/// handed on as a line with "error") and the stream goes on; so is a frame whose work throws.
TEST(Stream, BrokenFramesAreReportedAndTheStreamGoesOn) {
  const fs::path dir = fresh_dir("broken");
  for (int i = 0; i < 5; ++i) {
    cv::imwrite((dir / ("f" + std::to_string(i) + ".png")).string(),
                cv::Mat(6, 6, CV_8UC3, cv::Scalar::all(10.0 * i)));
  }
  std::ofstream(dir / "f1b.png") << "not an image\n";
  std::ofstream(dir / ".hidden") << "left out\n";
  stream::FolderSource source(dir.string(), 2.0);
  ASSERT_EQ(source.size(), 6u);
  std::atomic<int> calls{0};
  const auto process = [&](const stream::Frame& f) {
    ++calls;
    if (fs::path(f.source).filename() == "f3.png") throw std::runtime_error("no people here");
    stream::FrameResult r;
    r.json["value"] = int(f.bgr.at<cv::Vec3b>(0, 0)[0]);
    return r;
  };
  std::vector<nlohmann::json> lines;
  std::FILE* log = std::tmpfile();
  ASSERT_NE(log, nullptr);
  stream::Progress progress(source.size(), false, log);
  const auto summary = stream::run_stream(
      source, process,
      [&](const stream::FrameResult& r) { lines.push_back(stream::frame_line(r)); }, 2, &progress);
  EXPECT_EQ(summary.frames, 6u);
  EXPECT_EQ(summary.errors, 2u);
  EXPECT_EQ(calls, 5);  // the unreadable file is not processed
  ASSERT_EQ(lines.size(), 6u);
  const std::vector<std::string> names{"f0.png", "f1.png", "f1b.png", "f2.png", "f3.png", "f4.png"};
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(lines[i]["frame"], i);
    EXPECT_DOUBLE_EQ(lines[i]["time_s"].get<double>(), double(i) / 2);
    if (i == 2 || i == 4) {
      EXPECT_EQ(fs::path(lines[i]["image"].get<std::string>()).filename(), names[i]);
      EXPECT_EQ(lines[i]["error"].get<std::string>(),
                i == 2 ? "cannot read image" : "no people here");
    } else {
      EXPECT_FALSE(lines[i].contains("error"));
    }
  }
  EXPECT_EQ(lines[3]["value"], 20);  // f2.png
  // Both errors are reported in the log, each naming the frame and the file.
  progress.finish();
  std::rewind(log);
  std::string text;
  for (int c; (c = std::fgetc(log)) != EOF;) text += char(c);
  std::fclose(log);
  EXPECT_NE(text.find("frame 2 (" + (dir / "f1b.png").string() + "): cannot read image"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("frame 4 (" + (dir / "f3.png").string() + "): no people here"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("6/6 frames, "), std::string::npos) << text;
}

/// An empty folder, a missing one, a missing video and a file that is no video are errors
/// that say so, before any frame.
TEST(Stream, EmptyFolderAndUnreadableVideoAreErrors) {
  const fs::path empty = fresh_dir("empty");
  std::ofstream(empty / ".only_hidden") << "\n";
  EXPECT_EQ(thrown<std::runtime_error>([&] { stream::FolderSource s(empty.string()); }),
            "folder '" + empty.string() + "' holds no file");
  EXPECT_EQ(thrown<std::runtime_error>([&] { stream::FolderSource s((empty / "no").string()); }),
            "cannot read folder '" + (empty / "no").string() + "': not a folder");
  const fs::path missing = empty / "missing.avi";
  EXPECT_EQ(thrown<std::runtime_error>([&] { stream::VideoSource s(missing.string()); }),
            "cannot read video '" + missing.string() + "': no such file");
  const fs::path text = fresh_dir("video") / "not_a_video.avi";
  std::ofstream(text) << "not a video\n";
  EXPECT_EQ(thrown<std::runtime_error>([&] { stream::VideoSource s(text.string()); }),
            "cannot read video '" + text.string() + "': OpenCV decodes no frame of it");
}

/// A video written by OpenCV (MJPG, 12 frames/s) reads back frame by frame with time_s =
/// index / 12, all 20 frames or the first --max-frames.
TEST(Stream, VideoFramesAndTimes) {
  const fs::path path = fresh_dir("video_ok") / "twenty.avi";
  {
    cv::VideoWriter w(path.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 12,
                      cv::Size(64, 48));
    ASSERT_TRUE(w.isOpened());
    for (int i = 0; i < 20; ++i) w.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar::all(12.0 * i)));
  }
  for (const std::size_t max : {std::size_t(0), std::size_t(7)}) {
    stream::VideoSource source(path.string(), max);
    const std::size_t want = max ? max : 20;
    EXPECT_EQ(source.size(), want);
    EXPECT_DOUBLE_EQ(source.fps(), 12);
    std::size_t n = 0;
    for (stream::Frame f; source.next(f); ++n) {
      EXPECT_EQ(f.index, n);
      EXPECT_DOUBLE_EQ(f.time_s, double(n) / 12);
      ASSERT_EQ(f.bgr.size(), cv::Size(64, 48));
      // MJPG is lossy; a flat frame comes back within a few grey levels.
      EXPECT_NEAR(f.bgr.at<cv::Vec3b>(20, 30)[1], 12.0 * double(n), 4.0);
    }
    EXPECT_EQ(n, want);
  }
}

/// An MJPG AVI written by OpenCV, 20 frames of 64 x 48 at 10 frames/s, frame i flat grey 12 i,
/// and its frames' chunks in the file (from the AVI index, 'idx1').
struct Avi {
  fs::path path;
  std::string bytes;
  struct Chunk {
    std::size_t header, data, size;  // positions in the file of the chunk and its data
    std::size_t index_entry;         // of its idx1 entry
  };
  std::vector<Chunk> frames;

  explicit Avi(const fs::path& p) : path(p) {
    {
      cv::VideoWriter w(p.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10,
                        cv::Size(64, 48));
      for (int i = 0; i < 20; ++i) w.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar::all(12.0 * i)));
    }
    std::ifstream in(p, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    const auto u32 = [&](std::size_t at) {
      return std::size_t(std::uint8_t(bytes[at])) | std::size_t(std::uint8_t(bytes[at + 1])) << 8 |
             std::size_t(std::uint8_t(bytes[at + 2])) << 16 |
             std::size_t(std::uint8_t(bytes[at + 3])) << 24;
    };
    const std::size_t movi = bytes.find("movi"), idx1 = bytes.rfind("idx1");
    const std::size_t entries = u32(idx1 + 4) / 16;
    for (std::size_t e = 0; e < entries; ++e) {
      const std::size_t entry = idx1 + 8 + 16 * e;
      if (bytes.compare(entry, 4, "00dc") != 0) continue;
      const std::size_t header = movi + u32(entry + 8);  // offsets from the 'movi' list's type
      frames.push_back({header, header + 8, u32(entry + 12), entry});
    }
  }
  /// Frame k's JPEG overwritten with bytes that are no JPEG (its size kept).
  void corrupt(int k) {
    const Chunk& c = frames[std::size_t(k)];
    bytes.replace(c.data, c.size, c.size, char(0x55));
  }
  /// Frame k marked dropped, as AVI writers do: an empty chunk (its bytes zeroed).
  void drop(int k) {
    const Chunk& c = frames[std::size_t(k)];
    for (std::size_t at : {c.header + 4, c.index_entry + 12}) bytes.replace(at, 4, 4, '\0');
    bytes.replace(c.data, c.size, c.size, '\0');
  }
  void save() const { std::ofstream(path, std::ios::binary) << bytes; }
};

/// The lines run_stream() makes of a video, the per-frame work reading each frame's grey value.
std::vector<nlohmann::json> stream_lines(stream::VideoSource& source, std::string* log = nullptr) {
  std::vector<nlohmann::json> lines;
  std::FILE* out = std::tmpfile();
  stream::Progress progress(source.size(), false, out);
  const auto process = [](const stream::Frame& f) {
    stream::FrameResult r;
    r.json["value"] = int(f.bgr.at<cv::Vec3b>(20, 30)[1]);
    return r;
  };
  stream::run_stream(
      source, process,
      [&](const stream::FrameResult& r) { lines.push_back(stream::frame_line(r)); }, 2, &progress);
  std::rewind(out);
  std::string text;
  for (int c; (c = std::fgetc(out)) != EOF;) text += char(c);
  std::fclose(out);
  if (log) *log = text;
  return lines;
}

/// An MJPG video with corrupt frames (the first and one in the middle): each is an error line,
/// reported, and the frames after it are still read and processed, with their own times.
TEST(Stream, CorruptFramesAreErrorsAndTheVideoGoesOn) {
  Avi avi(fresh_dir("video_corrupt") / "corrupt.avi");
  ASSERT_EQ(avi.frames.size(), 20u);
  avi.corrupt(0);
  avi.corrupt(10);
  avi.save();
  stream::VideoSource source(avi.path.string());
  EXPECT_EQ(source.size(), 20u);
  std::string log;
  const auto lines = stream_lines(source, &log);
  ASSERT_EQ(lines.size(), 20u);
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_EQ(lines[i]["frame"], i);
    EXPECT_NEAR(lines[i]["time_s"].get<double>(), double(i) / 10, 1e-9) << i;
    if (i == 0 || i == 10) {
      EXPECT_EQ(lines[i]["error"], "cannot decode the frame (OpenCV's read failed)") << i;
      EXPECT_NE(
          log.find("frame " + std::to_string(i) + " (" + avi.path.string() + "): cannot decode"),
          std::string::npos)
          << log;
    } else {
      ASSERT_FALSE(lines[i].contains("error")) << i;
      EXPECT_NEAR(lines[i]["value"].get<int>(), 12.0 * double(i), 4.0) << i;  // MJPG is lossy
    }
  }
}

/// A frame the AVI marks dropped (an empty chunk) is no error: the next frame comes at its own
/// time, the container's (11 / 10 s for the frame after the 11th), not index / frame rate.
TEST(Stream, TimesComeFromTheContainer) {
  Avi avi(fresh_dir("video_dropped") / "dropped.avi");
  avi.drop(10);
  avi.save();
  stream::VideoSource source(avi.path.string());
  const auto lines = stream_lines(source);
  ASSERT_EQ(lines.size(), 19u);
  for (std::size_t i = 0; i < 19; ++i) {
    ASSERT_FALSE(lines[i].contains("error")) << i;
    const double container_frame = i < 10 ? double(i) : double(i + 1);
    EXPECT_NEAR(lines[i]["time_s"].get<double>(), container_frame / 10, 1e-9) << i;
    EXPECT_NEAR(lines[i]["value"].get<int>(), 12.0 * container_frame, 4.0) << i;
  }
}

/// More failed reads in a row than the limit end the stream, with the failures reported and the
/// last one saying so, since the video announces more frames; within the limit it goes on.
TEST(Stream, TooManyFailuresInARowEndTheStream) {
  Avi avi(fresh_dir("video_failures") / "failures.avi");
  for (int k = 5; k < 10; ++k) avi.corrupt(k);
  avi.save();
  {
    stream::VideoSource source(avi.path.string(), 0, 3);
    const auto lines = stream_lines(source);
    ASSERT_EQ(lines.size(), 8u);
    for (std::size_t i = 5; i < 8; ++i) ASSERT_TRUE(lines[i].contains("error")) << i;
    EXPECT_EQ(lines[7]["error"],
              "cannot decode the frame (OpenCV's read failed); 3 reads in a row failed, the "
              "stream stops here (the video announces 20 frames)");
    // The failures' times go on a frame period apart after the last frame read.
    EXPECT_NEAR(lines[7]["time_s"].get<double>(), 0.7, 1e-9);
  }
  stream::VideoSource source(avi.path.string(), 0, 6);
  const auto lines = stream_lines(source);
  ASSERT_EQ(lines.size(), 20u);
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_EQ(lines[i].contains("error"), i >= 5 && i < 10) << i;
    EXPECT_NEAR(lines[i]["time_s"].get<double>(), double(i) / 10, 1e-9) << i;
  }
  EXPECT_NEAR(lines[10]["value"].get<int>(), 120, 4.0);
  EXPECT_THROW(stream::VideoSource(avi.path.string(), 0, 0), std::invalid_argument);
}

/// On a terminal the bar is redrawn in place ("\r", the bar, the count, frames/s); in a log
/// the lines are plain.
TEST(Stream, ProgressOnATerminalAndInALog) {
  for (const bool bar : {true, false}) {
    std::FILE* out = std::tmpfile();
    ASSERT_NE(out, nullptr);
    stream::Progress p(4, bar, out, 0.0);
    for (std::size_t i = 1; i <= 4; ++i) p.update(i);
    p.message("frame 1: a message");
    p.finish();
    std::rewind(out);
    std::string text;
    for (int c; (c = std::fgetc(out)) != EOF;) text += char(c);
    std::fclose(out);
    EXPECT_NE(text.find("4/4 frames, "), std::string::npos) << text;
    EXPECT_NE(text.find(" frames/s"), std::string::npos) << text;
    EXPECT_NE(text.find("frame 1: a message\n"), std::string::npos) << text;
    EXPECT_EQ(text.find('\r') != std::string::npos, bar) << text;
    EXPECT_EQ(text.find("[##############################] ") != std::string::npos, bar) << text;
  }
}

/// The detector factory: hog is built in; blazepose and onnx:FILE name a missing model file,
/// and else load it; anything else is unknown.
TEST(Stream, DetectorFactory) {
  using fishproj::examples::make_detector;
  EXPECT_EQ(make_detector("hog", "")->name(), "hog");
  const fs::path none = fresh_dir("no_models");
  EXPECT_EQ(thrown<std::runtime_error>([&] { make_detector("blazepose", none.string()); }),
            "detector model '" + none.string() +
                "/blazepose_detector.onnx' not found; make it with: bash scripts/setup_models.sh");
  EXPECT_EQ(thrown<std::runtime_error>([&] { make_detector("onnx:/no/such.onnx", ""); }),
            "detector model '/no/such.onnx' not found");
  // scripts/test.sh makes the models first.
  ASSERT_TRUE(fs::exists(std::string(FISHPROJ_MODEL_DIR) + "/blazepose_detector.onnx"))
      << "run bash scripts/setup_models.sh";
  EXPECT_EQ(make_detector("blazepose", FISHPROJ_MODEL_DIR)->name(), "blazepose");
  // Any ONNX file loads; whether its output has the documented layout shows when it runs.
  EXPECT_EQ(
      make_detector("onnx:" + std::string(FISHPROJ_MODEL_DIR) + "/blazepose_detector.onnx", "")
          ->name(),
      "onnx");
  const fs::path junk = fresh_dir("junk_model") / "junk.onnx";
  std::ofstream(junk) << "not a model";
  EXPECT_THROW(make_detector("onnx:" + junk.string(), ""), std::runtime_error);
  EXPECT_EQ(thrown<std::invalid_argument>([&] { make_detector("onnx:", ""); }),
            "--detect onnx:FILE needs a file name");
  EXPECT_EQ(thrown<std::invalid_argument>([&] { make_detector("yolo", ""); }),
            "unknown detector 'yolo' (known: hog, blazepose or onnx:FILE)");
}

}  // namespace
