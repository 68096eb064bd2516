target_sources(foeground PRIVATE calibration.cc)
    foeground_test(io_calibration_test calibration_test.cc)
