target_sources(foeground PRIVATE camera.cc one_line.cc)
foeground_test(core_camera_test camera_test.cc)
foeground_test(core_one_line_test one_line_test.cc)
foeground_test(core_neighbor_grid_test neighbor_grid_test.cc)
