target_sources(foeground PRIVATE paper_classifier.cc pipeline.cc track_evidence.cc
                                 geometric_classifier.cc track_classifier.cc
                                 background_subtractor.cc mask_ops.cc mask_refine.cc)
foeground_test(detect_paper_classifier_test paper_classifier_test.cc)
foeground_test(detect_geometric_classifier_test geometric_classifier_test.cc)
foeground_test(detect_track_classifier_test track_classifier_test.cc)
foeground_test(detect_track_evidence_test track_evidence_test.cc)
foeground_test(detect_background_subtractor_test background_subtractor_test.cc)
foeground_test(detect_pipeline_test pipeline_test.cc)
foeground_test(detect_mask_ops_test mask_ops_test.cc)
foeground_test(detect_mask_refine_test mask_refine_test.cc)
