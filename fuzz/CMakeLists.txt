# libFuzzer targets for the parsers (scripts/fuzz.sh builds and runs them). Each links only what
# its parser needs, compiled here with the fuzzer and sanitizer instrumentation, so a fuzz build
# costs a few source files, not the whole library.
set(FOEGROUND_FUZZ_FLAGS -g -O1 -fno-omit-frame-pointer -fsanitize=address,undefined
                         -fno-sanitize-recover=all)
set(FOEGROUND_SRC ${PROJECT_SOURCE_DIR}/src/foeground)

function(foeground_fuzz_library name)
  add_library(${name} STATIC ${ARGN})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}
                                            ${OpenCV_INCLUDE_DIRS})
  target_compile_options(${name} PUBLIC ${FOEGROUND_FUZZ_FLAGS} -fsanitize=fuzzer-no-link)
  target_link_options(${name} PUBLIC -fsanitize=address,undefined)
endfunction()

foeground_fuzz_library(foeground_fuzz_calibration ${FOEGROUND_SRC}/io/calibration.cc
                       ${FOEGROUND_SRC}/io/yaml_reader.cc ${FOEGROUND_SRC}/io/atomic_file.cc
                       ${FOEGROUND_SRC}/core/camera.cc ${FOEGROUND_SRC}/core/one_line.cc)
target_link_libraries(foeground_fuzz_calibration PUBLIC opencv_core opencv_calib3d Eigen3::Eigen)
foeground_fuzz_library(foeground_fuzz_tracks ${FOEGROUND_SRC}/io/tracks_csv.cc
                       ${FOEGROUND_SRC}/io/atomic_file.cc)
target_link_libraries(foeground_fuzz_tracks PUBLIC opencv_core Eigen3::Eigen)

add_custom_target(fuzzers)
# foeground_fuzzer(NAME LIBRARY): the executable fuzz_NAME from NAME_fuzzer.cc; its seeds are in
# corpus/NAME/.
function(foeground_fuzzer name library)
  add_executable(fuzz_${name} ${name}_fuzzer.cc)
  target_link_libraries(fuzz_${name} PRIVATE ${library})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers fuzz_${name})
endfunction()
foreach(parser opencv_yaml opencv_xml kitti ros)
  foeground_fuzzer(calibration_${parser} foeground_fuzz_calibration)
endforeach()
foeground_fuzzer(tracks_csv foeground_fuzz_tracks)
