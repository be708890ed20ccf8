"""Shared fixtures of the Python module's tests; fails the run when a test file goes missing."""
import os
import pathlib

import numpy as np
import pytest

SOURCE_DIR = pathlib.Path(os.environ.get("FISHPROJ_SOURCE_DIR",
                                         pathlib.Path(__file__).resolve().parents[2]))
TEST_DATA = SOURCE_DIR / "tests" / "data"

# The lens of the README's examples: 1920x1200, 195 degrees (fx fy cx cy xi alpha).
MV_2P4MP_195 = [593.55, 593.51, 959.5, 599.5, -0.172, 0.593]

EXPECTED_FILES = {"test_cameras.py", "test_crops.py", "test_pose.py", "test_calib.py",
                  "test_pipeline.py", "test_examples.py", "test_xnnpack.py"}


def pytest_collection_finish(session):
    # A file that fails to import, or is renamed, must not pass silently by collecting nothing.
    seen = {pathlib.Path(str(item.fspath)).name for item in session.items}
    missing = EXPECTED_FILES - seen
    if missing:
        raise pytest.UsageError(f"no tests collected from {sorted(missing)}")


@pytest.fixture
def rng():
    return np.random.default_rng(1)


def sphere_points(rng, n, max_angle_deg, min_dist=0.5, max_dist=5.0):
    """Points at most max_angle_deg off the optical axis (z), at random distances."""
    theta = np.radians(max_angle_deg) * np.sqrt(rng.uniform(0, 1, n))
    phi = rng.uniform(-np.pi, np.pi, n)
    d = rng.uniform(min_dist, max_dist, n)
    return np.stack([d * np.sin(theta) * np.cos(phi), d * np.sin(theta) * np.sin(phi),
                     d * np.cos(theta)], axis=1)
