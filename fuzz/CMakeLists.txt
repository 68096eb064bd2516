# libFuzzer targets for the calibration parsers (scripts/fuzz.sh builds and runs them). They link
# only what the parsers need (io/calibration + core/camera), compiled here with the fuzzer and
# sanitizer instrumentation, so a fuzz build costs two source files, not the whole library.
set(FOEGROUND_FUZZ_FLAGS -g -O1 -fno-omit-frame-pointer -fsanitize=address,undefined
                         -fno-sanitize-recover=all)
add_library(foeground_fuzz_calibration STATIC
  ${PROJECT_SOURCE_DIR}/src/foeground/io/calibration.cc
  ${PROJECT_SOURCE_DIR}/src/foeground/core/camera.cc)
target_include_directories(foeground_fuzz_calibration PUBLIC ${PROJECT_SOURCE_DIR}/src
                                                             ${PROJECT_SOURCE_DIR}
                                                             ${OpenCV_INCLUDE_DIRS})
target_link_libraries(foeground_fuzz_calibration PUBLIC opencv_core opencv_calib3d Eigen3::Eigen)
target_compile_options(foeground_fuzz_calibration PUBLIC ${FOEGROUND_FUZZ_FLAGS}
                                                         -fsanitize=fuzzer-no-link)
target_link_options(foeground_fuzz_calibration PUBLIC -fsanitize=address,undefined)

add_custom_target(fuzzers)
foreach(parser opencv kitti ros)
  add_executable(fuzz_calibration_${parser} calibration_${parser}_fuzzer.cc)
  target_link_libraries(fuzz_calibration_${parser} PRIVATE foeground_fuzz_calibration)
  target_link_options(fuzz_calibration_${parser} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers fuzz_calibration_${parser})
endforeach()
