"""Statistics of fishproj_pose's JSON-lines outputs of one stream (the README's tracking tables).

Usage: stream_stats.py REFERENCE.jsonl OTHER.jsonl [OTHER.jsonl ...] [--match-deg 3]

For each file: people a frame, the frames on which the detector ran (the "tracking" object;
every frame without it), the people of REFERENCE (e.g. the detector on every frame) that the
file finds too (a person of the same frame whose root ray lies within --match-deg) and the
file's people that REFERENCE has, the ids (new ones, and changes of id between consecutive
frames of one matched REFERENCE person are not counted: REFERENCE has no ids), and the jitter:
the mean over tracks, joints and frames of the length of the second difference of xyz_mm
between three consecutive frames of one track (a person who moves at constant velocity has none),
with the root's alone beside it, and the mean distance of the joints from REFERENCE's matched
person's (to see what a filter's lag costs).
"""

import argparse
import json
import math


def load(path):
    with open(path) as f:
        return [json.loads(line) for line in f]


def unit(v):
    n = math.sqrt(sum(x * x for x in v))
    return [x / n for x in v]


def angle_deg(a, b):
    a, b = unit(a), unit(b)
    return math.degrees(math.acos(max(-1.0, min(1.0, sum(x * y for x, y in zip(a, b))))))


def matched(people, others, max_deg):
    """Each person of `people` with the nearest of `others` within max_deg, or None."""
    out = []
    for p in people:
        best = None
        for q in others:
            d = angle_deg(p["root_mm"], q["root_mm"])
            if d < max_deg and (best is None or d < best[0]):
                best = (d, q)
        out.append(best[1] if best else None)
    return out


def second_differences(lines, key):
    """Lengths of the second differences over each track's three consecutive frames."""
    tracks = {}
    for line in lines:
        for p in line.get("people", []):
            if "track_id" in p:
                tracks.setdefault(p["track_id"], []).append((line["frame"], p))
    joints, roots = [], []
    for seq in tracks.values():
        for (f0, a), (f1, b), (f2, c) in zip(seq, seq[1:], seq[2:]):
            if not (f1 == f0 + 1 and f2 == f1 + 1):
                continue
            for ja, jb, jc in zip(a["joints"], b["joints"], c["joints"]):
                joints.append(math.dist([x - 2 * y + z for x, y, z in
                                         zip(ja[key], jb[key], jc[key])], [0, 0, 0]))
            roots.append(math.dist([x - 2 * y + z for x, y, z in
                                    zip(a["root_mm"], b["root_mm"], c["root_mm"])], [0, 0, 0]))
    mean = lambda v: sum(v) / len(v) if v else float("nan")
    return mean(joints), mean(roots), len(roots)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("reference")
    parser.add_argument("others", nargs="+")
    parser.add_argument("--match-deg", type=float, default=3.0)
    args = parser.parse_args()
    ref = load(args.reference)
    print("| file | people a frame | detector frames | reference's people found | "
          "its people in the reference | ids | jitter, joints mm | jitter, root mm | "
          "from the reference, joints mm |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for path in [args.reference] + args.others:
        lines = load(path)
        people = sum(len(l.get("people", [])) for l in lines)
        det = sum(1 for l in lines if l.get("tracking", {}).get("detector", "every") != "none")
        found = total = mine = mine_total = 0
        gaps = []
        for r, l in zip(ref, lines):
            rp, lp = r.get("people", []), l.get("people", [])
            ms = matched(rp, lp, args.match_deg)
            found += sum(m is not None for m in ms)
            for p, m in zip(rp, ms):
                if m is not None:
                    gaps += [math.dist(a["xyz_mm"], b["xyz_mm"])
                             for a, b in zip(p["joints"], m["joints"])]
            total += len(rp)
            mine += sum(m is not None for m in matched(lp, rp, args.match_deg))
            mine_total += len(lp)
        ids = {p["track_id"] for l in lines for p in l.get("people", []) if "track_id" in p}
        jj, jr, n = second_differences(lines, "xyz_mm")
        print(f"| {path} | {people / len(lines):.2f} | {det} of {len(lines)} | "
              f"{found} of {total} | {mine} of {mine_total} | {len(ids) if ids else '-'} | "
              f"{jj:.1f} | {jr:.1f} | {sum(gaps) / len(gaps) if gaps else float('nan'):.1f} |")


if __name__ == "__main__":
    main()
