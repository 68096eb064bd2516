target_sources(foeground PRIVATE calibration.cc chessboard_calibration.cc)
    foeground_test(io_calibration_test calibration_test.cc)
        foeground_test(io_chessboard_calibration_test chessboard_calibration_test.cc)
