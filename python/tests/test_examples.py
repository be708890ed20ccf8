"""The Python examples run: the study figures, the Dask scale-out on a local 2-worker cluster,
and the BlazePose pipeline (where the converted model is present)."""
import json
import os
import pathlib
import subprocess
import sys
import time

import numpy as np
import pytest

import fishproj

from conftest import SOURCE_DIR

EXAMPLES = SOURCE_DIR / "examples" / "python"
BINARY_DIR = pathlib.Path(os.environ.get("FISHPROJ_BINARY_DIR", SOURCE_DIR / "build"))
sys.path.insert(0, str(EXAMPLES))


def run_script(name, *args):
    return subprocess.run([sys.executable, str(EXAMPLES / name), *map(str, args)],
                          capture_output=True, text=True, timeout=300)


def test_plots_from_study_json(tmp_path):
    study = BINARY_DIR / "examples" / "fishproj_study"
    path = tmp_path / "study.json"
    if study.exists():
        subprocess.run([str(study), "--scenes", "300", "--json", str(path)], check=True,
                       capture_output=True, timeout=300)
    else:
        # The module's own build tree without the examples: the JSON layout fishproj_study
        # writes, with two bins.
        bins = [dict(n=30, mpja_lo=lo, mpja_hi=lo + 10, mpjpe=80.0 + lo / 10, a_mpjpe=90.0,
                     pck150=90.0, a_pck150=85.0) for lo in (40, 50)]
        proj = {m: dict(bins=bins) for m in ["PH", "EF", "DS", "CC", "EC", "H_MBBA_110"]}
        path.write_text(json.dumps({"config": {"scenes": 60}, "projections": proj,
                                    "scenes": {"mpja_deg": [45, 55], "comd_mm": [2000, 2500]}}))
    r = run_script("plots.py", path, tmp_path / "plots")
    assert r.returncode == 0, r.stderr
    written = sorted(p.name for p in (tmp_path / "plots").glob("*.png"))
    for name in ["mpjpe_vs_mpja.png", "a_mpjpe_vs_mpja.png", "pck150_vs_mpja.png",
                 "a_pck150_vs_mpja.png", "mpjpe_hybrid_vs_mpja.png"]:
        assert name in written
    assert all((tmp_path / "plots" / n).stat().st_size > 10000 for n in written)
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    r = run_script("plots.py", bad, tmp_path / "p2")
    assert r.returncode == 1 and "not written by fishproj_study" in r.stderr


def test_dask_study_on_local_cluster():
    distributed = pytest.importorskip("distributed")
    import dask_study

    os.environ["PYTHONPATH"] = os.pathsep.join(
        [str(EXAMPLES)] + os.environ.get("PYTHONPATH", "").split(os.pathsep))
    start = time.perf_counter()
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        results = dask_study.run(client, 60, partitions=6)
    print(f"LocalCluster(2 processes) + 60 scenes: {time.perf_counter() - start:.1f} s")
    serial = [r for r in map(dask_study.scene, range(60)) if r is not None]
    # The same seeds give the same numbers, whichever worker ran a scene.
    assert results == serial
    assert len(results) > 40
    table = dask_study.summarize(results)
    for name in ["PH", "EF", "DS", "CC", "EC", "H_MBBA_110"]:
        mpjpe, a_mpjpe, pck, a_pck, n = table["all"][name]
        # 5 px / 50 mm oracle noise: errors of tens of mm to a few hundred, never zero or NaN.
        assert 10 < mpjpe < 400 and 10 < a_mpjpe < 1000 and 0 <= pck <= 100 and n > 30


def example_program(name):
    """The path of fishproj_<name>: from CMake (ctest), else in the build tree; None if absent."""
    path = pathlib.Path(os.environ.get(f"FISHPROJ_{name.upper()}",
                                       BINARY_DIR / "examples" / f"fishproj_{name}"))
    return path if path.is_file() else None


def test_blazepose_example_against_the_cpp_program(tmp_path):
    """pose_blazepose.py on the README's sample, made here, finds the people fishproj_pose finds
    on the same image with the same boxes."""
    models = SOURCE_DIR / "models"
    model = models / "blazepose_full.onnx"
    if not model.exists():
        pytest.skip("models/blazepose_full.onnx not made (bash scripts/setup_models.sh)")
    make_sample, pose = example_program("make_sample"), example_program("pose")
    if make_sample is None or pose is None:
        pytest.skip("fishproj_make_sample and fishproj_pose not built (FISHPROJ_BUILD_EXAMPLES)")
    r = subprocess.run([str(make_sample), "--out", str(tmp_path / "sample")], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    image = tmp_path / "sample" / "basketball_ds.png"
    sample = SOURCE_DIR / "examples" / "data" / "sample"
    inputs = ["--image", image, "--camera", sample / "camera.json", "--boxes", sample / "boxes.json"]
    boxes = json.loads((sample / "boxes.json").read_text())
    joints = {}
    for runtime in ["opencv", "xnnpack"] if fishproj.xnnpack_available else ["opencv"]:
        py_out, cpp_out = tmp_path / f"py_{runtime}.json", tmp_path / f"cpp_{runtime}.json"
        r = run_script("pose_blazepose.py", *inputs, "--model", model, "--out", py_out,
                       "--runtime", runtime)
        assert r.returncode == 0, r.stdout + r.stderr
        r = subprocess.run([str(pose), *map(str, inputs), "--model-dir", str(models), "--network",
                            "full", "--runtime", runtime, "--out", str(cpp_out)],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stdout + r.stderr
        py = json.loads(py_out.read_text())["people"]
        cpp = json.loads(cpp_out.read_text())["people"]
        assert len(py) == len(cpp) == len(boxes) == 2
        for p, c, box in zip(py, cpp, boxes):
            assert p["runtime"] == runtime
            assert p["box"] == c["box"] == box
            assert p["projection"] == c["projection"]
            # The same crop (the same geometry and warp, compiled into the module and into the
            # program), the same ONNX model through the same runtime library (cv2 wraps the
            # OpenCV DNN fishproj_pose links; the module and the program build the same XNNPACK
            # adapter), the same solve. Measured with OpenCV DNN: equal to the bit, with the
            # program on 1 and on 2 OpenCV threads. The bounds leave room for the rounding of
            # two separate builds only, far below what another crop gives (supersampled instead
            # of the pyramid: joints a median 6 and 17 mm apart, pixels up to 2 and 4 px;
            # margin 0: 152 and 920 mm): 0.1 mm, 1e-3 px.
            assert p["mbba_deg"] == pytest.approx(c["mbba_deg"], abs=1e-9)
            assert p["presence"] == pytest.approx(c["presence"], abs=1e-4)
            np.testing.assert_allclose(p["root_mm"], c["root_mm"], rtol=0, atol=0.1)
            j = np.array(p["joints_mm"])
            assert j.shape == (33, 3)
            np.testing.assert_allclose(j, [q["xyz_mm"] for q in c["joints"]], rtol=0, atol=0.1)
            for q, k in zip(p["uv_image"], c["joints"]):
                assert (q is None) == (k["uv"] is None)
                if q is not None:
                    np.testing.assert_allclose(q, k["uv"], rtol=0, atol=1e-3)
            # A person, not noise: BlazePose is sure of it, 1.5 to 3 m from the camera.
            assert p["presence"] > 0.9 and 1500 < np.linalg.norm(p["root_mm"]) < 3000
        joints[runtime] = np.array([p["joints_mm"] for p in py])
    if "xnnpack" in joints:
        # The two runtimes' poses: the same within float32 rounding (measured: 0.02 mm).
        assert np.abs(joints["xnnpack"] - joints["opencv"]).max() < 0.5
    else:
        r = run_script("pose_blazepose.py", *inputs, "--model", model, "--runtime", "xnnpack")
        assert r.returncode == 1 and "no XNNPACK runtime" in r.stderr
    r = run_script("pose_blazepose.py", "--image", tmp_path / "missing.png", "--model", model)
    assert r.returncode == 1 and "not found" in r.stderr
