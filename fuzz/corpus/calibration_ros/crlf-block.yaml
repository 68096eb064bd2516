image_width: 1280
image_height: 720
camera_name: 'cam one'
camera_matrix:
  rows: 3
  cols: 3
  data:
    - 1157.25
    - 0
    - 666.125
    - 0
    - 1152.5
    - 389.75
    - 0
    - 0
    - 1
distortion_model: rational_polynomial  # 8 coefficients
distortion_coefficients: {rows: 1, cols: 8, data: [-0.2, 0.01, 0, 0, 0, 0.1, 0, 0]}
