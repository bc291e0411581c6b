# Host tests of the board-independent backends (the SLCAN link on a serial port double).
add_executable(psocal_hal_tests slcan_link_test.cpp)
target_link_libraries(psocal_hal_tests PRIVATE psocal::hal_slcan psocal::hal_doubles
  psocal_warnings GTest::gtest_main)
gtest_discover_tests(psocal_hal_tests TEST_PREFIX "hal.")
# SlcanLink is built by the embedded rules, without RTTI; UBSan's vptr check needs the
# typeinfo of every polymorphic class it sees, so it is off here (the other checks stay on).
target_compile_options(psocal_hal_tests PRIVATE -fno-sanitize=vptr)
target_link_options(psocal_hal_tests PRIVATE -fno-sanitize=vptr)
