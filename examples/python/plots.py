#!/usr/bin/env python3
"""Draws the synthetic study's figures with matplotlib from the JSON that fishproj_study writes.

    /usr/bin/python3 examples/python/plots.py out/study.json out/plots

Figures (PNG): MPJPE, A-MPJPE, PCK150 and A-PCK150 against MPJA per projection, the hybrid panel
(PH, DS and the hybrids), and, where the JSON has the per-scene values ("scenes"), CoMD against
MPJA and the MPJA histogram. Bins with fewer than config.min_bin scenes (default 20) are left out.
"""
import argparse
import json
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after choosing the file backend)

PANELS = [
    ("mpjpe", "MPJPE [mm]", "mpjpe_vs_mpja", ["PH", "EF", "DS", "CC", "EC"]),
    ("a_mpjpe", "A-MPJPE [mm]", "a_mpjpe_vs_mpja", ["PH", "EF", "DS", "CC", "EC"]),
    ("pck150", "PCK150 [%]", "pck150_vs_mpja", ["PH", "EF", "DS", "CC", "EC"]),
    ("a_pck150", "A-PCK150 [%]", "a_pck150_vs_mpja", ["PH", "EF", "DS", "CC", "EC"]),
    ("mpjpe", "MPJPE [mm]", "mpjpe_hybrid_vs_mpja", ["PH", "DS", "H_MBBA_110", "H_MBBA_135"]),
]
MARKERS = ["o", "s", "^", "D", "v", "P", "X"]


def subtitle(cfg):
    return (f"{cfg.get('scenes', '?')} synthetic scenes, lens {cfg.get('lens', '?')}, noise "
            f"{cfg.get('noise_px', '?')} px / {cfg.get('noise_mm', '?')} mm, seed "
            f"{cfg.get('seed', '?')}; bins of 10 deg with >= {cfg.get('min_bin', 20)} scenes")


def save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def draw(study, out_dir):
    """Writes the figures into out_dir; returns the paths written."""
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cfg = study.get("config", {})
    min_bin = int(cfg.get("min_bin", 20))
    projections = study["projections"]
    written = []
    for metric, label, name, methods in PANELS:
        fig, ax = plt.subplots(figsize=(9, 5.4))
        drawn = 0
        for i, m in enumerate(methods):
            if m not in projections:
                continue
            bins = [b for b in projections[m]["bins"] if b["n"] >= min_bin]
            if not bins:
                continue
            x = [(b["mpja_lo"] + b["mpja_hi"]) / 2 for b in bins]
            ax.plot(x, [b[metric] for b in bins], marker=MARKERS[i % len(MARKERS)], label=m)
            drawn += 1
        if not drawn:
            plt.close(fig)
            continue
        ax.set_xlabel("MPJA [deg]")
        ax.set_ylabel(label)
        ax.set_title(f"{label.split(' ')[0]} vs MPJA\n{subtitle(cfg)}", fontsize=10)
        ax.grid(True, color="0.9")
        ax.legend()
        save(fig, out_dir / f"{name}.png")
        written.append(out_dir / f"{name}.png")
    scenes = study.get("scenes")
    if scenes and scenes.get("mpja_deg"):
        mpja, comd = scenes["mpja_deg"], scenes["comd_mm"]
        fig, ax = plt.subplots(figsize=(9, 5.4))
        ax.scatter(mpja, comd, s=4, color="#96bedc", label="scene")
        sums = {}
        for a, c in zip(mpja, comd):
            s = sums.setdefault(int(a // 10), [0.0, 0])
            s[0] += c
            s[1] += 1
        keys = sorted(sums)
        ax.plot([10 * k + 5 for k in keys], [sums[k][0] / sums[k][1] for k in keys], "o-",
                color="#d62728", label="mean per 10 deg bin")
        ax.set_xlabel("MPJA [deg]")
        ax.set_ylabel("CoMD [mm]")
        ax.set_title(f"CoMD vs MPJA\n{subtitle(cfg)}", fontsize=10)
        ax.grid(True, color="0.9")
        ax.legend()
        save(fig, out_dir / "comd_vs_mpja.png")
        written.append(out_dir / "comd_vs_mpja.png")
        fig, ax = plt.subplots(figsize=(9, 5.4))
        ax.hist(mpja, bins=range(0, 10 * (int(max(mpja)) // 10 + 2), 10), color="#1f77b4",
                rwidth=0.85)
        ax.set_xlabel("MPJA [deg]")
        ax.set_ylabel("scenes")
        ax.set_title(f"MPJA histogram\n{subtitle(cfg)}", fontsize=10)
        ax.grid(True, axis="y", color="0.9")
        save(fig, out_dir / "mpja_histogram.png")
        written.append(out_dir / "mpja_histogram.png")
    return written


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("json", help="the study's JSON (fishproj_study --json)")
    parser.add_argument("out_dir", help="folder for the PNG figures")
    args = parser.parse_args(argv)
    try:
        with open(args.json) as f:
            study = json.load(f)
        if "projections" not in study:
            raise ValueError("no 'projections' in the JSON: not written by fishproj_study")
    except (OSError, ValueError) as e:
        print(f"plots.py: {args.json}: {e}", file=sys.stderr)
        return 1
    for path in draw(study, args.out_dir):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
