"""Helpers of the converter tests: import paths, the models folder, the photos and crops.
(Not a conftest.py: the Python module's tests under python/tests have their own, and two
conftest modules would clash in one pytest run.)

The models folder is FISHPROJ_MODELS_DIR, else models/ at the repository root; it is made by
scripts/setup_models.sh. Tests that need a model fail (not skip) with that hint when it is
missing.
"""

import os
import sys

import numpy as np
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import cv2  # noqa: E402

PHOTO_DIR = "/usr/share/doc/opencv-doc/examples/data"
# The left person of basketball1.png (640 x 480): the box around him in image pixels
# (x0, y0, x1, y1), read off the photo: head top to shoes, right elbow to the ball. His right
# shoe is cut by the image's bottom edge, so the box reaches 20 pixels below it (y = 500) for
# the toes the networks place there (heavy: right foot index at y = 488).
PERSON_BOX = (30.0, 75.0, 185.0, 500.0)
# The crop the tests feed: square, centred on the person, 480 pixels (about 1.2x his height).
PERSON_CROP = (100.0, 278.0, 480.0)


def models_dir():
    return os.environ.get("FISHPROJ_MODELS_DIR", os.path.join(ROOT, "models"))


def model_path(name):
    path = os.path.join(models_dir(), name)
    if not os.path.isfile(path):
        pytest.fail(f"{path} is missing: run scripts/setup_models.sh (or set "
                    "FISHPROJ_MODELS_DIR to the folder it made)")
    return path


def photo(name):
    img = cv2.imread(os.path.join(PHOTO_DIR, name))
    if img is None:
        pytest.fail(f"cannot read {PHOTO_DIR}/{name} (Debian package opencv-doc)")
    return img


def crop_affine(cx, cy, side, size=256):
    """The 2x3 map of image pixels to crop pixels of a square crop of `side` image pixels
    centred on (cx, cy), both in OpenCV's pixel-centre convention (as cv2.warpAffine reads
    it)."""
    s = size / side
    return np.array([[s, 0.0, (size - 1) / 2 - s * cx], [0.0, s, (size - 1) / 2 - s * cy]])


def crop(img, cx, cy, side):
    """A 256 x 256 crop, zero outside the image."""
    return cv2.warpAffine(img, crop_affine(cx, cy, side), (256, 256), flags=cv2.INTER_LINEAR,
                          borderMode=cv2.BORDER_CONSTANT, borderValue=0)


def to_input(bgr, lo=0.0, hi=1.0):
    """A BGR uint8 crop as the network's NHWC float32 RGB input with values in [lo, hi]."""
    return (bgr[:, :, ::-1].astype(np.float32) / 255.0 * (hi - lo) + lo)[None]


_nets = {}


def run_opencv(name, x_nhwc):
    """Runs models/<name> in OpenCV DNN on an NHWC input; returns landmarks (39 x 5),
    presence (scalar) and world landmarks (39 x 3)."""
    if name not in _nets:
        _nets[name] = cv2.dnn.readNetFromONNX(model_path(name))
    net = _nets[name]
    net.setInput(np.ascontiguousarray(x_nhwc.transpose(0, 3, 1, 2)))
    lm, presence, world = net.forward(["landmarks", "presence", "world_landmarks"])
    return lm.reshape(39, 5), float(presence.reshape(-1)[0]), world.reshape(39, 3)
