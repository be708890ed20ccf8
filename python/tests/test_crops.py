"""Crops: the crop camera for a box, point transfer, warp_crop and make_warp_map (with cv2.remap)."""
import numpy as np
import pytest

import fishproj
from conftest import MV_2P4MP_195

W, H = 1920, 1200
BOX = (1500.0, 300.0, 300.0, 700.0)


@pytest.fixture
def lens():
    return fishproj.DoubleSphere(MV_2P4MP_195)


def test_crop_camera(lens):
    for name in ["PH", "EF", "DS", "CC", "EC"]:
        crop = fishproj.make_crop_camera(lens, (W, H), BOX, name)
        assert crop.projection == getattr(fishproj.Projection, name)
        assert (crop.width, crop.height) == (256, 256)
        R = crop.R_crop_cam
        # A rotation: orthonormal to rounding.
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        # The crop centre looks at the box centre (pixel centres at integers: (W-1)/2).
        uv, valid = crop.to_input([[127.5, 127.5]])
        assert valid.all()
        # The centre maps exactly through unproject / rotate / project: 1e-6 px.
        np.testing.assert_allclose(uv[0], [BOX[0] + BOX[2] / 2, BOX[1] + BOX[3] / 2], atol=1e-6)
        # The side midpoints land inside the crop, at least one on its border.
        mids = np.array([[BOX[0], 650], [BOX[0] + BOX[2], 650], [1650, BOX[1]],
                         [1650, BOX[1] + BOX[3]]])
        q, qv = crop.from_input(mids)
        assert qv.all()
        assert (q >= -0.5 - 1e-6).all() and (q <= 255.5 + 1e-6).all()
        # One touches the border (of [-0.5, 255.5]) to rounding.
        assert np.isclose(np.abs(q - 127.5).max(), 128.0, atol=1e-6)
    crop = fishproj.make_crop_camera(lens, (W, H), fishproj.Box(*BOX), fishproj.Projection.DS,
                                     width=128, height=192, margin=0.2)
    assert (crop.width, crop.height) == (128, 192)
    assert isinstance(crop.camera, fishproj.DoubleSphere)
    # The DS crop takes the input lens's xi and alpha.
    np.testing.assert_allclose(crop.camera.params[4:], MV_2P4MP_195[4:])


def test_point_transfer_round_trip(lens, rng):
    crop = fishproj.make_crop_camera(lens, (W, H), BOX, "DS")
    uv = rng.uniform(0, 255, (500, 2))
    x, valid = crop.to_input(uv)
    back, bvalid = crop.from_input(x)
    assert valid.all() and bvalid.all()
    # Two exact mappings in double: 1e-7 crop px.
    np.testing.assert_allclose(back, uv, atol=1e-7)
    # Into the caller's arrays (Camera.project's rules): the same values, the same objects.
    out = (np.full((500, 2), np.nan), np.zeros(500, bool))
    r = crop.to_input(uv, out=out)
    assert r[0] is out[0] and r[1] is out[1] and out[1].all()
    np.testing.assert_array_equal(out[0], x)
    wide = np.zeros((500, 4))
    wide[:, :2] = x
    r = crop.from_input(wide[:, :2], out=(wide[:, 2:], None))
    np.testing.assert_array_equal(wide[:, 2:], back)
    assert r[1].all()
    with pytest.raises(ValueError, match=r"from_input: out\[0\] \(uv_crop\) shares memory"):
        crop.from_input(wide[:, :2], out=(wide[:, 1:3], None))
    with pytest.raises(TypeError, match=r"to_input: out\[0\] \(uv_input\) must have dtype "
                       r"float64 like the uv, got float32"):
        crop.to_input(uv, out=(out[0].astype(np.float32), None))
    # float32 pixels give float64 results all the same.
    with pytest.raises(TypeError, match=r"out\[0\] \(uv_input\) must have dtype float64, got"):
        crop.to_input(uv.astype(np.float32), out=(out[0].astype(np.float32), None))


def scene_image(channels, dtype):
    yy, xx = np.mgrid[0:H, 0:W]
    img = np.stack([(xx * 0.13) % 256, (yy * 0.21) % 256, ((xx + yy) * 0.07) % 256,
                    np.full_like(xx, 200.0)], axis=-1)[..., :channels]
    return img.astype(dtype)


def test_warp_crop_and_map_against_cv2(lens):
    cv2 = pytest.importorskip("cv2")
    img = scene_image(3, np.uint8)
    crop = fishproj.make_crop_camera(lens, (W, H), BOX, "PH")
    out = fishproj.warp_crop(img, crop)
    assert out.shape == (256, 256, 3) and out.dtype == np.uint8
    map_x, map_y, valid = fishproj.make_warp_map(crop)
    assert map_x.shape == (256, 256) and map_x.dtype == np.float32 and valid.dtype == np.bool_
    ref = cv2.remap(img, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
    # fishproj's 8-bit sampling is cv::remap's arithmetic; the README states agreement within one
    # gray level (OpenCV's fixed-point coordinates round differently).
    assert np.abs(out.astype(int) - ref.astype(int)).max() <= 1
    # The map is the exact mapping within the grid's accuracy (0.05 px, tests/test_warp.cpp).
    uv = np.stack(np.meshgrid(np.arange(256.0), np.arange(256.0)), axis=-1).reshape(-1, 2)
    exact, ev = crop.to_input(uv)
    m = valid.reshape(-1)
    assert m.any()
    got = np.stack([map_x.reshape(-1), map_y.reshape(-1)], axis=1)
    assert np.abs(got[m] - exact[m]).max() < 0.05
    ex, ey, evalid = fishproj.make_warp_map(crop, exact=True)
    np.testing.assert_array_equal(evalid, valid)


def test_warp_crop_dtypes_and_layouts(lens):
    crop = fishproj.make_crop_camera(lens, (W, H), BOX, "DS")
    f = scene_image(4, np.float32)
    out = fishproj.warp_crop(f, crop, anti_alias="supersample")
    assert out.shape == (256, 256, 4) and out.dtype == np.float32
    gray = scene_image(1, np.uint8)[..., 0]
    g = fishproj.warp_crop(gray, crop)
    assert g.shape == (256, 256)
    # A non-contiguous view (one channel of a 3-channel image) equals its contiguous copy.
    rgb = scene_image(3, np.uint8)
    np.testing.assert_array_equal(fishproj.warp_crop(rgb[..., 1], crop),
                                  fishproj.warp_crop(np.ascontiguousarray(rgb[..., 1]), crop))
    # Border value outside the image.
    far = fishproj.make_crop_camera(lens, (W, H), (1800, 0, 300, 300), "PH")
    b = fishproj.warp_crop(rgb, far, border=[10, 20, 30])
    mx, my, valid = fishproj.make_warp_map(far)
    assert (~valid).any()
    # Every bilinear tap is outside the image where the point is a pixel or more beyond its edge
    # (or the models are invalid there); points within a pixel of it blend border and image.
    outside = (mx <= -1) | (my <= -1) | (mx >= W) | (my >= H)
    assert outside.any() and not (outside & valid).any()
    np.testing.assert_array_equal(b[outside], np.tile([10, 20, 30], (outside.sum(), 1)))


def test_crop_errors(lens):
    crop = fishproj.make_crop_camera(lens, (W, H), BOX, "DS")
    with pytest.raises(TypeError, match="uint8 or float32"):
        fishproj.warp_crop(np.zeros((H, W, 3), np.float64), crop)
    with pytest.raises(ValueError, match="1, 3 or 4 channels"):
        fishproj.warp_crop(np.zeros((H, W, 2), np.uint8), crop)
    with pytest.raises(ValueError, match="made for 1920x1200"):
        fishproj.warp_crop(np.zeros((100, 100, 3), np.uint8), crop)
    with pytest.raises(ValueError, match="anti_alias"):
        fishproj.warp_crop(np.zeros((H, W, 3), np.uint8), crop, anti_alias="blur")
    with pytest.raises(ValueError):
        fishproj.make_crop_camera(lens, (W, H), (np.nan, 0, 10, 10), "DS")
    with pytest.raises(ValueError):
        fishproj.make_crop_camera(lens, (W, H), (5000, 5000, 10, 10), "DS")
    with pytest.raises(ValueError, match="unknown projection 'XX'"):
        fishproj.make_crop_camera(lens, (W, H), BOX, "XX")
    with pytest.raises(ValueError, match="image_size"):
        fishproj.make_crop_camera(lens, (0, H), BOX, "DS")
    with pytest.raises(ValueError, match=r"shape \(N, 2\)"):
        crop.to_input(np.zeros((3, 3)))
