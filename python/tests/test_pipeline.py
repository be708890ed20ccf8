"""estimate_person: the C++ pipeline's defaults, the network's own crop options and their
errors, with a stand-in network (the BlazePose example in test_examples.py runs a real one)."""
import numpy as np
import pytest

import fishproj
from conftest import MV_2P4MP_195

W, H = 1920, 1200
BOX = (1500.0, 300.0, 300.0, 700.0)  # 700 px tall: a 256-pixel crop zooms out about 2.7x


@pytest.fixture
def lens():
    return fishproj.DoubleSphere(MV_2P4MP_195)


@pytest.fixture
def image():
    # Stripes one pixel wide under a slow gradient: detail finer than the crop's pixels, which
    # each anti-aliasing renders differently.
    yy, xx = np.mgrid[0:H, 0:W]
    rgb = np.stack([(xx % 2) * 200 + yy % 50, (yy % 2) * 150 + xx % 40, (xx + yy) % 256], axis=-1)
    return rgb.astype(np.uint8)


class Network:
    """Records the crops it gets; predicts 8 joints spread over the crop, 0.3 m apart in depth
    too, so that the solve has a unique answer."""

    def __init__(self, crop_options=None):
        if crop_options is not None:
            self.crop_options = crop_options
        self.crops = []

    def __call__(self, crop):
        self.crops.append(crop.copy())
        h, w = crop.shape[:2]
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
        uv = np.stack([(w - 1) / 2 + corners[:, 0] * w / 4, (h - 1) / 2 + corners[:, 1] * h / 4],
                      axis=1)
        return uv, corners * 150.0


def side_midpoint_reach(e):
    """How far the box's side midpoints land from the crop centre, as a share of the way to
    the border (the farthest of them): 1 / (1 + margin) by the crop camera's rule."""
    x, y, w, h = BOX
    mids = np.array([[x, y + h / 2], [x + w, y + h / 2], [x + w / 2, y], [x + w / 2, y + h]])
    crop = e["crop"]
    q, valid = crop.from_input(mids)
    assert valid.all()
    centre = np.array([(crop.width - 1) / 2, (crop.height - 1) / 2])
    return (np.abs(q - centre) / (np.array([crop.width, crop.height]) / 2)).max()


def test_defaults_are_the_cpp_pipelines(lens, image):
    net = Network()
    e = fishproj.estimate_person(net, lens, image, BOX)
    assert net.crops[0].shape == (256, 256, 3)
    # CropOptions' margin 0: a side midpoint touches the border (to rounding).
    assert side_midpoint_reach(e) == pytest.approx(1.0, abs=1e-9)
    assert e["projection"] == fishproj.Projection.PH  # MBBA below the rule's 110 degrees
    assert e["mbba_deg"] < 110
    # PersonOptions' anti-aliasing is the pyramid: the same crop as asked for by name, and
    # another than the other two give on this image.
    crops = {a: fishproj.estimate_person(net, lens, image, BOX, anti_alias=a)["crop_image"]
             for a in ("pyramid", "supersample", "none")}
    np.testing.assert_array_equal(e["crop_image"], crops["pyramid"])
    assert np.abs(crops["pyramid"].astype(int) - crops["supersample"]).mean() > 1
    assert np.abs(crops["pyramid"].astype(int) - crops["none"]).mean() > 1


class MethodNetwork(Network):
    def crop_options(self):  # as a C++ network's crop_options()
        return {"width": 160, "height": 192, "margin": 0.5}


def test_the_networks_crop_options(lens, image):
    net = Network({"width": 192, "height": 160, "margin": 0.25})
    e = fishproj.estimate_person(net, lens, image, BOX)
    assert net.crops[0].shape == (160, 192, 3) and e["crop_image"].shape == (160, 192, 3)
    assert (e["crop"].width, e["crop"].height) == (192, 160)
    assert side_midpoint_reach(e) == pytest.approx(1 / 1.25, abs=1e-9)
    # A method returning the options, and options given to the call, which override the
    # network's, key by key.
    net = MethodNetwork()
    e = fishproj.estimate_person(net, lens, image, BOX)
    assert net.crops[0].shape == (192, 160, 3)
    assert side_midpoint_reach(e) == pytest.approx(1 / 1.5, abs=1e-9)
    e = fishproj.estimate_person(net, lens, image, BOX, margin=0.1, height=128)
    assert net.crops[-1].shape == (128, 160, 3)
    assert side_midpoint_reach(e) == pytest.approx(1 / 1.1, abs=1e-9)
    # A partial mapping keeps the defaults for the rest.
    e = fishproj.estimate_person(Network({"margin": 0.25}), lens, image, BOX)
    assert e["crop_image"].shape == (256, 256, 3)
    assert side_midpoint_reach(e) == pytest.approx(1 / 1.25, abs=1e-9)


def test_crop_option_errors(lens, image):
    cases = [
        (TypeError, r"network.crop_options must be a mapping .* got list", [256, 256, 0.25]),
        (ValueError, r"unknown key 'widht' \(known: width, height, margin\)", {"widht": 256}),
        (TypeError, r"network.crop_options\['width'\] must be an int", {"width": 256.0}),
        (TypeError, r"network.crop_options\['margin'\] must be a number", {"margin": "0.25"}),
        (ValueError, r"the margin must be finite and >= 0", {"margin": -0.5}),
        (ValueError, r"the output size must be positive", {"height": 0}),
    ]
    for error, message, options in cases:
        net = Network(options)
        with pytest.raises(error, match=message):
            fishproj.estimate_person(net, lens, image, BOX)
        assert not net.crops  # refused before the network ran
    with pytest.raises(ValueError, match="anti_alias: expected 'none', 'supersample' or 'pyramid'"):
        fishproj.estimate_person(Network(), lens, image, BOX, anti_alias="box")
