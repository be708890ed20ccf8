cam0:
  camera_model: ds
  distortion_coeffs: []
  distortion_model: none
  intrinsics: [-0.172, 1.593, 158.28, 158.27, 254.96, 256.88]
  resolution: [512, 512]
