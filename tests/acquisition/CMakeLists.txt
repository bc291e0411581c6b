# Tests of pose acquisition: static detection, the pose set and the quality report.
add_executable(psocal-acquisition-tests
  static_detector_test.cpp
  pose_set_test.cpp
  quality_test.cpp
  fixture_alignment_test.cpp
)
target_link_libraries(psocal-acquisition-tests PRIVATE psocal::core psocal::sim psocal_test_support
                      GTest::gtest_main psocal_warnings)
gtest_discover_tests(psocal-acquisition-tests
  TEST_FILTER "-*Heavy*"
  PROPERTIES LABELS "unit")
gtest_discover_tests(psocal-acquisition-tests
  TEST_FILTER "*Heavy*"
  TEST_SUFFIX ".heavy"
  PROPERTIES LABELS "heavy")
