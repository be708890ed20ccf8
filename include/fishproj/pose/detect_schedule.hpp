// fishproj — wide-angle camera geometry. BSD-3-Clause.
/// \file
/// When a tracking pipeline runs its person detector: MediaPipe's rule (the detector runs only
/// when tracking is lost, i.e. the landmark model's presence score falls below 0.5) for several
/// people, plus a run every N frames to find people who came into view, as a small state
/// machine that knows nothing of networks, images or threads.
///
/// Per frame, the program asks next() before the frame (does the detector run on it, and why)
/// and reports the frame's outcome with record() after it. The detector runs on a frame when
/// - no track is followed into it (the first frame, or every track was lost), or
/// - a track is lost: kept, but not seen on the frame before (its crop's presence fell below
///   the threshold, its crop drifted onto someone else, it yielded its person to another track,
///   or it has no crop), so that it is looked for on every frame until it is found again or
///   dropped, as MediaPipe runs its detector until it finds its person again, or
/// - it is `interval` frames after the detector's last run (1: every frame).
/// The decision for a frame depends only on the frames before it, and the interval's runs are
/// known in advance (frames_until_interval()), so a program can run the detector on a frame
/// beside the tracked crops.
#pragma once

#include <stdexcept>

namespace fishproj {

/// Why the detector runs on a frame (kNone: it does not).
enum class DetectReason { kNone, kNoTracks, kTrackLost, kInterval };

/// A short name: "none", "no_tracks", "track_lost", "interval".
constexpr const char* to_string(DetectReason r) {
  switch (r) {
    case DetectReason::kNone:
      return "none";
    case DetectReason::kNoTracks:
      return "no_tracks";
    case DetectReason::kTrackLost:
      return "track_lost";
    case DetectReason::kInterval:
      return "interval";
  }
  return "?";
}

/// Options of DetectSchedule.
struct DetectScheduleOptions {
  /// The detector runs at least every `interval` frames (>= 1; 1: on every frame). The value
  /// here is a starting point; a program chooses its own by measuring its frames per second
  /// against how soon a new person is found.
  int interval = 10;
  double presence_threshold = 0.5;  ///< MediaPipe's: a crop whose presence is below has lost
};

/// What happened on a frame, for DetectSchedule::record().
struct FrameOutcome {
  bool detector_ran = false;
  int tracks_followed = 0;  ///< tracks that go on into the next frame with a crop
  int tracks_lost = 0;      ///< tracks kept but not seen on this frame
};

/// \brief The detector's schedule over a video's frames (see the file's documentation).
class DetectSchedule {
 public:
  /// \throws std::invalid_argument for an interval below 1 or a threshold outside [0, 1].
  explicit DetectSchedule(const DetectScheduleOptions& options = {}) : options_(options) {
    if (options_.interval < 1) {
      throw std::invalid_argument("fishproj::DetectSchedule: the interval must be at least 1");
    }
    if (!(options_.presence_threshold >= 0 && options_.presence_threshold <= 1)) {
      throw std::invalid_argument(
          "fishproj::DetectSchedule: the presence threshold must be in [0, 1]");
    }
  }

  /// Whether the detector runs on the next frame, and why (the first reason that holds, in the
  /// order no tracks, a track lost, the interval).
  DetectReason next() const {
    if (!started_ || last_.tracks_followed <= 0) return DetectReason::kNoTracks;
    if (last_.tracks_lost > 0) return DetectReason::kTrackLost;
    if (frames_until_interval() == 0) return DetectReason::kInterval;
    return DetectReason::kNone;
  }

  /// Frames from the next one to the interval's next run (0: the next frame), if nothing else
  /// makes the detector run before.
  int frames_until_interval() const {
    if (!started_ || since_detection_ < 0) return 0;
    const int left = options_.interval - 1 - since_detection_;
    return left > 0 ? left : 0;
  }

  /// True for a presence that counts as a lost track (below the threshold, or NaN).
  bool lost(double presence) const { return !(presence >= options_.presence_threshold); }

  /// The outcome of the frame next() was asked for.
  void record(const FrameOutcome& outcome) {
    started_ = true;
    last_ = outcome;
    if (outcome.detector_ran) {
      since_detection_ = 0;
    } else if (since_detection_ >= 0) {
      ++since_detection_;
    }
  }

  /// Back to the start: the next frame runs the detector.
  void reset() {
    started_ = false;
    last_ = FrameOutcome();
    since_detection_ = -1;
  }

  const DetectScheduleOptions& options() const { return options_; }

 private:
  DetectScheduleOptions options_;
  bool started_ = false;
  FrameOutcome last_;
  int since_detection_ = -1;  ///< frames after the detector's last run; -1: it never ran
};

}  // namespace fishproj
