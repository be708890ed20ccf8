cam0:
  camera_model: omni
  distortion_coeffs: [0.01, 0.002, 0.0003, 0.00004]
  distortion_model: equidistant
  intrinsics: [1.7, 1500.0, 1490.0, 640.0, 480.0]
  resolution: [1280, 960]
