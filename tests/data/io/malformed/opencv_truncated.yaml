%YAML:1.0
---
image_width: 512
image_height: 512
K: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1.9097847715128717e+02, 0., 2.5493170605935475e+02, 0.,
       1.9097330705212261e+02, 2.5