#!/usr/bin/python3
"""Writes the seed corpora of the fuzz harnesses: corpus/readers/ and corpus/models/.

Run from anywhere with Debian's /usr/bin/python3; the files are committed, so this is needed
only to change the seeds. Reader seeds are the test calibration files (tests/data/io), each
prefixed with the byte that picks its reader and with the byte of the detecting reader, and
inputs that once broke a reader. Model seeds are ordinary cameras of every model with points
and pixels over their images, and inputs that once broke a model's contract.
"""
import pathlib
import struct

HERE = pathlib.Path(__file__).resolve().parent
DATA = HERE.parent / "tests" / "data" / "io"

# Reader bytes, as in fuzz_readers.cpp.
BASALT, KALIBR, OPENCV, ANY = 0, 1, 2, 3
# Model order, as in fuzz_models.cpp: float models are 0..10, double models 11..21.
MODELS = ["pinhole", "equidistant", "ds", "cc", "ec", "kb4", "ucm", "eucm", "fov", "radtan", "omni"]


def write(folder, name, data):
    path = HERE / "corpus" / folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)


def readers():
    for path in sorted(DATA.glob("**/*")):
        if not path.is_file():
            continue
        text = path.read_bytes()
        kind = BASALT if path.name.startswith("basalt") else (
            OPENCV if path.name.startswith("opencv") else KALIBR)
        stem = path.relative_to(DATA).as_posix().replace("/", "_")
        write("readers", f"{stem}.{kind}", bytes([kind]) + text)
        write("readers", f"{stem}.any", bytes([ANY]) + text)
    # Once escaped as nlohmann::json::out_of_range instead of FileError.
    write("readers", "json_number_overflow", bytes([BASALT]) + b"1e999")
    write("readers", "json_fx_overflow", bytes([BASALT]) + (
        b'{"value0":{"intrinsics":[{"camera_type":"ds","intrinsics":{"fx":1e999}}]}}'))
    # Once overflowed rows * cols (signed, undefined behaviour).
    opencv = (DATA / "opencv_fisheye.yaml").read_text()
    huge = opencv.replace("rows: 3", "rows: 4294967296", 1).replace("cols: 3", "cols: 4294967296", 1)
    write("readers", "opencv_rows_cols_overflow", bytes([OPENCV]) + huge.encode())


def model_seed(name, double, params, records):
    fmt = "d" if double else "f"
    index = MODELS.index(name) + (len(MODELS) if double else 0)
    data = bytes([index]) + struct.pack(f"<{len(params)}{fmt}", *params)
    for r in records:
        data += struct.pack(f"<3{fmt}", *r)
    write("models", f"{name}_{'double' if double else 'float'}_{model_seed.count}", data)
    model_seed.count += 1


model_seed.count = 0

# Points (x, y, z) that are also pixels (x, y): in front, off axis, behind, on the axis, and
# pixels across a 640 x 480 image.
RECORDS = [(0, 0, 1), (1, 2, 3), (-1, 0.5, 0.2), (0.3, -0.2, -1), (1e-3, 0, 1), (0, 0, -1),
           (5, 5, 1), (320, 240, 1), (100, 400, 2), (640, 0, 0.5), (-50, 700, -3), (330, 250, 7)]

CAMERAS = {
    "pinhole": [[300, 300, 320, 240], [100, 120, 300, 260]],
    "equidistant": [[180, 180, 320, 240]],
    "ds": [[158.28, 158.27, 254.96, 256.88, -0.172, 0.593], [300, 300, 320, 240, 0.2, 0.5],
           [300, 300, 320, 240, -0.5, 0.2], [250, 250, 320, 240, 0.9, 0.9]],
    "cc": [[200, 200, 320, 240]],
    "ec": [[100, 100, 320, 240]],
    "kb4": [[380, 380, 640, 400, 0.01, -0.002, 0.0004, -0.00005],
            [300, 300, 320, 240, -0.3, 0.1, -0.02, 0.001]],
    # A wide unified lens (alpha > 0.5: the image is a disk) and a narrow one.
    "ucm": [[250, 250, 320, 240, 0.6], [300, 300, 320, 240, 0.3]],
    "eucm": [[158, 158, 255, 257, 0.6, 1.1], [300, 300, 320, 240, 0.4, 0.8]],
    # A fisheye's w and a w near pi (the projection reaches far behind the camera).
    "fov": [[300, 300, 320, 240, 0.92], [250, 250, 320, 240, 2.8]],
    # EuRoC's radtan lens (k3 = 0), and a strong barrel distortion whose polynomial folds back
    # inside the image (the unprojection's domain edge, and pixels that need the log-r start).
    "radtan": [[458.654, 457.296, 367.215, 248.375, -0.2834, 0.07396, 0.000194, 1.76e-05, 0],
               [300, 300, 320, 240, -0.3, 0.1, 0.001, -0.001, -0.02]],
    # Mei's omnidirectional model: a catadioptric xi > 1 and a fisheye xi < 1.
    "omni": [[760, 760, 320, 240, 1.5, -0.2, 0.1, 0.001, 0.001],
             [300, 300, 320, 240, 0.8, 0.05, -0.01, 0.0, 0.0]],
}
# Pixels far outside the image, where the radial-tangential unprojection first solves for the
# radius in log r (detail::RadTan::undistort): for the models with that distortion.
FAR_RECORDS = [(320 + 4000, 240 + 3000, 1), (320 - 9000, 240, 2), (320, 240 + 3e5, -1)]


def models():
    for name, cams in CAMERAS.items():
        for params in cams:
            records = RECORDS + (FAR_RECORDS if name in ("radtan", "omni") else [])
            for double in (False, True):
                model_seed(name, double, params, records)
    # Once returned true with infinite outputs: extreme parameters that passed params_valid().
    model_seed("cc", True, [200, 5.43e-312, 1.86e-307, 0], [(0, 0, 1)])
    model_seed("pinhole", True, [300, 4.46e304, 320, 240], [(1, 2, 3), (320, 240, 1)])
    model_seed("kb4", True, [300, 300, 320, 240, 1e246, 0, 0, 0], [(1, 2, 3), (320, 240, 1)])
    # DS, alpha = 0.5: pixels about 1e6 normalised units from the centre once missed their
    # round trip by 0.04 px.
    model_seed("ds", True, [300, 300, 320, 240, 0.2, 0.5],
               [(320 + 3e8, 240, 1), (320 - 2e8, 240 + 2e8, 1), (320, 240 + 3e8, 1)])
    # DS, xi = -1: a far pixel's ray lies where k = xi d1 + z cancels (fuzz_models.cpp,
    # imprecise_projection); its round trip missed by more than the conditioning allows.
    model_seed("ds", False, [300, 300, 320, -0.2, -1, 0.001],
               [(0, -1258291.125, 4.17e-08), (320, 240, 1), (330, 250, 7)])
    # FOV, w = 9.46e-31 (float) and 2.4e-259 (double): the scaled point (2 t x, 2 t y, z)
    # underflowed and valid points got an infinite or NaN pixel (whose NaN also made uv differ
    # with and without Jacobians); w below FieldOfView::min_w() is now invalid, and the
    # validity is that of the scaled point.
    model_seed("fov", False, [300, 300, 320, 240, 9.46e-31], [(0.031, -0.02, -1), (1, 2, 3)])
    model_seed("fov", True, [300, 300, 320, 7.46e-316, 2.37e-259],
               [(4.667e-62, -2.3537e-185, 4.0697e-312), (1, 2, 3)])
    # KB4 (float), fy = 2.5e7 >> fx = 380, a point just off the negative axis: the point
    # Jacobian's radial entry came out of g + w q0^2 with g >> its value, and the batch one
    # (atan2 an ulp from std's) differed from the scalar by 8e-4 of it
    # (detail::radial_jacobian()). The input as the fuzzer found it.
    write("models", "kb4_float_radial_jacobian", bytes.fromhex(
        "050000be430000be4b000044000008004500db430ad7230000c072400000c072400000000000c07240"
        "000000c8db430ad72300c8db430ad73c6f1203bb17b7d13917000000"))

    # Omni (float), tangential coefficients p1 = 1.7e38, p2 = 1.4e33: 6 p1 overflowed and a
    # valid point's Jacobian was NaN; radial-tangential coefficients beyond +-1000 are now
    # invalid (detail::RadTan::max_coefficient()). The input as the fuzzer found it.
    write("models", "omni_float_tangential_overflow", bytes.fromhex(
        "0a00009643000096430000a0430000704300000000000000000000000000ffff7efd188d76940000000000"
        "00000000000000000000000000000000000000000000000000000000000000000000000000000000000000"
        "0000000000000000000000ffffff03000000ffffffffffffff05000000cdcc4c3fcdcc4c3d0ad723bc0000"
        "00000000000000000000000000000000803f0000803f0000004000004040000080bf000000243fcdcc4c3e"
        "9a99993ecdcc4cbeffffff006f12833a000000000000803f0004000000000000000080bf0000a0400000a0"
        "404100803f0000a043000070430000803f0000c8420000c8430000004000002044000000000000003f0000"
        "48c20000432e00007a430000e0400000874500809248000080bf"))
    # EUCM (double), fx = 0.0046, alpha = 0.4: a pixel 7e4 normalised units out, where the
    # radial column of d ray / d m cancelled and the AVX batch Jacobian differed from the scalar
    # by 1600 ulps (ExtendedUnifiedCamera::unproject now has h = mz - g r2 in closed form).
    write("models", "eucm_double_far_jacobian", bytes.fromhex(
        "120000ff0100c0723ffe00008500c0724000000000000074400000000000006e409a9999999999d93f9a99"
        "99999999e93f0000000000000000000000000000803f0000803f0000004000f7bfbfff3f00200000000000"
        "f0803f"))

    # KB4 (double), k1 = -0.3, k4 = 1e-3, a point 119 degrees off the axis: the polynomial's
    # slope cancels and moves 360 ulps per ulp of theta, so the batch Jacobian (atan2 an ulp
    # from std's) differed from the scalar by 280 ulps; the harness now allows the scalar
    # Jacobian's own spread over inputs 16 ulps away.
    write("models", "kb4_double_ill_conditioned_jacobian", bytes.fromhex(
        "100000000000c072400000000000c0724000000000000074400000000000006e40333333333333d3bf9a99"
        "99999999393f7b14ae47e17a3abffca9f1d24d62503f000001000000000000000000000000000000000000"
        "00f03f000000000000f03f00000000000000000900000000000000f0bffc53f1d24d62503f000000000000"
        "009700000000003f9a9999999999c93f333333333334d33f9a9999999999c9bf000000000000f0bffc53f1"
        "d24d62503f0000000000000097000000000000f03f00000000000000000000000000000099c93f33333333"
        "3333d33f9a9a9999999999393f7b14ae47e17a000000000000000f0100000000000008a074400000000000"
        "406f400000000000001c40"))
    # KB4 (float), fy = 2.5e7, k4 = -0.0028, a point 90 degrees off the axis: the slope cancels
    # to 0.06 and moves 130 ulps per ulp of theta, a theta the point's coordinates hardly move;
    # the harness's spread also turns the point off the axis by 4 ulps of theta.
    write("models", "kb4_float_right_angle", bytes.fromhex(
        "050000be430000be4b0000020048433e80bf004f000000000000000000000037bbc1656648433ecdccf600"
        "00000000c07740004d6260bf2d431cebe2363b3f2d431c999999c93f333333333333d33f9a999999cc"))
    # DS (double), xi = -1, alpha = 0.3125: a pixel on the circle alpha r = 1 (mz = 0) had a NaN
    # Jacobian with a true flag; where xi mz <= 0 (|xi| = 1) no point projects, and
    # unprojection is now false there.
    write("models", "ds_double_xi_minus_one", bytes.fromhex(
        "0d295c8fc2f5c86340713d0ad7a3c863401f85eb51b8000026000000000000000d000000000000f0bf0000"
        "00000000d43f9a9999999999c93f3333000000000000000d000000000000f0bf000000000000d43f9a9999"
        "999999c93f333337333333d33f9a999900000000006e40000000000000f03f00000000000059402b0000bb"
        "bbbbbbc3bbbbbbbbbbbbbbbbbbbbbbbbbbbbbbbb0000000100003443000034430000a04300007043000000"
        "00000000000000803f000080bf0000003fcdcc4c3e9a99993ecdcc4cbe000080bf6f12833a000000000000"
        "803f0000000200009643000096430000a04300007043cdcc4c3e0000003f00000000000000000000803f00"
        "00803f0000004000004040000080bf0000003fcdcc4c3e9a99993ecdcc4cbe000080bf6f128300000080bf"
        "0000a0400000a0400000803f0000a043000070430000803f0000c8420010c84300000000000080bf0000a0"
        "400000a0400000803f0000a043003d704300008040c00000a54300007a430000e0325050505050d4505000"
        "0840000000000000f0bf000000000000e03f9a999999990000000050505050505050505050505050505050"
        "37333333d33f9a999900000000006e40000000000000f03f00000000000059402b0000bbbbbbbbc3bbbbbb"
        "bbbbbbbbbbbbbbbbbbbbbbbbbb0000000100003443000034430000a0430000704300000000000000000000"
        "803f000080bf0000003fcdcc4c3e9a99993ecdcc4cbe000080bf6f12833a000000000000803f0000000200"
        "009643000096430000a04300007043cdcc4c3e0000003f00000000000000000000803f0000803f00000040"
        "00004040000080bf0000003fcdcc4c3e9a99993ecdcc4cbe000080bf6f128300000080bf0000a0400000a0"
        "400000803f0000a043000070430000803f0000c8420010c84300000000000080bf0000a0400000a0400000"
        "803f0000a043003d704300008040c00000a54300007a430000e0325050505050d450500008400000000000"
        "00f0bf000000000000e03f9a99999999000000005050505050505050505050505050505050505050505050"
        "5050505050505050505050505050505050505050505050505050505050505050d450505050505050505050"
        "50505000e03f9a99999900"))
    # Omni (double), xi = 1, a ray 1e-7 from the negative axis: z + xi d cancelled and the round
    # trip missed its pixel by 3 %; behind the camera the projection now takes
    # (xi^2 rho^2 + (xi^2 - 1) z^2) / (xi d - z).
    write("models", "omni_double_behind", bytes.fromhex(
        "150000000000c087400000000000c0874000000000000074400000000000006e40000000000000f03f9a99"
        "99999999c9bf9a9999999999b93ffca9f1d24d62503ffca9f1d24d62503f000000fc1200000062503f0000"
        "00fc0400fffffffffff90000f000c8420000c84300000040140000000000c072400000000000c072400000"
        "0000002074400000000000006e40333333333333000020d3bf9a999999999944b93ffca9"))


if __name__ == "__main__":
    readers()
    models()
