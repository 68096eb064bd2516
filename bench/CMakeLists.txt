# One benchmark executable; every area adds its own *_bench.cc here:
#   baselines_bench.cc      every MaskMethod per frame
#   foe_estimator_bench.cc  leave-one-out FOE vs n (complexity fit)
#   ego_motion_bench.cc     essential matrix + refinement vs n
#   classifier_bench.cc     one frame of geometric / paper classification on synthetic vectors
#   dense_masks_bench.cc    the geometric mode's dense masks (DIS) at three resolutions
#   rotation_estimator_bench.cc  pure-rotation RANSAC (stationary test) vs n
#   feature_tracker_bench.cc     one Track() call (pyramid, LK, detection) on the shipped clip
#   min_eigen_bench.cc           the corner response per detection cell, ours vs OpenCV
#   area_resize_bench.cc         area reduction of a frame to a quarter, ours vs OpenCV
#   pyramidal_lk_bench.cc        pyramidal LK on a frame pair of the shipped clip, ours vs OpenCV
#   mask_ops_bench.cc            connected components of sparse masks, ours (runs) vs OpenCV
#   mask_refine_bench.cc         the dense masks' colour cut on one frame, and its minimum cut alone
#   allocator_policy_bench.cc    no benchmark: the tool's allocator policy for all of them
find_package(benchmark REQUIRED)
file(GLOB FOEGROUND_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
add_executable(foeground_bench ${FOEGROUND_BENCH_SOURCES})
target_include_directories(foeground_bench PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(foeground_bench PRIVATE FOEGROUND_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(foeground_bench PRIVATE foeground benchmark::benchmark_main)
target_compile_options(foeground_bench PRIVATE -Wall -Wextra)
