#!/usr/bin/python3
"""Writes the tiny YOLO-style ONNX detector of tests/test_detect_blazepose.cpp.

    /usr/bin/python3 tests/python/make_tiny_detector.py OUT.onnx

Input `images` float32 [1, 3, 64, 64] (RGB in [0, 1]); output `output` [1, 8, 7], rows
(cx, cy, w, h, objectness, class 0, class 1) in input pixels. One Conv whose kernel covers the
whole input, then a Reshape: every value is its bias, and the objectness of rows 0 and 1 adds
0.9 and 0.8 times the mean of the red channel, so a red image and a black one give different,
known scores. Rows 3 to 7 are zero.
"""

import sys

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

SIZE = 64
ROWS = np.zeros((8, 7), np.float32)
ROWS[0] = [32, 32, 16, 24, 0.0, 0.2, 0.95]
ROWS[1] = [33, 33, 16, 24, 0.0, 0.1, 0.90]  # overlaps row 0 (IoU 0.79)
ROWS[2] = [10, 40, 8, 12, 0.6, 0.9, 0.1]
RED_GAIN = {0: 0.9, 1: 0.8}  # objectness of these rows += gain * mean(red)


def make():
    w = np.zeros((ROWS.size, 3, SIZE, SIZE), np.float32)
    for row, gain in RED_GAIN.items():
        w[row * 7 + 4, 0] = gain / (SIZE * SIZE)
    nodes = [
        helper.make_node("Conv", ["images", "w", "b"], ["c"], kernel_shape=[SIZE, SIZE],
                         strides=[SIZE, SIZE]),
        helper.make_node("Reshape", ["c", "shape"], ["output"]),
    ]
    inits = [numpy_helper.from_array(w, "w"), numpy_helper.from_array(ROWS.reshape(-1), "b"),
             numpy_helper.from_array(np.array([1, 8, 7], np.int64), "shape")]
    graph = helper.make_graph(
        nodes, "tiny_detector",
        [helper.make_tensor_value_info("images", TensorProto.FLOAT, [1, 3, SIZE, SIZE])],
        [helper.make_tensor_value_info("output", TensorProto.FLOAT, [1, 8, 7])], inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
    model.ir_version = 7
    onnx.checker.check_model(model)
    return model


if __name__ == "__main__":
    onnx.save(make(), sys.argv[1])
