cam0:
  camera_model: eucm
  distortion_coeffs: []
  distortion_model: none
  intrinsics: [0.62, 1.1, 158.28, 158.27, 254.96, 256.88]
  resolution: [512, 512]
