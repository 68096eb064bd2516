%YAML:1.0
---
image_width: 1226
image_height: 370
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 7.0709120000000000e+02, 0., 6.0188730000000000e+02, 0.,
       7.0709120000000000e+02, 1.8311040000000000e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
