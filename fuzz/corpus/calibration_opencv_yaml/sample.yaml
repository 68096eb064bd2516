%YAML:1.0
---
calibration_time: "Sat 01 Jan 2022 10:00:00 AM UTC"
nr_of_frames: 17
image_width: 1280
image_height: 720
board_width: 9
board_height: 6
square_size: 1.
flags: 0
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1.1572500000000000e+03, 0., 6.6612500000000000e+02, 0.,
       1.1525000000000000e+03, 3.8975000000000000e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -2.3800000000000000e-01, -8.5000000000000006e-02,
       -8.0000000000000004e-04, -1.0000000000000000e-04,
       1.0600000000000000e-01 ]
avg_reprojection_error: 8.5e-01
camera_height: 1.4
fps: 25.
