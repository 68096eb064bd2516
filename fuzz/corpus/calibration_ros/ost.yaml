image_width: 1280
image_height: 720
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [1157.25, 0.00000, 666.125,
         0.00000, 1152.5, 389.75,
         0.00000, 0.00000, 1.00000]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.238, -0.085, -0.0008, -0.0001, 0.106]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.00000, 0.00000, 0.00000,
         0.00000, 1.00000, 0.00000,
         0.00000, 0.00000, 1.00000]
projection_matrix:
  rows: 3
  cols: 4
  data: [1100.0, 0.00000, 660.0, 0.00000,
         0.00000, 1100.0, 390.0, 0.00000,
         0.00000, 0.00000, 1.00000, 0.00000]
