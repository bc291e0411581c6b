# Host unit tests of the Linux board's own code: FileStorage against a real temporary
# directory, and psocald's configuration parser. No kernel device needed, so the cross builds
# can run them under qemu-user too.
find_package(nlohmann_json 3 REQUIRED)

add_executable(psocal-linux-tests file_storage_test.cpp daemon_config_test.cpp)
# The shipped example configuration is read from the source tree, where the test finds it.
target_compile_definitions(psocal-linux-tests PRIVATE
  PSOCAL_EXAMPLE_CONFIG="${PROJECT_SOURCE_DIR}/firmware/linux/dist/psocald.json")
target_link_libraries(psocal-linux-tests PRIVATE
  psocal::hal_linux psocal_psocald_config nlohmann_json::nlohmann_json
  GTest::gtest_main psocal_warnings)
gtest_discover_tests(psocal-linux-tests TEST_PREFIX "linux." PROPERTIES LABELS "unit")
