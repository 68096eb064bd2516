target_sources(foeground PRIVATE statistics.cc linear_regression.cc foe_estimator.cc
                                 rotation_estimator.cc ego_motion.cc homography_estimator.cc
                                 scale_translation.cc)
# rotation_estimator.cc's inlier count and ego_motion.cc's DerotateMany reproduce Eigen's
# rounding: nothing may be fused.
set_source_files_properties(rotation_estimator.cc ego_motion.cc TARGET_DIRECTORY foeground PROPERTIES
  COMPILE_OPTIONS "$<$<CXX_COMPILER_ID:GNU,Clang,AppleClang>:-ffp-contract=off>")
foeground_test(estimators_statistics_test statistics_test.cc)
foeground_test(estimators_linear_regression_test linear_regression_test.cc)
foeground_test(estimators_foe_estimator_test foe_estimator_test.cc)
foeground_test(estimators_rotation_estimator_test rotation_estimator_test.cc)
foeground_test(estimators_ego_motion_test ego_motion_test.cc)
foeground_test(estimators_homography_estimator_test homography_estimator_test.cc)
foeground_test(estimators_scale_translation_test scale_translation_test.cc)
