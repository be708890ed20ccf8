"""Calibration files, model conversion and calibration from corner arrays; the C++ errors as
Python exceptions with their messages."""
import numpy as np
import pytest

import fishproj
from conftest import TEST_DATA

IO = TEST_DATA / "io"
TUMVI = [158.28, 158.27, 254.96, 256.88, -0.172, 0.593]


def test_read_formats():
    cams = fishproj.read_calibration(str(IO / "kalibr_ds_stereo.yaml"))
    assert len(cams) == 2 and cams[0].label == "cam0" and cams[0].model == "ds"
    assert isinstance(cams[0].camera, fishproj.DoubleSphere)
    assert cams[0].T_imu_cam.shape == (4, 4)
    basalt = fishproj.read_calibration(str(IO / "basalt_ds_stereo.json"))
    assert [c.model for c in basalt] == ["ds", "ds"]
    assert fishproj.read_kalibr(str(IO / "kalibr_kb4.yaml"))[0].model == "kb4"
    assert fishproj.read_basalt(str(IO / "basalt_kb4.json"))[0].model == "kb4"
    cv = fishproj.read_calibration(str(IO / "opencv_fisheye.yaml"))
    assert cv[0].model == "kb4" and cv[0].width > 0


def test_write_read_round_trip(tmp_path):
    cams = fishproj.read_calibration(str(IO / "kalibr_ds_stereo.yaml"))
    for ext in [".json", ".yaml"]:
        path = str(tmp_path / ("out" + ext))
        fishproj.write_calibration(path, cams)
        back = fishproj.read_calibration(path)
        assert len(back) == 2
        for a, b in zip(cams, back):
            # Numbers are written as the shortest text that reads back exactly.
            np.testing.assert_array_equal(a.camera.params, b.camera.params)
            assert (a.width, a.height) == (b.width, b.height)
            np.testing.assert_allclose(a.T_imu_cam, b.T_imu_cam, atol=1e-12)
    mine = fishproj.CameraCalibration(fishproj.DoubleSphere(TUMVI), 512, 512, label="cam0")
    fishproj.write_calibration(str(tmp_path / "one.json"), [mine])
    np.testing.assert_array_equal(
        fishproj.read_calibration(str(tmp_path / "one.json"))[0].camera.params, TUMVI)


def test_file_errors(tmp_path):
    with pytest.raises(fishproj.FileError, match="no such file"):
        fishproj.read_calibration(str(tmp_path / "missing.yaml"))
    bad = tmp_path / "bad.yaml"
    bad.write_text("cam0:\n  camera_model: ds\n  intrinsics: [1, 2, 3, 4, 5]\n"
                   "  distortion_model: none\n  distortion_coeffs: []\n  resolution: [512, 512]\n")
    with pytest.raises(fishproj.FileError, match="intrinsics"):
        fishproj.read_calibration(str(bad))
    assert issubclass(fishproj.FileError, RuntimeError)
    with pytest.raises(fishproj.FileError, match="unknown extension"):
        fishproj.write_calibration(str(tmp_path / "x.txt"),
                                   fishproj.read_calibration(str(IO / "basalt_kb4.json")))


def test_convert():
    ef = fishproj.camera("equidistant", [300.0, 300.0, 320.0, 240.0])
    fit = fishproj.convert(ef, 640, 480, "kb4")
    assert isinstance(fit["camera"], fishproj.KannalaBrandt4)
    # EF into KB4 is exact (k = 0): the fit ends at rounding level; 1e-6 px leaves room for the
    # solver's stopping tolerance.
    assert fit["rms_px"] < 1e-6 and fit["converged"]
    np.testing.assert_allclose(fit["camera"].params[4:], 0, atol=1e-6)
    assert fit["bands"] and fit["samples"] > 0
    with pytest.raises(fishproj.ConversionError, match="unknown target model"):
        fishproj.convert(ef, 640, 480, "mei")
    with pytest.raises(fishproj.ConversionError):
        fishproj.convert(ef, 640, 480, "ds", max_angle_deg=-1)


def board_views(cam, rng, n_views=8):
    gx, gy = np.meshgrid(np.arange(9) * 0.04, np.arange(6) * 0.04)
    board = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1)
    board_c = board - board.mean(axis=0)
    boards, corners = [], []
    for v in range(n_views):
        ax = rng.normal(0, 0.5, 3)
        th = np.linalg.norm(ax)
        k = ax / th
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        R = np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K
        t = np.array([rng.uniform(-0.25, 0.25), rng.uniform(-0.25, 0.25), rng.uniform(0.3, 0.5)])
        p = board_c @ R.T + t
        uv, valid = cam.project(p)
        assert valid.all()
        boards.append(board)
        corners.append(uv)
    return boards, corners


def test_calibrate_recovers_the_lens(rng):
    truth = fishproj.DoubleSphere(TUMVI)
    boards, corners = board_views(truth, rng)
    fit = fishproj.calibrate("ds", 512, 512, boards, corners)
    assert fit["model"] == "ds" and fit["param_names"] == ["fx", "fy", "cx", "cy", "xi", "alpha"]
    # Noise-free corners: the fit reaches the truth up to the solver's convergence (1e-6 px RMS
    # and parameters within 1e-4 relative; xi and alpha trade off weakly along their valley).
    assert fit["rms_px"] < 1e-6
    np.testing.assert_allclose(fit["params"], TUMVI, rtol=1e-4, atol=1e-4)
    assert len(fit["T_cam_board"]) == 8 and fit["T_cam_board"][0].shape == (4, 4)
    assert fit["residuals"][0].shape == (54, 2)
    fixed = fishproj.calibrate("ds", 512, 512, boards, corners, fixed=["cx", "cy"],
                               initial_params=TUMVI, covariance=False)
    np.testing.assert_array_equal(fixed["params"][2:4], TUMVI[2:4])
    assert fixed["std_devs"] is None


def test_calibrate_errors(rng):
    truth = fishproj.DoubleSphere(TUMVI)
    boards, corners = board_views(truth, rng, 2)
    with pytest.raises(fishproj.CalibrationError, match="fishproj::calibrate"):
        fishproj.calibrate("ds", 512, 512, boards, corners)
    boards, corners = board_views(truth, rng, 4)
    corners[1][5, 0] = np.nan
    with pytest.raises(fishproj.CalibrationError):
        fishproj.calibrate("ds", 512, 512, boards, corners)
    with pytest.raises(ValueError, match="board point sets"):
        fishproj.calibrate("ds", 512, 512, boards, corners[:3])
    with pytest.raises(ValueError, match="loss"):
        fishproj.calibrate("ds", 512, 512, boards, corners, loss="l1")
