target_sources(foeground PRIVATE bench.cc)
foeground_test(bench_bench_test bench_test.cc)
