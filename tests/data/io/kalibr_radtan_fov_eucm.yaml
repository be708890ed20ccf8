cam0:
  camera_model: pinhole
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  distortion_model: radtan
  distortion_coeffs: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
  resolution: [752, 480]
cam1:
  camera_model: pinhole
  intrinsics: [279.3, 279.1, 424.5, 400.2]
  distortion_model: fov
  distortion_coeffs: [0.9245]
  resolution: [848, 800]
cam2:
  camera_model: eucm
  intrinsics: [0.6318, 1.0439, 191.11, 191.09, 254.93, 256.90]
  distortion_model: none
  distortion_coeffs: []
  resolution: [512, 512]
