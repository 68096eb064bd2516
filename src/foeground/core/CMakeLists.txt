target_sources(foeground PRIVATE camera.cc)
foeground_test(core_camera_test camera_test.cc)
