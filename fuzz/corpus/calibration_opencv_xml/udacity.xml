<?xml version="1.0"?>
<opencv_storage>
<!-- converted from data/udacity-highway/calib.yaml -->
<image_width>1280</image_width>
<image_height>720</image_height>
<camera_matrix type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    1.1618988234599478e+03 0. 6.7537818257985577e+02 0.
    1.1574300076577586e+03 3.8802293697758137e+02 0. 0. 1.</data></camera_matrix>
<distortion_coefficients type_id="opencv-matrix">
  <rows>1</rows>
  <cols>5</cols>
  <dt>d</dt>
  <data>
    -2.8211942684515756e-01 1.6409166596644723e-01
    -2.9917001138762047e-04 3.7717414997918226e-04
    -2.9109627412910039e-01</data></distortion_coefficients>
<camera_height>1.3999999999999999e+00</camera_height>
<fps>25.</fps>
<avg_reprojection_error>8.7300000000000000e-01</avg_reprojection_error>
</opencv_storage>
