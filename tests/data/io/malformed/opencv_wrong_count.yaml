%YAML:1.0
---
image_width: 512
image_height: 512
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1.9097847715128717e+02, 0., 2.5493170605935475e+02, 0.,
       1.9097330705212261e+02, 2.5689744289965040e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -0.28, 0.07, 0.0002, 1.7e-05, 0.0 ]
xi: 1.2
