# Tests of the firmware application against the HAL test doubles.
add_executable(psocal-firmware-tests
  record_store_test.cpp
  authoriser_test.cpp
  application_test.cpp
  thermal_store_test.cpp
  record_model_test.cpp
  in_use_learner_test.cpp
)
# mbedTLS only for the authoriser's tests of the MAC itself; the rest use hal::MacStub.
target_link_libraries(psocal-firmware-tests PRIVATE
  psocal::firmware psocal::hal_doubles psocal::hal_mbedtls psocal::sim psocal_test_support
  GTest::gtest_main psocal_warnings)
gtest_discover_tests(psocal-firmware-tests PROPERTIES LABELS "firmware")
