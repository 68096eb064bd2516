# End-to-end tests of the command-line tool (shipped sample, tiny synthetic sequences).

# foeground_cli_test(NAME): a GoogleTest executable NAME.cc that runs the built `foeground`
# binary, whose path it gets as FOEGROUND_CLI.
function(foeground_cli_test name)
  foeground_test(${name} ${name}.cc)
  if(TARGET ${name})
    target_compile_definitions(${name} PRIVATE FOEGROUND_CLI="$<TARGET_FILE:foeground_cli>")
    add_dependencies(${name} foeground_cli)
  endif()
endfunction()

foeground_cli_test(cli_run_test)
foeground_cli_test(cli_compare_test)
foeground_cli_test(cli_bench_test)
foeground_cli_test(cli_classify_test)
foeground_cli_test(cli_failure_test)
foeground_cli_test(cli_help_test)

# `cmake --install` + a consumer project using find_package(foeground).
if(FOEGROUND_BUILD_TESTS)
  add_test(NAME install.ConsumerBuildsAgainstInstalledPackage
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(install.ConsumerBuildsAgainstInstalledPackage PROPERTIES TIMEOUT 300)
endif()
