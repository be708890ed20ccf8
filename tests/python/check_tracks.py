"""Checks fishproj_pose's tracks in a JSON-lines output (ctest example.pose.stream_tracking).

Usage: check_tracks.py POSES.jsonl --frames N --ids 0,1 [--detector-frames 0]
                       [--error-frames K,...] [--max-step-deg DEG]

Every frame must have a result (but those of --error-frames an error); every person a "track_id", the ids of each frame those of
--ids; the detector must have run on the frames of --detector-frames only (the others carried by
the tracks' crops, their people with "source": "track"); and each track's root ray (seen from
the camera centre) must turn by less than --max-step-deg between consecutive frames (two people
who swapped ids would jump by the angle between them; the root's distance, which a monocular
pose gets to within about 10 %, is left out). Prints "tracks ok", or what failed, with status 1.
"""

import argparse
import json
import math
import sys


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("poses")
    parser.add_argument("--frames", type=int, required=True)
    parser.add_argument("--ids", required=True)
    parser.add_argument("--detector-frames", default="0")
    parser.add_argument("--error-frames", default="")
    parser.add_argument("--max-step-deg", type=float, default=5.0)
    args = parser.parse_args()
    ids = sorted(int(i) for i in args.ids.split(","))
    detector_frames = {int(i) for i in args.detector_frames.split(",") if i}
    error_frames = {int(i) for i in args.error_frames.split(",") if i}
    with open(args.poses) as f:
        lines = [json.loads(line) for line in f]
    errors = []
    if len(lines) != args.frames:
        errors.append(f"{len(lines)} lines, not {args.frames}")
    last = {}
    for line in lines:
        frame = line["frame"]
        if ("error" in line) != (frame in error_frames):
            errors.append(f"frame {frame}: " + line.get("error", "no error"))
        if "error" in line:
            continue
        people = line["people"]
        if any("track_id" not in p for p in people):
            errors.append(f"frame {frame}: a person without a track_id")
            continue
        got = sorted(p["track_id"] for p in people)
        if got != ids:
            errors.append(f"frame {frame}: track ids {got}, not {ids}")
        ran = line["tracking"]["detector"] != "none"
        if ran != (frame in detector_frames):
            errors.append(f"frame {frame}: the detector {'ran' if ran else 'did not run'} "
                          f"({line['tracking']['detector']})")
        if not ran and any(p["source"] != "track" for p in people):
            errors.append(f"frame {frame}: a person not from a track's crop without the detector")
        for p in people:
            root = p["root_mm"]
            prev = last.get(p["track_id"])
            if prev is not None:
                cosine = sum(a * b for a, b in zip(root, prev)) / math.hypot(*root) / math.hypot(*prev)
                step = math.degrees(math.acos(max(-1.0, min(1.0, cosine))))
                if not step < args.max_step_deg:
                    errors.append(f"frame {frame}: track {p['track_id']}'s root ray turned "
                                  f"{step:.1f} deg")
            last[p["track_id"]] = root
    for e in errors:
        print(e)
    if errors:
        return 1
    print("tracks ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
