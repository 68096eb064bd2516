target_sources(foeground PRIVATE mask_method.cc mog2_method.cc)
foeground_test(baselines_mog2_method_test mog2_method_test.cc)
