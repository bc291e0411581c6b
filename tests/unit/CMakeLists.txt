# Unit tests of the core. Kept to two executables: Eigen compiles slowly.
# Every test here runs in milliseconds, so none carries the "heavy" label.

add_executable(psocal_unit_tests
  calibrator_test.cpp
  closed_form_test.cpp
  outlier_search_test.cpp
  fisher_test.cpp
  model_gauge_test.cpp
  problem_input_test.cpp
  residuals_test.cpp
  stepped_work_test.cpp
  swarm_optimizer_test.cpp
  thermal_model_test.cpp
)
target_include_directories(psocal_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(psocal_unit_tests PRIVATE psocal::core psocal::sim psocal_warnings
                      GTest::gtest_main)
gtest_discover_tests(psocal_unit_tests TEST_PREFIX "unit.")

# The allocation proof replaces malloc and operator new, which AddressSanitizer owns, so it is
# left out of sanitizer builds. It compiles the core sources itself (not psocal_core) so that
# they see EIGEN_RUNTIME_NO_MALLOC, and without NDEBUG so that Eigen's check can fire.
if(NOT PSOCAL_SANITIZE)
  get_target_property(psocal_core_sources psocal_core SOURCES)
  get_target_property(psocal_core_dir psocal_core SOURCE_DIR)
  list(TRANSFORM psocal_core_sources PREPEND ${psocal_core_dir}/)

  # The firmware application and its codec are compiled in the same way, so the proof covers
  # the poll loop too.
  set(psocal_firmware_sources)
  foreach(target psocal_protocol psocal_firmware)
    get_target_property(sources ${target} SOURCES)
    get_target_property(dir ${target} SOURCE_DIR)
    list(TRANSFORM sources PREPEND ${dir}/)
    list(APPEND psocal_firmware_sources ${sources})
  endforeach()

  add_executable(psocal_allocation_tests allocation_test.cpp allocation_firmware_test.cpp
    ${psocal_core_sources} ${psocal_firmware_sources})
  target_include_directories(psocal_allocation_tests PRIVATE
    ${CMAKE_CURRENT_SOURCE_DIR} ${psocal_core_dir}/include
    ${PROJECT_SOURCE_DIR}/firmware/protocol/include ${PROJECT_SOURCE_DIR}/firmware/app/include)
  target_compile_definitions(psocal_allocation_tests PRIVATE
    EIGEN_MPL2_ONLY EIGEN_NO_AUTOMATIC_RESIZING EIGEN_RUNTIME_NO_MALLOC)
  target_compile_options(psocal_allocation_tests PRIVATE -UNDEBUG)
  target_link_libraries(psocal_allocation_tests PRIVATE
    Eigen3::Eigen psocal::hal_doubles psocal::sim psocal_test_support psocal_warnings
    GTest::gtest_main)
  gtest_discover_tests(psocal_allocation_tests TEST_PREFIX "alloc.")
endif()
