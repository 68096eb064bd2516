# End-to-end tests of the command-line tool (shipped sample, tiny synthetic sequences).
foeground_test(cli_run_test cli_run_test.cc)
if(TARGET cli_run_test)
  target_compile_definitions(cli_run_test PRIVATE
    FOEGROUND_CLI="$<TARGET_FILE:foeground_cli>")
  add_dependencies(cli_run_test foeground_cli)
endif()
foeground_test(cli_compare_test cli_compare_test.cc)
if(TARGET cli_compare_test)
  target_compile_definitions(cli_compare_test PRIVATE
    FOEGROUND_CLI="$<TARGET_FILE:foeground_cli>")
  add_dependencies(cli_compare_test foeground_cli)
endif()
foeground_test(cli_bench_test cli_bench_test.cc)
if(TARGET cli_bench_test)
  target_compile_definitions(cli_bench_test PRIVATE
    FOEGROUND_CLI="$<TARGET_FILE:foeground_cli>")
  add_dependencies(cli_bench_test foeground_cli)
endif()
foeground_test(cli_classify_test cli_classify_test.cc)
if(TARGET cli_classify_test)
  target_compile_definitions(cli_classify_test PRIVATE
    FOEGROUND_CLI="$<TARGET_FILE:foeground_cli>")
  add_dependencies(cli_classify_test foeground_cli)
endif()
# `cmake --install` + a consumer project using find_package(foeground).
if(FOEGROUND_BUILD_TESTS)
  add_test(NAME install.ConsumerBuildsAgainstInstalledPackage
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(install.ConsumerBuildsAgainstInstalledPackage PROPERTIES TIMEOUT 300)
endif()
foeground_test(cli_failure_test cli_failure_test.cc)
if(TARGET cli_failure_test)
  target_compile_definitions(cli_failure_test PRIVATE
    FOEGROUND_CLI="$<TARGET_FILE:foeground_cli>")
  add_dependencies(cli_failure_test foeground_cli)
endif()
