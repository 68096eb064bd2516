# The Python module `foeground` (pybind11), written to <build>/python/ so that it imports from
# the build tree with
#   PYTHONPATH=build/python python3 -c "import foeground"
# NO_EXTRAS: no link-time optimisation; the work is in the (non-LTO) library, not here.
pybind11_add_module(foeground_python MODULE NO_EXTRAS module.cc options.cc result.cc)
# The target cannot be called `foeground` (that is the library); the module file is.
set_target_properties(foeground_python PROPERTIES OUTPUT_NAME foeground
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_include_directories(foeground_python PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(foeground_python PRIVATE foeground)
target_compile_options(foeground_python PRIVATE -Wall -Wextra)

if(FOEGROUND_BUILD_TESTS)
  # The module needs numpy at import time, the tests pytest: say so now, not as a failing test.
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import numpy, pytest"
    RESULT_VARIABLE missing OUTPUT_QUIET ERROR_QUIET)
  if(missing)
    message(FATAL_ERROR "${Python_EXECUTABLE} lacks numpy or pytest (Debian: python3-numpy "
                        "python3-pytest, see scripts/install-deps.sh), or configure with "
                        "-DFOEGROUND_BUILD_PYTHON=OFF")
  endif()
  # One ctest test per test file, so that ctest -j runs them side by side. No cache or
  # bytecode is written into the source tree.
  file(GLOB python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(test_file ${python_tests})
    get_filename_component(name ${test_file} NAME_WE)
    add_test(NAME python.${name}
      COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test_file}
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(python.${name} PROPERTIES TIMEOUT 600 ENVIRONMENT
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;FOEGROUND_CLI=$<TARGET_FILE:foeground_cli>;FOEGROUND_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endforeach()
endif()
