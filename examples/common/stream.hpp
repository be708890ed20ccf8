// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// Frame streams for fishproj_pose --video / --images: the frames of a video file or of the
/// files of a folder, processed in parallel with oneTBB and handed on in frame order, and a
/// progress display.
///
/// run_stream() is a tbb::parallel_pipeline of three stages: a serial in-order reader (one
/// thread decodes the video or reads the files, in order), the per-frame work in parallel (or
/// one frame at a time in frame order, for work that needs the frame before), and
/// a serial in-order writer that sees the results in frame order whatever order they finished
/// in. At most 2 x threads frames are in flight. A frame that cannot be read or decoded, or
/// whose work throws, becomes a result with an error and the stream goes on (a video's reader
/// gives up after VideoSource::kMaxFailuresInARow failed reads in a row); an error of the reader
/// itself (no such video) or of the writer ends it.
///
/// Per-thread state (cv::dnn::Net is not thread-safe) belongs in the per-frame function, e.g. a
/// tbb::enumerable_thread_specific of the network.
#pragma once

#include <tbb/info.h>
#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <opencv2/videoio/registry.hpp>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace fishproj::examples::stream {

/// One input frame: its index in the stream (from 0), its time, where it came from, and its
/// pixels (8-bit BGR, as OpenCV reads them) or why there are none.
struct Frame {
  std::size_t index = 0;
  double time_s = 0;
  std::string source;
  cv::Mat bgr;
  std::string error;  ///< non-empty where the frame could not be read
};

/// What the per-frame work made of a frame. `json` is the frame's line without "frame" and
/// "time_s" (run_stream() adds them); `overlay_bgr` an optional picture of it.
struct FrameResult {
  std::size_t index = 0;
  double time_s = 0;
  std::string source;
  nlohmann::json json = nlohmann::json::object();
  cv::Mat overlay_bgr;
  std::string error;  ///< non-empty for a frame that could not be read or processed
};

/// The frame's JSON line: `json` with "frame" and "time_s" first; for an error, the frame,
/// its time, its source and "error".
inline nlohmann::json frame_line(const FrameResult& r) {
  nlohmann::json line = nlohmann::json::object();
  line["frame"] = r.index;
  line["time_s"] = r.time_s;
  if (!r.error.empty()) {
    line["image"] = r.source;
    line["error"] = r.error;
    return line;
  }
  for (const auto& [key, value] : r.json.items()) line[key] = value;
  return line;
}

/// Frames in order, read from one thread at a time.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// Fills `frame` with the next frame; false at the end of the stream.
  virtual bool next(Frame& frame) = 0;
  /// The number of frames, 0 where it is not known.
  virtual std::size_t size() const = 0;
  /// Frames per second (for an output video).
  virtual double fps() const = 0;
};

/// \brief The frames of a video file through cv::VideoCapture (FFmpeg where OpenCV has it).
///
/// time_s is the container's timestamp of the frame (CAP_PROP_POS_MSEC with FFmpeg, which
/// reads it off the frame's presentation time: a frame the container leaves out, as AVI marks a
/// dropped one, leaves a gap in the times); index / the container's frame rate where the frame
/// has none or another back-end reads the video. `index` counts the stream's frames, read or
/// not.
///
/// A read that fails (a frame that cannot be decoded) becomes a frame with an error, and the
/// stream goes on, as long as a frame decodes within `max_failures` reads in a row (30 by
/// default); such a frame's time lies between its neighbours'. Failed reads that no decoded
/// frame follows are the end of the video, not errors, unless the container announced more
/// frames than were read by then: those reads are reported as errors, the last one saying that
/// the stream stops there.
class VideoSource : public FrameSource {
 public:
  /// The failed reads in a row after which the stream ends.
  static constexpr int kMaxFailuresInARow = 30;

  /// At most `max_frames` frames (0: all). \throws std::runtime_error for a missing file or
  /// one OpenCV cannot decode a first frame of within `max_failures` reads; std::invalid_argument
  /// for `max_failures` < 1.
  explicit VideoSource(const std::string& path, std::size_t max_frames = 0,
                       int max_failures = kMaxFailuresInARow)
      : path_(path), max_(max_frames), max_failures_(max_failures) {
    if (max_failures_ < 1) throw std::invalid_argument("VideoSource: max_failures must be >= 1");
    if (!std::filesystem::is_regular_file(path)) {
      throw std::runtime_error("cannot read video '" + path + "': no such file");
    }
    // FFmpeg where OpenCV has it: the other back-ends log their own errors on a non-video.
    const int api =
        cv::videoio_registry::hasBackend(cv::CAP_FFMPEG) ? int(cv::CAP_FFMPEG) : int(cv::CAP_ANY);
    if (!capture_.open(path, api)) {
      throw std::runtime_error("cannot read video '" + path + "': OpenCV decodes no frame of it");
    }
    // Only FFmpeg's CAP_PROP_POS_MSEC is the frame's own time (OpenCV's MJPEG reader gives the
    // next frame's).
    timestamps_ = capture_.getBackendName() == "FFMPEG";
    fps_ = capture_.get(cv::CAP_PROP_FPS);
    if (!(fps_ > 0 && fps_ < 1e4)) fps_ = 0;
    const double count = capture_.get(cv::CAP_PROP_FRAME_COUNT);
    announced_ = count > 0 && count < 1e9 ? std::size_t(count) : 0;
    count_ = announced_;
    if (max_ > 0) count_ = count_ > 0 ? std::min(count_, max_) : max_;
    if (!read_ahead() || held_.empty()) {
      throw std::runtime_error("cannot read video '" + path + "': OpenCV decodes no frame of it");
    }
  }

  bool next(Frame& frame) override {
    if (max_ > 0 && index_ >= max_) return false;
    if (pending_ == 0 && held_.empty() && (stop_ || !read_ahead())) return false;
    frame.index = index_;
    frame.source = path_;
    if (pending_ > 0) {
      // The failed reads before the held frame (or before the end), in order.
      ++failed_;
      --pending_;
      frame.bgr.release();
      frame.time_s = failed_time(failed_);
      frame.error = "cannot decode the frame (OpenCV's read failed)";
      if (stop_ && pending_ == 0) {
        frame.error += "; " + std::to_string(failed_) +
                       " reads in a row failed, the stream stops here (the video announces " +
                       std::to_string(announced_) + " frames)";
      }
      ++index_;
      return true;
    }
    frame.bgr = held_;
    held_.release();
    frame.time_s = std::isnan(held_time_) ? index_time(index_) : held_time_;
    frame.error.clear();
    last_time_ = frame.time_s;
    failed_ = 0;
    ++index_;
    return true;
  }
  std::size_t size() const override { return count_; }
  double fps() const override { return fps_ > 0 ? fps_ : 10.0; }

 private:
  /// Reads up to the next decodable frame into held_, counting the failed reads before it in
  /// pending_. False at the end; where the container announced more frames, the failed reads
  /// are kept as pending errors and the stream stops after them.
  bool read_ahead() {
    for (int failures = 0;;) {
      cv::Mat bgr;
      if (capture_.read(bgr) && !bgr.empty()) {
        held_ = bgr;
        held_time_ = container_time();
        pending_ = failures;
        run_ = failures;
        return true;
      }
      if (++failures >= max_failures_) {
        if (announced_ > 0 && index_ + std::size_t(failures) < announced_) {
          pending_ = failures;
          run_ = failures;
          held_time_ = std::numeric_limits<double>::quiet_NaN();
          stop_ = true;
          return true;
        }
        return false;
      }
    }
  }

  /// The frame just read's container time in seconds, NaN where it has none.
  double container_time() {
    if (!timestamps_) return std::numeric_limits<double>::quiet_NaN();
    const double ms = capture_.get(cv::CAP_PROP_POS_MSEC);
    // FFmpeg gives 0 for a frame without a timestamp: only the first frame's time may be 0.
    if (!std::isfinite(ms) || ms < 0 || (ms == 0 && decoded_ > 0)) {
      ++decoded_;
      return std::numeric_limits<double>::quiet_NaN();
    }
    ++decoded_;
    return ms / 1000;
  }

  double index_time(std::size_t index) const { return fps_ > 0 ? double(index) / fps_ : 0.0; }

  /// The time of the k-th (from 1) of the run_ failed reads after the last frame: evenly
  /// between the last frame's time and the next one's, or a frame period apart after the last.
  double failed_time(std::size_t k) const {
    const double period = fps_ > 0 ? 1.0 / fps_ : 0.0;
    const bool have_last = !std::isnan(last_time_);
    const bool have_next = !stop_ && !held_.empty() && !std::isnan(held_time_);
    if (have_last && have_next) {
      return last_time_ + double(k) * (held_time_ - last_time_) / double(run_ + 1);
    }
    if (have_last) return last_time_ + double(k) * period;
    if (have_next) return std::max(0.0, held_time_ - double(run_ + 1 - k) * period);
    return index_time(index_);
  }

  std::string path_;
  std::size_t max_;
  int max_failures_;
  cv::VideoCapture capture_;
  bool timestamps_ = false;
  double fps_ = 0;
  std::size_t count_ = 0, announced_ = 0, index_ = 0;
  cv::Mat held_;  ///< the next decoded frame
  double held_time_ = std::numeric_limits<double>::quiet_NaN();
  double last_time_ = std::numeric_limits<double>::quiet_NaN();  ///< of the last decoded frame
  int pending_ = 0;         ///< failed reads before held_ not handed on yet
  int run_ = 0;             ///< failed reads before held_ in all
  std::size_t failed_ = 0;  ///< failed reads handed on since the last decoded frame
  std::size_t decoded_ = 0;
  bool stop_ = false;  ///< the failed reads end the stream
};

/// The files of a folder in the order of their names, one frame each (cv::imread; a file it
/// cannot read is a frame with an error); time_s = index / `fps`. Hidden files (a name
/// starting with '.') and sub-folders are left out.
class FolderSource : public FrameSource {
 public:
  /// \throws std::runtime_error for a folder that cannot be listed or holds no file.
  explicit FolderSource(const std::string& dir, double fps = 1.0, std::size_t max_frames = 0)
      : fps_(fps > 0 ? fps : 1.0) {
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec)) {
      throw std::runtime_error("cannot read folder '" + dir + "': not a folder");
    }
    for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      if (name.empty() || name[0] == '.' || it->is_directory(ec)) continue;
      files_.push_back(it->path().string());
    }
    if (ec) throw std::runtime_error("cannot read folder '" + dir + "': " + ec.message());
    if (files_.empty()) throw std::runtime_error("folder '" + dir + "' holds no file");
    std::sort(files_.begin(), files_.end());
    if (max_frames > 0 && files_.size() > max_frames) files_.resize(max_frames);
  }

  bool next(Frame& frame) override {
    if (index_ >= files_.size()) return false;
    frame.index = index_;
    frame.time_s = double(index_) / fps_;
    frame.source = files_[index_];
    frame.bgr = cv::imread(frame.source, cv::IMREAD_COLOR);
    frame.error = frame.bgr.empty() ? "cannot read image" : "";
    ++index_;
    return true;
  }
  std::size_t size() const override { return files_.size(); }
  double fps() const override { return fps_; }

 private:
  double fps_;
  std::vector<std::string> files_;
  std::size_t index_ = 0;
};

/// Progress on a stream (stderr by default). On a terminal (`bar`), one line redrawn in place:
/// a bar (where the total is known), the frame count and the frames per second so far. Else,
/// for logs, a plain line every `period_s` seconds and one at the end (unless the last one
/// already said it). Not thread-safe: call it
/// from the writer stage only.
class Progress {
 public:
  Progress(std::size_t total, bool bar, std::FILE* out = stderr, double period_s = 5.0)
      : total_(total),
        bar_(bar),
        out_(out),
        period_s_(period_s),
        start_(Clock::now()),
        last_(start_) {}

  /// `done` frames are finished.
  void update(std::size_t done) {
    done_ = done;
    const auto now = Clock::now();
    if (bar_) {
      // Redraw at most 10 times a second.
      if (done_ != total_ && now - last_ < std::chrono::milliseconds(100)) return;
      last_ = now;
      draw();
    } else if (std::chrono::duration<double>(now - last_).count() >= period_s_) {
      last_ = now;
      printed_ = done_;
      std::fprintf(out_, "%s\n", text().c_str());
      std::fflush(out_);
    }
  }

  /// A message on a line of its own (the bar is redrawn below it).
  void message(const std::string& text_line) {
    if (bar_ && drawn_) std::fprintf(out_, "\r\033[K");
    std::fprintf(out_, "%s\n", text_line.c_str());
    if (bar_ && drawn_) draw();
    std::fflush(out_);
  }

  /// The final state, on its own line.
  void finish() {
    if (bar_) {
      draw();
      std::fprintf(out_, "\n");
    } else if (printed_ != done_) {
      std::fprintf(out_, "%s\n", text().c_str());
    }
    std::fflush(out_);
  }

  /// Frames per second so far.
  double fps() const {
    const double s = std::chrono::duration<double>(Clock::now() - start_).count();
    return s > 0 ? double(done_) / s : 0.0;
  }

 private:
  using Clock = std::chrono::steady_clock;

  std::string text() const {
    char line[128];
    if (total_ > 0) {
      std::snprintf(line, sizeof line, "%zu/%zu frames, %.2f frames/s", done_, total_, fps());
    } else {
      std::snprintf(line, sizeof line, "%zu frames, %.2f frames/s", done_, fps());
    }
    return line;
  }

  void draw() {
    std::string bar;
    if (total_ > 0) {
      const int width = 30;
      const int full = int(double(width) * double(std::min(done_, total_)) / double(total_));
      bar = "[" + std::string(std::size_t(full), '#') +
            std::string(std::size_t(width - full), '.') + "] ";
    }
    std::fprintf(out_, "\r\033[K%s%s", bar.c_str(), text().c_str());
    std::fflush(out_);
    drawn_ = true;
  }

  std::size_t total_, done_ = 0;
  std::size_t printed_ = std::size_t(-1);  ///< the count of the last plain line
  bool bar_, drawn_ = false;
  std::FILE* out_;
  double period_s_;
  Clock::time_point start_, last_;
};

/// The per-frame work: a readable frame in, its result out (index, time and source are filled
/// in by run_stream()). It runs on several threads at once, unless run_stream() is told to keep
/// the frames in order.
using ProcessFrame = std::function<FrameResult(const Frame&)>;
/// The writer: each result in frame order, on one thread at a time.
using WriteResult = std::function<void(const FrameResult&)>;

/// What run_stream() did.
struct StreamSummary {
  std::size_t frames = 0, errors = 0;
  double seconds = 0;
};

/// \brief Runs `process` on every frame of `source` on `threads` threads (0: all cores) and
/// hands the results to `write` in frame order. A frame that cannot be read, or whose
/// `process` throws a std::exception, is handed on with its error (and reported through
/// `progress` where given, else on stderr). Exceptions of the source and of `write` end the
/// stream and propagate. With `in_order`, `process` sees one frame at a time, in frame order
/// (a tracker's frames depend on the ones before): the reader still reads ahead and the writer
/// writes behind it, and `process` may run its own work on the stream's threads (its
/// tbb::parallel_for runs in the stream's arena).
inline StreamSummary run_stream(FrameSource& source, const ProcessFrame& process,
                                const WriteResult& write, int threads = 0,
                                Progress* progress = nullptr, bool in_order = false) {
  const int n = threads > 0 ? threads : tbb::info::default_concurrency();
  StreamSummary summary;
  const auto start = std::chrono::steady_clock::now();
  tbb::task_arena arena(n);
  arena.execute([&] {
    tbb::parallel_pipeline(
        std::size_t(2 * n),
        tbb::make_filter<void, Frame>(tbb::filter_mode::serial_in_order,
                                      [&](tbb::flow_control& fc) {
                                        Frame f;
                                        if (!source.next(f)) fc.stop();
                                        return f;
                                      }) &
            tbb::make_filter<Frame, FrameResult>(
                in_order ? tbb::filter_mode::serial_in_order : tbb::filter_mode::parallel,
                [&](const Frame& f) {
                  FrameResult r;
                  if (f.error.empty()) {
                    try {
                      r = process(f);
                    } catch (const std::exception& e) {
                      r = FrameResult();
                      r.error = e.what();
                      if (r.error.empty()) r.error = "unknown error";
                    }
                  } else {
                    r.error = f.error;
                  }
                  r.index = f.index;
                  r.time_s = f.time_s;
                  r.source = f.source;
                  return r;
                }) &
            tbb::make_filter<FrameResult, void>(
                tbb::filter_mode::serial_in_order, [&](const FrameResult& r) {
                  if (!r.error.empty()) {
                    ++summary.errors;
                    const std::string text =
                        "frame " + std::to_string(r.index) + " (" + r.source + "): " + r.error;
                    if (progress) {
                      progress->message(text);
                    } else {
                      std::fprintf(stderr, "%s\n", text.c_str());
                    }
                  }
                  write(r);
                  ++summary.frames;
                  if (progress) progress->update(summary.frames);
                }));
  });
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace fishproj::examples::stream
