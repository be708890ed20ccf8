#!/usr/bin/env python3
"""Absolute 3D poses of the README's sample from Python: fishproj's per-person pipeline with the
converted BlazePose landmark model run by XNNPACK (fishproj.XnnpackModel, where the module has
it) or OpenCV DNN (cv2.dnn) in Python.

    bash scripts/setup_models.sh                        # models/blazepose_{lite,full,heavy}.onnx
    build/examples/fishproj_make_sample --out data/sample
    PYTHONPATH=build/python /usr/bin/python3 examples/python/pose_blazepose.py --out poses.json

The network adapters are the classes `BlazePoseXnnpack(model)` and `BlazePoseOpenCV(net)`:
crop in (256x256 RGB uint8), 2D crop pixels and metric 3D offsets out, with BlazePose's
conventions (docs/network.md): landmark x, y have the pixel edge at 0 (crop pixel = x - 0.5),
world landmarks are metres from the hips' midpoint in the crop camera's axes. Their
`crop_options` tell fishproj.estimate_person the crop BlazePose needs: 256x256, the box's longer
side spanning 1 / 1.25 of it (margin 0.25). Any other runtime (onnxruntime, PyTorch) only
replaces that class. --runtime picks one (default: xnnpack where fishproj.xnnpack_available,
the faster, as fishproj_pose's default).
"""
import argparse
import json
import pathlib
import sys

import cv2
import numpy as np

import fishproj

ROOT = pathlib.Path(__file__).resolve().parents[2]
BODY = 33  # BlazePose's body landmarks (of 39 with the auxiliary ones)


def prediction(landmarks, presence, world):
    """BlazePose's outputs as fishproj.estimate_person takes them."""
    lm = landmarks.reshape(-1, 5)[:BODY]
    uv = lm[:, :2].astype(np.float64) - 0.5           # pixel centres at integers
    offsets = world.reshape(-1, 3)[:BODY].astype(np.float64) * 1000.0  # m -> mm
    confidence = 1.0 / (1.0 + np.exp(-lm[:, 3].astype(np.float64)))
    return uv, offsets, confidence, float(presence.reshape(-1)[0])


class BlazePoseOpenCV:
    """A crop network for fishproj.estimate_person over a cv2.dnn BlazePose landmark model."""

    # The crop BlazePose was trained on: square, the body within 1 / 1.25 of it.
    crop_options = {"width": 256, "height": 256, "margin": 0.25}

    def __init__(self, net):
        self.net = net

    def __call__(self, crop):
        blob = cv2.dnn.blobFromImage(crop, 1.0 / 255.0, swapRB=False, crop=False, ddepth=cv2.CV_32F)
        self.net.setInput(blob, "input")
        return prediction(*self.net.forward(["landmarks", "presence", "world_landmarks"]))


class BlazePoseXnnpack:
    """The same over a fishproj.XnnpackModel (NHWC: the crop goes in as it is)."""

    crop_options = BlazePoseOpenCV.crop_options

    def __init__(self, model):
        self.model = model

    def __call__(self, crop):
        return prediction(*self.model.run(crop, scale=1.0 / 255.0))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--image", default=str(ROOT / "data/sample/basketball_ds.png"))
    parser.add_argument("--camera", default=str(ROOT / "examples/data/sample/camera.json"))
    parser.add_argument("--boxes", default=str(ROOT / "examples/data/sample/boxes.json"))
    parser.add_argument("--model", default=str(ROOT / "models/blazepose_full.onnx"))
    parser.add_argument("--projection", default="hybrid", help="ph, ef, ds, cc, ec or hybrid")
    parser.add_argument("--runtime", choices=["opencv", "xnnpack"],
                        default="xnnpack" if fishproj.xnnpack_available else "opencv",
                        help="the network's runtime (default: %(default)s)")
    parser.add_argument("--out", help="poses JSON to write")
    args = parser.parse_args(argv)
    for what, path, how in [("model", args.model, "bash scripts/setup_models.sh"),
                            ("image", args.image,
                             "build/examples/fishproj_make_sample --out data/sample")]:
        if not pathlib.Path(path).is_file():
            print(f"pose_blazepose.py: {what} '{path}' not found; make it with: {how}",
                  file=sys.stderr)
            return 1
    try:
        cam = fishproj.read_calibration(args.camera)[0]
        with open(args.boxes) as f:
            boxes = json.load(f)
    except (fishproj.FileError, OSError, ValueError) as e:
        print(f"pose_blazepose.py: {e}", file=sys.stderr)
        return 1
    bgr = cv2.imread(args.image, cv2.IMREAD_COLOR)
    if bgr is None:
        print(f"pose_blazepose.py: cannot read '{args.image}'", file=sys.stderr)
        return 1
    rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    if args.runtime == "xnnpack":
        if not fishproj.xnnpack_available:
            print(f"pose_blazepose.py: --runtime xnnpack: {fishproj.xnnpack_absent_reason}",
                  file=sys.stderr)
            return 1
        network = BlazePoseXnnpack(fishproj.XnnpackModel(
            args.model, ["landmarks", "presence", "world_landmarks"]))
    else:
        network = BlazePoseOpenCV(cv2.dnn.readNetFromONNX(args.model))
    projection = None if args.projection == "hybrid" else args.projection.upper()
    people = []
    for box in boxes:
        try:
            e = fishproj.estimate_person(network, cam.camera, rgb, box, projection=projection)
        except (ValueError, RuntimeError) as err:
            print(f"box {box}: {err}")
            continue
        root = e["root_mm"]
        print(f"box {box}: {e['projection'].name} (MBBA {e['mbba_deg']:.1f} deg), presence "
              f"{e['presence']:.2f}, root ({root[0]:.0f}, {root[1]:.0f}, {root[2]:.0f}) mm, "
              f"network {e['times']['network_ms']:.1f} ms")
        people.append({"box": list(box), "runtime": args.runtime, "projection": e["projection"].name,
                       "mbba_deg": e["mbba_deg"], "presence": e["presence"],
                       "root_mm": root.tolist(), "joints_mm": e["joints_mm"].tolist(),
                       "uv_image": np.where(e["uv_valid"][:, None], e["uv_input"], None).tolist()})
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"image": args.image, "people": people}, f, indent=1)
        print(f"wrote {args.out}")
    return 0 if people else 1


if __name__ == "__main__":
    sys.exit(main())
