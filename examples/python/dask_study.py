#!/usr/bin/env python3
"""The synthetic projection study as a Dask bag: one task per scene, on any dask.distributed
cluster.

    /usr/bin/python3 examples/python/dask_study.py --scenes 2000             # local, 2 workers
    /usr/bin/python3 examples/python/dask_study.py --scheduler tcp://host:8786 --scenes 100000

Per scene (seeded by its index, so any split over workers gives the same numbers): a 17-joint
person around the embedded 195-degree lens (mv_2p4mp_195), its box (tight box of the projected
joints + 15 % a side), and for each crop projection (PH, EF, DS, CC, EC and the hybrid H_MBBA_110)
the crop camera, an oracle network (the exact crop 2D joints + 5 px noise, the relative 3D pose +
50 mm noise, the same noise for every projection) and the absolute-pose solve. The client
aggregates MPJPE, A-MPJPE, PCK150 and A-PCK150 over all scenes and over those with MPJA >= 120 deg.
Workers need `fishproj` importable (PYTHONPATH or an install), nothing else.
"""
import argparse
import sys
import time

import numpy as np

import fishproj

LENS = [593.55, 593.51, 959.5, 599.5, -0.172, 0.593]  # mv_2p4mp_195, 1920x1200
SIZE = (1920, 1200)
PROJECTIONS = ["PH", "EF", "DS", "CC", "EC"]
HYBRID = "H_MBBA_110"

# A standing person (H36M-like 17 joints, mm, pelvis first; x right, y down, z forward).
PERSON = np.array([
    [0, 0, 0], [-130, 0, 0], [-130, 450, 0], [-130, 880, 0], [130, 0, 0], [130, 450, 0],
    [130, 880, 0], [0, -230, 0], [0, -480, 0], [0, -560, -20], [0, -680, 0], [170, -450, 0],
    [190, -190, 0], [200, 60, 0], [-170, -450, 0], [-190, -190, 0], [-200, 60, 0]], float)


def fit_to_lens(lens, box):
    """The box shrunk about its centre (by 5 % a step) until the lens unprojects its corners and
    side midpoints, as fishproj_study does: a box with a margin may reach beyond the lens's field
    of view near the rim. None when 60 steps do not get it there."""
    x, y, w, h = box
    for _ in range(60):
        pts = np.array([[x + a * w, y + b * h] for a in (0, 0.5, 1) for b in (0, 0.5, 1)
                        if (a, b) != (0.5, 0.5)])
        if lens.unproject(pts)[1].all():
            return (x, y, w, h)
        x, y, w, h = x + 0.025 * w, y + 0.025 * h, 0.95 * w, 0.95 * h
    return None


def scene(index, noise_px=5.0, noise_mm=50.0):
    """One scene's per-projection mean errors (mm) and PCK150 (percent); None when the person is
    not fully in the lens's view."""
    rng = np.random.default_rng(index)
    lens = fishproj.DoubleSphere(LENS)
    yaw = rng.uniform(-np.pi, np.pi)
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    arms = PERSON.copy()
    if rng.uniform() < 0.5:  # arms raised
        arms[[13, 16], 1] = -900
        arms[[12, 15], 1] = -700
    theta, phi = np.radians(rng.uniform(0, 95)), rng.uniform(-np.pi, np.pi)
    dist = rng.uniform(700, 4000)
    centre = dist * np.array([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi),
                              np.cos(theta)])
    joints = arms * rng.uniform(0.85, 1.1) @ R.T + centre
    uv, valid = lens.project(joints)
    if not valid.all():
        return None
    lo, hi = uv.min(axis=0), uv.max(axis=0)
    m = 0.15 * (hi - lo)
    box = fit_to_lens(lens, (lo[0] - m[0], lo[1] - m[1], hi[0] - lo[0] + 2 * m[0],
                             hi[1] - lo[1] + 2 * m[1]))
    if box is None:
        return None
    noise_uv = rng.normal(0, noise_px, (17, 2))
    noise_3d = rng.normal(0, noise_mm, (17, 3))
    out = {"index": index, "mpja_deg": float(np.degrees(fishproj.mpja(joints))),
           "comd_mm": float(fishproj.comd(joints)), "errors": {}}
    for name in PROJECTIONS:
        try:
            crop = fishproj.make_crop_camera(lens, SIZE, box, name)
        except ValueError:
            continue  # e.g. a pinhole crop of a box spanning 180 degrees
        in_crop = joints @ crop.R_crop_cam.T
        uv_crop, ok = crop.camera.project(in_crop)
        if not ok.all():
            continue
        pose = fishproj.solve_absolute_pose(crop, uv_crop + noise_uv,
                                            in_crop - in_crop[0] + noise_3d)
        if not pose.ok:
            continue
        rel = fishproj.relative_joint_errors(pose.joints, joints)
        abs_ = fishproj.joint_errors(pose.joints, joints)
        out["errors"][name] = [float(rel.mean()), float(abs_.mean()),
                               float(fishproj.pck(rel)), float(fishproj.pck(abs_))]
    choice = fishproj.HybridRule(110).choose_for_box(lens, box).name
    if choice in out["errors"]:
        out["errors"][HYBRID] = out["errors"][choice]
    return out


def summarize(results):
    """{subset: {projection: [MPJPE, A-MPJPE, PCK150, A-PCK150, n]}} over the scenes."""
    table = {}
    for subset, keep in [("all", lambda r: True), ("mpja_ge_120", lambda r: r["mpja_deg"] >= 120)]:
        rows = {}
        for name in PROJECTIONS + [HYBRID]:
            vals = [r["errors"][name] for r in results if keep(r) and name in r["errors"]]
            if vals:
                rows[name] = list(np.mean(vals, axis=0)) + [len(vals)]
        table[subset] = rows
    return table


def run(client, scenes, partitions=None):
    """The study's scene results, computed as a Dask bag on `client`'s cluster, in scene order."""
    import dask.bag as db

    bag = db.range(scenes, npartitions=partitions or max(1, min(scenes, 64)))
    results = bag.map(scene).filter(lambda r: r is not None).compute()
    return sorted(results, key=lambda r: r["index"])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=2000)
    parser.add_argument("--scheduler", help="address of a dask.distributed scheduler; default: "
                        "a LocalCluster on this machine")
    parser.add_argument("--workers", type=int, default=2, help="LocalCluster workers")
    args = parser.parse_args(argv)
    if args.scenes < 1:
        parser.error("--scenes must be positive")
    from dask.distributed import Client, LocalCluster

    start = time.perf_counter()
    if args.scheduler:
        client = Client(args.scheduler)
        cluster = None
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        ready = time.perf_counter()
        results = run(client, args.scenes)
        done = time.perf_counter()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    table = summarize(results)
    print(f"{len(results)} of {args.scenes} scenes (cluster ready in {ready - start:.1f} s, "
          f"study {done - ready:.1f} s)")
    for subset, rows in table.items():
        print(f"\n{subset}:\n| Projection | MPJPE [mm] | A-MPJPE [mm] | PCK150 [%] | "
              "A-PCK150 [%] | n |\n|---|---|---|---|---|---|")
        for name, (mpjpe, a_mpjpe, pck, a_pck, n) in rows.items():
            print(f"| {name} | {mpjpe:.1f} | {a_mpjpe:.1f} | {pck:.1f} | {a_pck:.1f} | {n} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
