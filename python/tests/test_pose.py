"""Pose: the absolute pose solver on exact synthetic input, MPJA / MBBA / CoMD, the hybrid rule
and the HPE metrics against their definitions."""
import numpy as np
import pytest

import fishproj
from conftest import MV_2P4MP_195

W, H = 1920, 1200


def person(rng, centre):
    """17 joints around `centre` (mm), a rough standing person 1.7 m tall."""
    return centre + rng.uniform([-250, -850, -150], [250, 850, 150], (17, 3))


@pytest.mark.parametrize("projection", ["PH", "EF", "DS", "CC", "EC"])
def test_solve_absolute_pose_exact(projection, rng):
    lens = fishproj.DoubleSphere(MV_2P4MP_195)
    joints = person(rng, np.array([1500.0, 200.0, 1800.0]))
    uv, valid = lens.project(joints)
    assert valid.all()
    lo, hi = uv.min(axis=0), uv.max(axis=0)
    box = (lo[0] - 20, lo[1] - 20, hi[0] - lo[0] + 40, hi[1] - lo[1] + 40)
    crop = fishproj.make_crop_camera(lens, (W, H), box, projection)
    in_crop = joints @ crop.R_crop_cam.T
    uv_crop, v = crop.camera.project(in_crop)
    assert v.all()
    offsets = in_crop - in_crop[0]  # relative to the pelvis, in the crop's orientation
    res = fishproj.solve_absolute_pose(crop, uv_crop, offsets)
    assert res.ok and res.status == "ok" and res.num_used == 17
    assert res.joints.shape == (17, 3) and res.used.all() and res.has_ray.all()
    # Exact input: the solve is exact to double rounding on metres-scale values (1e-6 mm).
    np.testing.assert_allclose(res.joints, joints, atol=1e-6)
    np.testing.assert_allclose(res.translation_cam, joints[0], atol=1e-6)
    assert np.nanmax(res.residuals) < 1e-6
    # A joint with weight 0 may be NaN.
    uv_nan = uv_crop.copy()
    uv_nan[3] = np.nan
    w = np.ones(17)
    w[3] = 0
    res2 = fishproj.solve_absolute_pose(crop, uv_nan, offsets, w)
    assert res2.ok and res2.num_used == 16 and not res2.used[3]


def test_solve_absolute_pose_bad_input(rng):
    lens = fishproj.DoubleSphere(MV_2P4MP_195)
    crop = fishproj.make_crop_camera(lens, (W, H), (800, 400, 300, 600), "DS")
    uv = rng.uniform(0, 255, (17, 2))
    off = rng.uniform(-500, 500, (17, 3))
    with pytest.raises(ValueError, match="uv_crop has 17 joints, offsets 16"):
        fishproj.solve_absolute_pose(crop, uv, off[:16])
    with pytest.raises(ValueError, match="formulation"):
        fishproj.solve_absolute_pose(crop, uv, off, formulation="magic")
    off[2, 1] = np.nan
    res = fishproj.solve_absolute_pose(crop, uv, off)
    assert not res.ok and "non-finite" in res.status and np.isnan(res.joints).all()
    res = fishproj.solve_absolute_pose(crop, uv[:1], off[:1])
    assert not res.ok and "fewer than 2" in res.status


def angle(a, b):
    return np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1))


def test_extent_metrics(rng):
    joints = person(rng, np.array([300.0, 0.0, 1000.0]))
    ref = max(angle(a, b) for a in joints for b in joints)
    # arccos loses precision near 0 and pi only; these angles are 30-120 deg: 1e-9 rad.
    assert abs(fishproj.mpja(joints) - ref) < 1e-9
    assert abs(fishproj.max_pairwise_angle(joints) - ref) < 1e-9
    assert abs(fishproj.comd(joints) - np.linalg.norm(joints, axis=1).mean()) < 1e-9
    lens = fishproj.DoubleSphere(MV_2P4MP_195)
    box = (900.0, 500.0, 200.0, 300.0)
    pts = np.array([[900, 500], [1100, 500], [1100, 800], [900, 800], [900, 650], [1100, 650],
                    [1000, 500], [1000, 800]], float)
    rays, _ = lens.unproject(pts)
    ref = max(angle(a, b) for a in rays for b in rays)
    assert abs(fishproj.mbba(lens, box) - ref) < 1e-9
    with pytest.raises(ValueError):
        fishproj.mbba(lens, (0, 0, 0, 10))
    with pytest.raises(ValueError):
        fishproj.mpja(np.zeros((3, 3)))


def test_hybrid_rule():
    rule = fishproj.HybridRule()
    assert rule.name == "H_MBBA_110" and rule.threshold_deg == pytest.approx(110)
    assert rule.choose(np.radians(100)) == fishproj.Projection.PH
    assert rule.choose(np.radians(110)) == fishproj.Projection.DS
    r135 = fishproj.HybridRule(135, "EF", "EC")
    assert r135.name == "H_MBBA_135_EF_EC" and r135.below == fishproj.Projection.EF
    lens = fishproj.DoubleSphere(MV_2P4MP_195)
    small, wide = (900, 500, 100, 100), (0, 0, 1920, 1200)
    assert rule.choose_for_box(lens, small) == fishproj.Projection.PH
    assert rule.choose_for_box(lens, wide) == fishproj.Projection.DS
    with pytest.raises(ValueError):
        rule.choose(np.nan)


def test_hpe_metrics(rng):
    gt = person(rng, np.array([0.0, 0.0, 3000.0]))
    pred = gt + rng.normal(0, 60, gt.shape)
    abs_err = np.linalg.norm(pred - gt, axis=1)
    rel_err = np.linalg.norm((pred - pred[0]) - (gt - gt[0]), axis=1)
    np.testing.assert_allclose(fishproj.joint_errors(pred, gt), abs_err, atol=1e-9)
    np.testing.assert_allclose(fishproj.relative_joint_errors(pred, gt), rel_err, atol=1e-9)
    mean_err = np.linalg.norm((pred - pred.mean(0)) - (gt - gt.mean(0)), axis=1)
    np.testing.assert_allclose(fishproj.relative_joint_errors(pred, gt, centering="mean"),
                               mean_err, atol=1e-9)
    assert fishproj.pck(rel_err, 150) == pytest.approx(100 * (rel_err <= 150).mean())
    thresholds = np.arange(0, 151, 5)
    assert fishproj.auc(rel_err) == pytest.approx(
        np.mean([100 * (rel_err <= t).mean() for t in thresholds]))
    s = fishproj.sample_metrics(pred, gt)
    assert s["mpjpe"] == pytest.approx(rel_err.mean()) and s["num_joints"] == 17
    assert s["a_mpjpe"] == pytest.approx(abs_err.mean())
    # Procrustes of a scaled, rotated, shifted copy is exact (1e-6 mm on metres).
    c, sn = np.cos(0.3), np.sin(0.3)
    R = np.array([[c, -sn, 0], [sn, c, 0], [0, 0, 1]])
    moved = 1.3 * gt @ R.T + [10, 20, 30]
    np.testing.assert_allclose(fishproj.procrustes_aligned(moved, gt), gt, atol=1e-6)
    acc = fishproj.MetricAccumulator()
    assert np.isnan(acc.summary()["mpjpe"])
    acc.add(pred, gt)
    acc.add(gt, gt)
    assert acc.summary()["mpjpe"] == pytest.approx(rel_err.mean() / 2)
    assert len(acc.per_joint_mpjpe()) == 17
    with pytest.raises(ValueError):
        fishproj.joint_errors(pred, gt[:16])
    with pytest.raises(ValueError):
        fishproj.sample_metrics(pred, gt, root_joint=40)
    with pytest.raises(ValueError, match="centering"):
        fishproj.sample_metrics(pred, gt, centering="median")
