target_sources(foeground PRIVATE feature_tracker.cc min_eigen.cc outline_tracks.cc pyramidal_lk.cc)
# min_eigen.cc reproduces OpenCV's rounding: no multiply-add may be fused but the explicit ones.
# (-fno-math-errno lets its square roots vectorise: it reads no errno and takes no negative root.)
set_source_files_properties(min_eigen.cc TARGET_DIRECTORY foeground PROPERTIES
  COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU,Clang,AppleClang>:-ffp-contract=off;-fno-math-errno>")
# pyramidal_lk.cc reproduces OpenCV's float sums, built for baseline x86-64: nothing may be fused.
set_source_files_properties(pyramidal_lk.cc TARGET_DIRECTORY foeground PROPERTIES
  COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU,Clang,AppleClang>:-ffp-contract=off>")
foeground_test(flow_feature_tracker_test feature_tracker_test.cc)
foeground_test(flow_min_eigen_test min_eigen_test.cc)
foeground_test(flow_outline_tracks_test outline_tracks_test.cc)
foeground_test(flow_pyramidal_lk_test pyramidal_lk_test.cc)
