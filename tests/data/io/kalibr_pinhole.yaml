cam0:
  camera_model: pinhole
  distortion_coeffs: []
  distortion_model: none
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  resolution: [752, 480]
