target_sources(foeground PRIVATE evaluate.cc metrics.cc sequences.cc)
foeground_test(eval_metrics_test metrics_test.cc)
foeground_test(eval_sequences_test sequences_test.cc)
foeground_test(eval_evaluate_test evaluate_test.cc)
