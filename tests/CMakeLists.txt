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
foeground_test(cli_failure_test cli_failure_test.cc)
if(TARGET cli_failure_test)
  target_compile_definitions(cli_failure_test PRIVATE
    FOEGROUND_CLI="$<TARGET_FILE:foeground_cli>")
  add_dependencies(cli_failure_test foeground_cli)
endif()
