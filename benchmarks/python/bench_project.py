#!/usr/bin/env python3
"""project() on 1M points from Python, against the C++ batch (the same kernels, called from C++
inside the module on an Eigen matrix), cv2.fisheye.projectPoints and numpy, in one run.

    PYTHONPATH=build/python /usr/bin/python3 benchmarks/python/bench_project.py [--points N]

Every figure is the fastest of --repeats calls (single thread), in ns per point; the points are
spread over the lens's 195-degree field of view. Each call runs one of three ways:
  - results dropped: each call's arrays are freed before the next, whose memory the allocator
    then hands back already mapped (a loop that uses each result and lets it go);
  - results kept: every call's arrays are kept (in a list, as a user who collects results does),
    so each call writes fresh memory and pays its page faults; before each such series the C
    allocator gives its free memory back to the system (malloc_trim), so that no call of it
    reuses memory an earlier row freed;
  - out=: the call writes into arrays made once, before the series.
The numpy peer computes the double sphere projection on whole arrays, the way MeTRAbs's
cameralib computes its projections, in the points' dtype; the OpenCV peer is
cv2.fisheye.projectPoints (Kannala-Brandt; OpenCV has no double sphere model) with k = 0.
"""
import argparse
import ctypes
import gc
import platform
import time

import cv2
import numpy as np

import fishproj

LENS = [593.55, 593.51, 959.5, 599.5, -0.172, 0.593]


def give_back_free_memory():
    gc.collect()
    try:
        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):  # not glibc: the kept series may start on reused memory
        pass


def best(f, repeats, keep=False):
    """Seconds of the fastest of `repeats` calls of f; with keep, every result is kept."""
    if keep:
        give_back_free_memory()
    kept, times = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = f()
        times.append(time.perf_counter() - t0)
        if keep:
            kept.append(r)
        del r
    del kept
    return min(times)


def numpy_ds(points, k):
    fx, fy, cx, cy, xi, alpha = k
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    d1 = np.sqrt(x * x + y * y + z * z)
    kz = xi * d1 + z
    d2 = np.sqrt(x * x + y * y + kz * kz)
    n = alpha * d2 + (1 - alpha) * kz
    w1 = alpha / (1 - alpha) if alpha <= 0.5 else (1 - alpha) / alpha
    w2 = (w1 + xi) / np.sqrt(2 * w1 * xi + xi * xi + 1)
    valid = z > -w2 * d1
    return np.stack([fx * x / n + cx, fy * y / n + cy], axis=1), valid


def cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=1_000_000)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    cv2.setNumThreads(1)
    rng = np.random.default_rng(1)
    theta = np.radians(97.5) * np.sqrt(rng.uniform(0, 1, args.points))
    phi = rng.uniform(-np.pi, np.pi, args.points)
    d = rng.uniform(0.5, 5, args.points)
    p64 = np.stack([d * np.sin(theta) * np.cos(phi), d * np.sin(theta) * np.sin(phi),
                    d * np.cos(theta)], axis=1)
    p32 = p64.astype(np.float32)
    cam = fishproj.DoubleSphere(LENS)
    ns = 1e9 / args.points
    R = args.repeats
    table = {}  # row -> {dtype: ns per point}

    def put(row, dtype, seconds):
        table.setdefault(row, {})[dtype] = seconds * ns

    for name, pts in [("float32", p32), ("float64", p64)]:
        uv_np, _ = numpy_ds(pts, LENS)
        uv_fp, _ = cam.project(pts)
        # float64: the same formula to rounding; float32: numpy's float32 operations round
        # differently from the kernels' (within about 1e-7 relative of 2000 px).
        tol = 1e-6 if name == "float64" else 2e-3
        assert np.abs(uv_np - uv_fp).max() < tol, "numpy DS disagrees with fishproj"
        rays = cam.unproject(uv_fp)[0]
        out = (np.empty_like(uv_fp), np.empty(len(pts), bool))
        out_rays = (np.empty_like(rays), np.empty(len(pts), bool))
        put("`Camera.project`, results dropped", name, best(lambda: cam.project(pts), R))
        put("`Camera.project`, results kept", name, best(lambda: cam.project(pts), R, keep=True))
        put("`Camera.project(out=...)`", name, best(lambda: cam.project(pts, out=out), R))
        put("C++ `project_points` (same module)", name,
            fishproj._cpp_project_seconds(cam, pts, R))
        put("`Camera.unproject`, results kept", name,
            best(lambda: cam.unproject(uv_fp), R, keep=True))
        put("`Camera.unproject(out=...)`", name,
            best(lambda: cam.unproject(uv_fp, out=out_rays), R))
        put("`Camera.project(jacobians=True)`, results dropped", name,
            best(lambda: cam.project(pts, jacobians=True), R))
        put("`Camera.project(jacobians=True)`, results kept", name,
            best(lambda: cam.project(pts, jacobians=True), R, keep=True))
        put("numpy double sphere (whole arrays), results dropped", name,
            best(lambda: numpy_ds(pts, LENS), R))
        put("numpy double sphere (whole arrays), results kept", name,
            best(lambda: numpy_ds(pts, LENS), R, keep=True))
        del out, out_rays
    K = np.array([[LENS[0], 0, LENS[2]], [0, LENS[1], LENS[3]], [0, 0, 1]])
    D = np.zeros(4)
    front = p64[p64[:, 2] > 0].reshape(-1, 1, 3)  # OpenCV's fisheye needs z > 0
    t_cv = best(lambda: cv2.fisheye.projectPoints(front, np.zeros(3), np.zeros(3), K, D), R)
    table["`cv2.fisheye.projectPoints` (k = 0), results dropped"] = {
        "float64": t_cv * 1e9 / len(front)}
    print(f"{args.points} points, fastest of {R}; {cpu_name()}; numpy {np.__version__}, OpenCV "
          f"{cv2.__version__}, fishproj {fishproj.__version__}")
    print("\n| call, ns per point | float32 | float64 |\n|---|---:|---:|")
    for row, t in table.items():
        cells = [f"{t[k]:.2f}" if k in t else "" for k in ("float32", "float64")]
        print(f"| {row} | {cells[0]} | {cells[1]} |")
    kept = "`Camera.project`, results kept"
    peer = "numpy double sphere (whole arrays), results kept"
    cpp = "C++ `project_points` (same module)"
    for k in ("float32", "float64"):
        print(f"\n{k}: results kept, fishproj is {table[peer][k] / table[kept][k]:.1f}x faster "
              f"than numpy; results dropped, Python / C++ = "
              f"{table['`Camera.project`, results dropped'][k] / table[cpp][k]:.2f}")
    dropped = table["`Camera.project`, results dropped"]["float64"]
    print(f"float64, results dropped: {t_cv * 1e9 / len(front) / dropped:.1f}x faster than "
          f"cv2.fisheye.projectPoints")


if __name__ == "__main__":
    main()
