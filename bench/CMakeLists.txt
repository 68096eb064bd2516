# One benchmark executable; every area adds its own *_bench.cc here.
find_package(benchmark REQUIRED)
file(GLOB FOEGROUND_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
add_executable(foeground_bench ${FOEGROUND_BENCH_SOURCES})
target_link_libraries(foeground_bench PRIVATE foeground benchmark::benchmark_main)
target_compile_options(foeground_bench PRIVATE -Wall -Wextra)
