# The host-side client (firmware/host_client) against a scripted unit on a CanLinkSpy.
add_executable(psocal-host-client-tests host_client_test.cpp)
target_link_libraries(psocal-host-client-tests PRIVATE
  psocal::host_client psocal::hal_doubles GTest::gtest_main psocal_warnings)
gtest_discover_tests(psocal-host-client-tests PROPERTIES LABELS "unit")
