cam0:
  camera_model: omni
  intrinsics: [1.7249, 1512.25, 1510.43, 639.6, 478.1]
  distortion_model: radtan
  distortion_coeffs: [-0.1763, 0.3014, 0.00046, -0.00021]
  resolution: [1280, 960]
cam1:
  camera_model: omni
  intrinsics: [1.6913, 1498.7, 1497.9, 642.3, 481.0]
  distortion_model: none
  distortion_coeffs: []
  resolution: [1280, 960]
