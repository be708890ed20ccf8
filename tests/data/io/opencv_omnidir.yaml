%YAML:1.0
---
image_width: 1280
image_height: 960
K: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1.5122508456e+03, 0., 6.396e+02, 0., 1.5104300121e+03, 4.781e+02, 0., 0., 1. ]
D: !!opencv-matrix
   rows: 1
   cols: 4
   dt: d
   data: [ -1.763e-01, 3.014e-01, 4.6e-04, -2.1e-04 ]
xi: !!opencv-matrix
   rows: 1
   cols: 1
   dt: d
   data: [ 1.7249 ]
