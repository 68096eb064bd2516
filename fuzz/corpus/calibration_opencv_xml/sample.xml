<?xml version="1.0"?>
<opencv_storage>
<calibration_time>"Sat 01 Jan 2022 10:00:00 AM UTC"</calibration_time>
<image_width>1280</image_width>
<image_height>720</image_height>
<camera_matrix type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    1.15725e+03 0. 6.66125e+02 0. 1.1525e+03 3.8975e+02 0. 0. 1.</data></camera_matrix>
<distortion_coefficients type_id="opencv-matrix">
  <rows>1</rows>
  <cols>5</cols>
  <dt>d</dt>
  <data>
    -2.38e-01 -8.5e-02 -8.0e-04 -1.0e-04 1.06e-01</data></distortion_coefficients>
<camera_height>1.4</camera_height>
<fps>25.</fps>
</opencv_storage>
