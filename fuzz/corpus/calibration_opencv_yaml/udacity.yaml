%YAML:1.0
---
# Written by foeground calibrate: 16 of 18 images, 9x6 inner-corner chessboard, RMS 0.873 px.
# camera_height / fps are not measured by the calibration; they were given on the command line.
# camera_height 1.4 m is an assumption (typical passenger car, 1.2-1.5 m), not a measurement.
# calibration7.jpg and calibration15.jpg (1281x721) were left out: all images must be 1280x720.
# Images: Udacity CarND-Advanced-Lane-Lines camera_cal (MIT licence).
image_width: 1280
image_height: 720
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1.1618988234599478e+03, 0., 6.7537818257985577e+02, 0.,
       1.1574300076577586e+03, 3.8802293697758137e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -2.8211942684515756e-01, 1.6409166596644723e-01,
       -2.9917001138762047e-04, 3.7717414997918226e-04,
       -2.9109627412910039e-01 ]
camera_height: 1.3999999999999999e+00
fps: 25.
avg_reprojection_error: 8.7298312089277075e-01
