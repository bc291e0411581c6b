# Host unit tests of the Linux board's own code: FileStorage against a real temporary
# directory, psocald's configuration parser and psocalctl's output. No kernel device needed,
# so the cross builds can run them under qemu-user too.
find_package(nlohmann_json 3 REQUIRED)

add_executable(psocal-linux-tests file_storage_test.cpp daemon_config_test.cpp
  sysfs_temperature_test.cpp psocalctl_output_test.cpp
  daemon_security_test.cpp)
# The shipped example configuration is read from the source tree, where the test finds it.
target_compile_definitions(psocal-linux-tests PRIVATE
  PSOCAL_EXAMPLE_CONFIG="${PROJECT_SOURCE_DIR}/firmware/linux/dist/psocald.json")
target_link_libraries(psocal-linux-tests PRIVATE
  psocal::hal_linux psocal::hal_doubles psocal_psocald_config psocal_psocalctl_output
  psocal_linux_common
  nlohmann_json::nlohmann_json
  GTest::gtest_main psocal_warnings)
gtest_discover_tests(psocal-linux-tests TEST_PREFIX "linux." PROPERTIES LABELS "unit")

# The command lines as a technician or a script meets them: --help, and the documented exit
# codes for a configuration that cannot be read (2), an unusable CAN interface (2) and a
# missing subcommand (1). Run directly, so host builds only.
if(NOT CMAKE_CROSSCOMPILING)
  add_test(NAME linux.psocald_help COMMAND psocald --help)
  set_tests_properties(linux.psocald_help PROPERTIES LABELS "unit"
    PASS_REGULAR_EXPRESSION "--config.*configuration file")
  add_test(NAME linux.psocalctl_help COMMAND psocalctl --help)
  set_tests_properties(linux.psocalctl_help PROPERTIES LABELS "unit"
    PASS_REGULAR_EXPRESSION "calibrate.*commit.*revert.*abort.*monitor")
  foreach(check
      "psocald_unreadable_config_exits_2|2|<3>psocald: cannot read|$<TARGET_FILE:psocald> -c ${CMAKE_CURRENT_BINARY_DIR}/no-such.json"
      "psocalctl_unusable_interface_exits_2|2|psocalctl: CAN: |$<TARGET_FILE:psocalctl> -i psocal-none0 status"
      "psocalctl_without_subcommand_exits_1|1|subcommand is required|$<TARGET_FILE:psocalctl>"
      "psocalctl_negative_timeout_exits_1|1|not in range|$<TARGET_FILE:psocalctl> --timeout -1 -i psocal-none0 status"
      "psocalctl_huge_timeout_exits_1|1|not in range|$<TARGET_FILE:psocalctl> --timeout 1e300 -i psocal-none0 status"
      "psocalctl_negative_stall_exits_1|1|not in range|$<TARGET_FILE:psocalctl> -i psocal-none0 calibrate --stall -5")
    string(REPLACE "|" ";" parts "${check}")
    list(GET parts 0 name)
    list(GET parts 1 code)
    list(GET parts 2 message)
    list(GET parts 3 command)
    add_test(NAME linux.${name}
             COMMAND sh -c "${command} 2>&1; rc=$?; echo \"exit $rc\"; [ $rc -eq ${code} ]")
    set_tests_properties(linux.${name} PROPERTIES LABELS "unit"
      PASS_REGULAR_EXPRESSION "${message}.*exit ${code}")
  endforeach()

  # The shipped unit file's exposure as systemd-analyze scores it (offline: the file alone),
  # 2.0 at most; skipped where systemd-analyze is not installed.
  add_test(NAME linux.psocald_service_security
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/service_security.sh
                   ${PROJECT_SOURCE_DIR}/firmware/linux/dist/psocald.service 2.0)
  set_tests_properties(linux.psocald_service_security PROPERTIES LABELS "unit"
    SKIP_RETURN_CODE 77)
endif()
