cam0:
  camera_model: fisheye624
  distortion_coeffs: []
  distortion_model: none
  intrinsics: [158.28, 158.27, 254.96, 256.88]
  resolution: [512, 512]
