# Tests of the firmware application against the HAL test doubles.
add_executable(psocal-firmware-tests
  record_store_test.cpp
  authoriser_test.cpp
  application_test.cpp
)
target_include_directories(psocal-firmware-tests PRIVATE ${PROJECT_SOURCE_DIR}/host_sim/include)
target_link_libraries(psocal-firmware-tests PRIVATE
  psocal::firmware psocal::hal_doubles psocal::hal_mbedtls GTest::gtest_main psocal_warnings)
gtest_discover_tests(psocal-firmware-tests PROPERTIES LABELS "firmware")
