cmake_minimum_required(VERSION 3.22)
project(foeground VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FOEGROUND_BUILD_TESTS "Build the GoogleTest unit tests" ON)
option(FOEGROUND_BUILD_BENCH "Build the Google Benchmark microbenchmarks" ON)
option(FOEGROUND_BUILD_FUZZERS "Build the libFuzzer targets under fuzz/ (clang only)" OFF)

# Python bindings (python/). pybind11-dev is built for Debian's own interpreter, and the tests'
# numpy and pytest come from Debian packages too, so the interpreter is /usr/bin/python3 even
# when another python3 (pyenv, a venv) comes first on PATH. Override with -DPython_EXECUTABLE.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter for the bindings")
endif()
find_package(Python 3 QUIET COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)  # pybind11 uses the Python found above, not its own older search
if(Python_FOUND)
  find_package(pybind11 CONFIG QUIET)
endif()
option(FOEGROUND_BUILD_PYTHON "Build the Python module (pybind11) and its pytest tests"
       ${pybind11_FOUND})
if(FOEGROUND_BUILD_PYTHON AND NOT pybind11_FOUND)
  message(FATAL_ERROR "FOEGROUND_BUILD_PYTHON needs pybind11 and Python 3 development files "
                      "(scripts/install-deps.sh installs pybind11-dev and python3-dev)")
endif()

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs video videoio calib3d features2d
             bgsegm)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_library(foeground)
add_library(foeground::foeground ALIAS foeground)
include(GNUInstallDirs)
target_include_directories(foeground PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>
  $<BUILD_INTERFACE:${OpenCV_INCLUDE_DIRS}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(foeground PUBLIC ${OpenCV_LIBS} Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_options(foeground PRIVATE -Wall -Wextra -Wpedantic)
target_compile_definitions(foeground PUBLIC FOEGROUND_VERSION="${PROJECT_VERSION}")
if(FOEGROUND_BUILD_PYTHON)
  # The static library is linked into the Python extension, a shared object.
  set_target_properties(foeground PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()

if(FOEGROUND_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# foeground_test(NAME SOURCES...): one GoogleTest executable per *_test.cc, registered with ctest.
function(foeground_test name)
  if(FOEGROUND_BUILD_TESTS)
    add_executable(${name} ${ARGN})
    target_link_libraries(${name} PRIVATE foeground GTest::gtest GTest::gtest_main)
    target_compile_definitions(${name} PRIVATE
      FOEGROUND_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      FOEGROUND_BINARY_DIR="${PROJECT_BINARY_DIR}")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

# Modules in dependency order (docs/architecture.md).
foreach(module core estimators flow geometry detect baselines io synth eval bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/foeground/${module}/CMakeLists.txt)
    add_subdirectory(src/foeground/${module})
  endif()
endforeach()

add_subdirectory(tools)
if(FOEGROUND_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(FOEGROUND_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
# Installation: library, headers, CLI and an exported package, so that another project does
#   find_package(foeground REQUIRED)  target_link_libraries(app PRIVATE foeground::foeground)
include(CMakePackageConfigHelpers)
set_target_properties(foeground PROPERTIES EXPORT_NAME foeground)
install(TARGETS foeground EXPORT foegroundTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS foeground_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY src/foeground DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.h" PATTERN "test_scene.h" EXCLUDE PATTERN "file_size_limit.h" EXCLUDE)
install(EXPORT foegroundTargets NAMESPACE foeground::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/foeground)
configure_package_config_file(cmake/foegroundConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/foegroundConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/foeground)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/foegroundConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/foegroundConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/foegroundConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/foeground)

if(FOEGROUND_BUILD_TESTS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/CMakeLists.txt)
  add_subdirectory(tests)
endif()
if(FOEGROUND_BUILD_FUZZERS)
  # libFuzzer ships with clang only; gcc has no -fsanitize=fuzzer.
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "FOEGROUND_BUILD_FUZZERS needs clang (e.g. CXX=clang++-14), got "
                        "${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_subdirectory(fuzz)
endif()
