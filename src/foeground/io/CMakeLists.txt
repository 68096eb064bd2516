target_sources(foeground PRIVATE calibration.cc chessboard_calibration.cc frame_source.cc
                                 run_writer.cc tracks_csv.cc)
foeground_test(io_calibration_test calibration_test.cc)
foeground_test(io_chessboard_calibration_test chessboard_calibration_test.cc)
foeground_test(io_frame_source_test frame_source_test.cc)
foeground_test(io_tracks_csv_test tracks_csv_test.cc)
foeground_test(io_bounded_queue_test bounded_queue_test.cc)
foeground_test(io_run_writer_test run_writer_test.cc)
