"""Cameras: project / unproject of numpy arrays against the models' formulas, masks, Jacobians,
array layouts and the error paths."""
import platform
import subprocess
import sys

import numpy as np
import pytest

import fishproj
from conftest import MV_2P4MP_195, sphere_points

K4 = [400.0, 410.0, 320.5, 240.5]
KB4 = K4 + [0.02, -0.01, 0.003, -0.0005]


def ref_project(name, k, p):
    """The projections of DESIGN.md written with numpy (float64)."""
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    fx, fy, cx, cy = k[:4]
    rho = np.hypot(x, y)
    if name == "pinhole":
        mx, my = x / z, y / z
    elif name in ("equidistant", "kb4"):
        theta = np.arctan2(rho, z)
        if name == "kb4":
            t2 = theta * theta
            theta = theta * (1 + t2 * (k[4] + t2 * (k[5] + t2 * (k[6] + t2 * k[7]))))
        mx, my = theta * x / rho, theta * y / rho
    elif name == "ds":
        xi, alpha = k[4], k[5]
        d1 = np.sqrt(x * x + y * y + z * z)
        kk = xi * d1 + z
        d2 = np.sqrt(x * x + y * y + kk * kk)
        n = alpha * d2 + (1 - alpha) * kk
        mx, my = x / n, y / n
    elif name == "cc":
        mx, my = np.arctan2(x, z), y / np.hypot(x, z)
    elif name == "ec":
        mx, my = np.arctan2(x, z), np.arctan2(y, np.hypot(x, z))
    elif name in ("ucm", "eucm"):
        alpha = k[4]
        beta = k[5] if name == "eucm" else 1.0
        n = alpha * np.sqrt(beta * rho * rho + z * z) + (1 - alpha) * z
        mx, my = x / n, y / n
    elif name == "fov":
        w = k[4]
        a = np.arctan2(2 * np.tan(w / 2) * rho, z)
        mx, my = a / (w * rho) * x, a / (w * rho) * y
    elif name in ("radtan", "omni"):
        if name == "radtan":
            k1, k2, p1, p2, k3 = k[4:9]
            xp, yp = x / z, y / z
        else:
            xi, k1, k2, p1, p2 = k[4:9]
            k3 = 0.0
            n = z + xi * np.sqrt(x * x + y * y + z * z)
            xp, yp = x / n, y / n
        r2 = xp * xp + yp * yp
        radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
        mx = xp * radial + 2 * p1 * xp * yp + p2 * (r2 + 2 * xp * xp)
        my = yp * radial + p1 * (r2 + 2 * yp * yp) + 2 * p2 * xp * yp
    return np.stack([fx * mx + cx, fy * my + cy], axis=1)


MODELS = [("pinhole", K4, 80, fishproj.Pinhole), ("equidistant", K4, 170, fishproj.Equidistant),
          ("ds", MV_2P4MP_195, 97, fishproj.DoubleSphere),
          ("cc", K4, 80, fishproj.CentralCylindrical),
          ("ec", K4, 170, fishproj.EquidistantCylindrical),
          ("kb4", KB4, 100, fishproj.KannalaBrandt4),
          ("ucm", K4 + [0.6], 100, fishproj.UnifiedCamera),
          ("eucm", K4 + [0.6, 1.1], 100, fishproj.ExtendedUnifiedCamera),
          ("fov", K4 + [0.9], 100, fishproj.FieldOfView),
          ("radtan", K4 + [0.05, 0.01, 1e-3, -5e-4, 1e-3], 60, fishproj.PinholeRadTan),
          ("omni", [700.0, 705.0, 640.5, 480.5, 0.9, -0.05, 0.005, 1e-3, -5e-4], 100,
           fishproj.Omnidirectional)]


@pytest.mark.parametrize("name,k,max_deg,cls", MODELS)
def test_project_matches_formulas(name, k, max_deg, cls, rng):
    cam = fishproj.camera(name, k)
    assert isinstance(cam, cls) and isinstance(cam, fishproj.Camera)
    assert cam.name == name and cam.num_params == len(k)
    np.testing.assert_array_equal(cam.params, k)
    p = sphere_points(rng, 2000, max_deg)
    uv, valid = cam.project(p)
    assert uv.shape == (2000, 2) and uv.dtype == np.float64
    assert valid.shape == (2000,) and valid.dtype == np.bool_
    assert valid.all()
    # Double: the batch kernels follow the scalar model to a few ulps; 1e-9 px on values up to
    # about 2000 px leaves room for atan2 / sqrt rounding in either implementation.
    np.testing.assert_allclose(uv, ref_project(name, k, p), rtol=0, atol=1e-9)
    # Float32 input runs the float kernels: float rounding of about 1e-7 relative on 2000 px
    # plus the inputs' own rounding to float gives well under 2e-3 px.
    uv32, valid32 = cam.project(p.astype(np.float32))
    assert uv32.dtype == np.float32 and valid32.all()
    np.testing.assert_allclose(uv32, ref_project(name, k, p.astype(np.float32).astype(np.float64)),
                               rtol=0, atol=2e-3)


@pytest.mark.parametrize("name,k,max_deg,cls", MODELS)
def test_unproject_round_trip(name, k, max_deg, cls, rng):
    cam = cls(k)
    p = sphere_points(rng, 2000, max_deg)
    uv, valid = cam.project(p)
    rays, rvalid = cam.unproject(uv)
    assert rays.shape == (2000, 3) and rvalid.all()
    # Unit rays along the points: 1e-9 covers KB4's Newton iterations and double rounding.
    np.testing.assert_allclose(np.linalg.norm(rays, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(rays, p / np.linalg.norm(p, axis=1, keepdims=True), atol=1e-9)


def test_validity_mask():
    ph = fishproj.camera("ph", K4)
    p = np.array([[0.1, 0.2, 1.0], [0.1, 0.2, -1.0], [0.0, 0.0, 0.0], [np.nan, 0, 1],
                  [np.inf, 0, 1]])
    uv, valid = ph.project(p)
    np.testing.assert_array_equal(valid, [True, False, False, False, False])
    # DS: valid iff z > -w2 * d1 (DESIGN.md).
    ds = fishproj.camera("ds", MV_2P4MP_195)
    xi, alpha = MV_2P4MP_195[4:]
    w1 = alpha / (1 - alpha) if alpha <= 0.5 else (1 - alpha) / alpha
    w2 = (w1 + xi) / np.sqrt(2 * w1 * xi + xi * xi + 1)
    ang = np.radians(np.linspace(0, 179, 359))
    q = np.stack([np.sin(ang), np.zeros_like(ang), np.cos(ang)], axis=1)
    _, v = ds.project(q)
    np.testing.assert_array_equal(v, q[:, 2] > -w2)
    # Unprojection: EF is valid inside theta < pi only.
    ef = fishproj.camera("ef", K4)
    uv = np.array([[320.5 + 400 * 3.0, 240.5], [320.5 + 400 * 3.2, 240.5]])
    _, v = ef.unproject(uv)
    np.testing.assert_array_equal(v, [True, False])


@pytest.mark.parametrize("name,k,max_deg,cls", MODELS)
def test_jacobians_central_differences(name, k, max_deg, cls, rng):
    cam = cls(k)
    p = sphere_points(rng, 50, max_deg * 0.95)
    uv, valid, J = cam.project(p, jacobians=True)
    assert J.shape == (50, 2, 3)
    h = 1e-6
    for c in range(3):
        e = np.zeros(3)
        e[c] = h
        num = (cam.project(p + e)[0] - cam.project(p - e)[0]) / (2 * h)
        # Central differences have error O(h^2 f''') plus rounding O(eps |uv| / h), about 1e-6
        # px per metre here; 1e-4 relative to the derivative's size leaves room at the edges.
        np.testing.assert_allclose(J[:, :, c], num, rtol=1e-4, atol=1e-4)
    rays, rvalid, Jr = cam.unproject(uv, jacobians=True)
    assert Jr.shape == (50, 3, 2)
    for c in range(2):
        e = np.zeros(2)
        e[c] = 1e-4
        num = (cam.unproject(uv + e)[0] - cam.unproject(uv - e)[0]) / 2e-4
        # Rays change by about 1 / f = 2e-3 per pixel; a 1e-4 px step gives differences good to
        # about 1e-9, and 1e-6 absolute covers the curvature term.
        np.testing.assert_allclose(Jr[:, :, c], num, atol=1e-6)
    # Float32 Jacobians of the same points agree with the double ones to float precision.
    _, _, J32 = cam.project(p.astype(np.float32), jacobians=True)
    assert J32.dtype == np.float32
    np.testing.assert_allclose(J32, J, rtol=2e-3, atol=2e-3 * np.abs(J).max())


def test_layouts_zero_copy_and_copies(rng):
    cam = fishproj.camera("ds", MV_2P4MP_195)
    wide = rng.uniform(-1, 1, (300, 5))
    wide[:, 2] += 2.0
    ref, ref_valid = cam.project(np.ascontiguousarray(wide[:, :3]))
    # Rows of a wider array (mapped in place with their stride), every other row, a Fortran
    # array and a transposed view (copied): all the same values.
    for view, rows in [(wide[:, :3], slice(None)), (wide[::2, :3], slice(None, None, 2)),
                       (np.asfortranarray(wide[:, :3]), slice(None)),
                       (np.ascontiguousarray(wide[:, :3].T).T, slice(None))]:
        uv, valid = cam.project(view)
        np.testing.assert_array_equal(uv, ref[rows])
        np.testing.assert_array_equal(valid, ref_valid[rows])
    # Lists are taken too.
    uv, _ = cam.project(wide[:2, :3].tolist())
    np.testing.assert_array_equal(uv, ref[:2])
    # The input is not modified; threads give the same result.
    before = wide.copy()
    cam.project(wide[:, :3], threads=2)
    np.testing.assert_array_equal(wide, before)
    big = sphere_points(rng, 300_000, 95)
    np.testing.assert_array_equal(cam.project(big, threads=2)[0], cam.project(big)[0])
    # Empty batches.
    uv, valid, J = cam.project(np.zeros((0, 3)), jacobians=True)
    assert uv.shape == (0, 2) and valid.shape == (0,) and J.shape == (0, 2, 3)


def test_errors():
    cam = fishproj.camera("ds", MV_2P4MP_195)
    with pytest.raises(TypeError, match="float32 or float64"):
        cam.project(np.zeros((4, 3), dtype=np.int64))
    with pytest.raises(TypeError, match="float32 or float64"):
        cam.unproject(np.zeros((4, 2), dtype=np.float16))
    with pytest.raises(ValueError, match=r"shape \(N, 3\), got shape \(4, 2\)"):
        cam.project(np.zeros((4, 2)))
    with pytest.raises(ValueError, match=r"shape \(N, 2\)"):
        cam.unproject(np.zeros(2))
    with pytest.raises(ValueError, match="threads"):
        cam.project(np.zeros((4, 3)), threads=-1)
    with pytest.raises(ValueError, match="not finite"):
        fishproj.camera("ds", [593.55, np.nan, 959.5, 599.5, -0.172, 0.593])
    with pytest.raises(ValueError, match="outside the model's domain"):
        fishproj.camera("ds", [593.55, 593.5, 959.5, 599.5, -0.172, 1.5])
    with pytest.raises(ValueError, match="unknown camera model 'mei'"):
        fishproj.camera("mei", K4)
    with pytest.raises(ValueError, match="takes 9 parameters, got 4"):
        fishproj.camera("omni", K4)
    with pytest.raises(ValueError, match="takes 6 parameters, got 4"):
        fishproj.DoubleSphere(K4)
    with pytest.raises(ValueError, match="1-D"):
        fishproj.camera("pinhole", [[1, 2], [3, 4]])
    assert "fishproj.camera('ds'" in repr(cam)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_out_arrays_are_written_in_place(dtype, rng):
    cam = fishproj.camera("ds", MV_2P4MP_195)
    p = sphere_points(rng, 500, 97).astype(dtype)
    uv_ref, valid_ref, J_ref = cam.project(p, jacobians=True)
    valid_ref[::7] = False  # the points are all valid: out's flags must be written, not kept
    uv, valid = np.full((500, 2), np.nan, dtype), np.zeros(500, bool)
    J = np.empty((500, 3, 2), dtype).transpose(0, 2, 1)
    r = cam.project(p, jacobians=True, out=(uv, valid, J))
    assert r[0] is uv and r[1] is valid and r[2] is J
    np.testing.assert_array_equal(uv, uv_ref)
    assert valid.all()
    np.testing.assert_array_equal(J, J_ref)
    # A Jacobian array a call returned is a valid out; None entries are made fresh.
    uv2, valid2, J2 = cam.project(p[::-1], jacobians=True, out=(None, None, J_ref))
    assert J2 is J_ref
    np.testing.assert_array_equal(uv2, uv_ref[::-1])
    np.testing.assert_array_equal(J_ref, J[::-1])
    # Rows of a wider array, beside the points in the same array (no memory shared).
    wide = np.zeros((500, 6), dtype)
    wide[:, :3] = p
    uv3, valid3 = cam.project(wide[:, :3], out=(wide[:, 3:5], None))
    np.testing.assert_array_equal(wide[:, 3:5], uv_ref)
    np.testing.assert_array_equal(wide[:, :3], p)
    assert valid3.all() and (wide[:, 5] == 0).all()
    # unproject the same way, and a list for out.
    rays_ref, rvalid_ref, Jr_ref = cam.unproject(uv_ref, jacobians=True)
    rays, rvalid = np.empty((500, 3), dtype), np.empty(500, bool)
    Jr = np.empty((500, 2, 3), dtype).transpose(0, 2, 1)
    r = cam.unproject(uv_ref, jacobians=True, out=[rays, rvalid, Jr])
    assert r[0] is rays and r[2] is Jr
    np.testing.assert_array_equal(rays, rays_ref)
    np.testing.assert_array_equal(rvalid, rvalid_ref)
    np.testing.assert_array_equal(Jr, Jr_ref)
    # Invalid points clear the given flags.
    q = p.copy()
    q[::7] = np.nan
    _, v = cam.project(q, out=(None, np.ones(500, bool)))
    np.testing.assert_array_equal(v, valid_ref)
    # Empty batches.
    e = cam.project(np.zeros((0, 3), dtype), jacobians=True,
                    out=(np.empty((0, 2), dtype), np.empty(0, bool), None))
    assert e[0].shape == (0, 2) and e[2].shape == (0, 2, 3)


def test_out_array_errors(rng):
    cam = fishproj.camera("ds", MV_2P4MP_195)
    p = sphere_points(rng, 50, 90)
    uv, valid = np.empty((50, 2)), np.empty(50, bool)
    J = np.empty((50, 3, 2)).transpose(0, 2, 1)
    cases = [
        (TypeError, r"out\[0\] \(uv\) must have dtype float64 like the points, got float32",
         dict(out=(uv.astype(np.float32), valid))),
        (TypeError, r"out\[1\] \(valid\) must have dtype bool, got uint8",
         dict(out=(uv, valid.view(np.uint8)))),
        (TypeError, r"out\[0\] \(uv\) must be a numpy array or None, got list",
         dict(out=(uv.tolist(), valid))),
        (TypeError, r"out must be a tuple \(uv, valid\)", dict(out=uv)),
        (ValueError, r"out must hold 3 entries \(uv, valid, d_uv_d_point\), got 2",
         dict(out=(uv, valid), jacobians=True)),
        (ValueError, r"out must hold 2 entries \(uv, valid\), got 3", dict(out=(uv, valid, J))),
        (ValueError, r"out\[0\] \(uv\) must have shape \(50, 2\), got \(49, 2\)",
         dict(out=(uv[:49], valid))),
        (ValueError, r"out\[1\] \(valid\) must have shape \(50,\), got \(50, 1\)",
         dict(out=(uv, valid[:, None]))),
        (ValueError, r"out\[0\] \(uv\) is read-only",
         dict(out=(np.broadcast_to(uv, (50, 2)), valid))),
        (ValueError, r"out\[0\] \(uv\) must be C-contiguous .*got strides \(8, 400\)",
         dict(out=(np.asfortranarray(uv), valid))),
        (ValueError, r"out\[1\] \(valid\) must be contiguous; got strides \(2,\)",
         dict(out=(uv, np.empty(100, bool)[::2]))),
        (ValueError, r"out\[2\] \(d_uv_d_point\) must be laid out as project returns it, "
         r"strides \(48, 8, 16\).*got strides \(48, 24, 8\)",
         dict(out=(uv, valid, np.empty((50, 2, 3))), jacobians=True)),
        (ValueError, r"out\[0\] \(uv\) shares memory with the points", dict(out=(p[:, :2], valid))),
    ]
    before = p.copy()
    for error, message, kwargs in cases:
        with pytest.raises(error, match=message):
            cam.project(p, **kwargs)
    np.testing.assert_array_equal(p, before)  # nothing written on an error
    # Outputs that overlap each other (views of one buffer).
    buf = np.zeros(50 * 8)
    with pytest.raises(ValueError, match=r"out\[0\] \(uv\) and out\[2\] \(d_uv_d_point\) share"):
        cam.project(p, jacobians=True,
                    out=(buf[:100].reshape(50, 2), valid,
                         buf[50:350].reshape(50, 3, 2).transpose(0, 2, 1)))
    assert (buf == 0).all()
    with pytest.raises(ValueError, match=r"unproject: out\[0\] \(rays\) shares memory with the uv"):
        wide = np.zeros((50, 5))
        cam.unproject(wide[:, 1:3], out=(wide[:, 2:5], None))


def test_fresh_outputs_huge_page_blocks(rng):
    cam = fishproj.camera("ds", MV_2P4MP_195)
    p = sphere_points(rng, 600_000, 97)  # uv and valid: 4.8 MB + 0.6 MB, one block of >= 4 MiB
    uv, valid, J = cam.project(p, jacobians=True)
    huge = 1 << 21
    assert uv.ctypes.data % huge == 0 and J.ctypes.data % huge == 0
    assert uv.flags.c_contiguous and valid.flags.c_contiguous and uv.flags.writeable
    # The mask lies in the values' block, which lives as long as either array.
    assert valid.ctypes.data == uv.ctypes.data + uv.nbytes
    ref = valid.copy()
    del uv, J
    np.testing.assert_array_equal(valid, ref)
    small_uv, _ = cam.project(p[:1000])
    assert small_uv.ctypes.data % 64 == 0


REUSE_CHECK = """
import resource, sys
import numpy as np
import fishproj
cam = fishproj.camera("ds", [593.55, 593.51, 959.5, 599.5, -0.172, 0.593])
p = np.empty((1_000_000, 3))  # filled in place: no large temporary freed before the calls
p[:] = [0.1, -0.2, 2.0]
faults = []
for _ in range(4):
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    r = cam.project(p)
    faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
    del r
print(faults)
sys.exit(0 if sum(faults[2:]) < 9 else 1)
"""


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="glibc's malloc reuse policy")
def test_fresh_outputs_reuse_freed_memory():
    # Results dropped in a loop: from the third call on, the freed block comes back already
    # mapped (no page faults), as numpy's arrays do. A fresh interpreter, whose malloc has freed
    # no large block yet: there a block of glibc's aligned_alloc was mapped anew on every call
    # (17 MB here: about 10 huge-page faults per call, 4400 without huge pages).
    r = subprocess.run([sys.executable, "-c", REUSE_CHECK], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
