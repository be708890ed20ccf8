#!/usr/bin/env python3
"""project() on 1M points from Python, against the C++ batch (the same kernels, called from C++
inside the module on an Eigen matrix), cv2.fisheye.projectPoints and numpy, in one run.

    PYTHONPATH=build/python /usr/bin/python3 benchmarks/python/bench_project.py [--points N]

Every figure is the fastest of --repeats calls (single thread), in ns per point; the points are
spread over the lens's 195-degree field of view. The numpy peer computes the double sphere
projection on whole arrays, the way MeTRAbs's cameralib computes its projections; the OpenCV peer
is cv2.fisheye.projectPoints (Kannala-Brandt; OpenCV has no double sphere model) with k = 0.
"""
import argparse
import platform
import time

import cv2
import numpy as np

import fishproj

LENS = [593.55, 593.51, 959.5, 599.5, -0.172, 0.593]


def best(f, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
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
    rows = []
    for name, pts in [("float32", p32), ("float64", p64)]:
        py = best(lambda: cam.project(pts), args.repeats) * ns
        cpp = fishproj._cpp_project_seconds(cam, pts, args.repeats) * ns
        rows.append((f"`Camera.project` from Python, {name}", py, py / cpp))
        rows.append((f"C++ `project_points` (same module), {name}", cpp, 1.0))
        if name == "float64":
            pyj = best(lambda: cam.project(pts, jacobians=True), args.repeats) * ns
            rows.append(("`Camera.project(jacobians=True)`, float64", pyj, None))
    uv_np, _ = numpy_ds(p64, LENS)
    uv_fp, _ = cam.project(p64)
    assert np.abs(uv_np - uv_fp).max() < 1e-6, "numpy DS disagrees with fishproj"
    t_np = best(lambda: numpy_ds(p64, LENS), args.repeats) * ns
    K = np.array([[LENS[0], 0, LENS[2]], [0, LENS[1], LENS[3]], [0, 0, 1]])
    D = np.zeros(4)
    front = p64[p64[:, 2] > 0].reshape(-1, 1, 3)  # OpenCV's fisheye needs z > 0
    t_cv = best(lambda: cv2.fisheye.projectPoints(front, np.zeros(3), np.zeros(3), K, D),
                args.repeats) * 1e9 / len(front)
    rows.append(("numpy double sphere (whole arrays), float64", t_np, None))
    rows.append(("`cv2.fisheye.projectPoints` (k = 0), float64", t_cv, None))
    print(f"{args.points} points, fastest of {args.repeats}; {cpu_name()}; numpy "
          f"{np.__version__}, OpenCV {cv2.__version__}, fishproj {fishproj.__version__}")
    print("\n| call | ns/point | Python / C++ |\n|---|---:|---:|")
    for name, t, ratio in rows:
        print(f"| {name} | {t:.2f} | {'' if ratio is None else f'{ratio:.2f}x'} |")
    print(f"\nfishproj float64 from Python is {t_np / rows[2][1]:.1f}x faster than numpy, "
          f"{t_cv / rows[2][1]:.1f}x faster than cv2.fisheye.projectPoints")


if __name__ == "__main__":
    main()
