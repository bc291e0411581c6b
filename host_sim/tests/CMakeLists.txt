# Tests of the simulator library and of the psocal-sim tool. tests/ at the top level finds
# GTest after this directory is processed, so find it here too (imported targets are
# directory-scoped, so the two finds do not collide).
find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(psocal_host_sim_test sim_library_test.cpp)
target_link_libraries(psocal_host_sim_test PRIVATE psocal_host_sim GTest::gtest_main
                      psocal_warnings)
gtest_discover_tests(psocal_host_sim_test PROPERTIES LABELS "host_sim")

add_executable(psocal_sim_tool_test psocal_sim_tool_test.cpp)
target_link_libraries(psocal_sim_tool_test PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main
                      psocal_warnings)
target_compile_definitions(psocal_sim_tool_test PRIVATE
                           PSOCAL_SIM_EXECUTABLE="$<TARGET_FILE:psocal-sim>")
add_dependencies(psocal_sim_tool_test psocal-sim)
gtest_discover_tests(psocal_sim_tool_test PROPERTIES LABELS "host_sim")

# Acquisition from count streams: the library chain (stream, recording, detector to verdict).
add_executable(psocal_acquisition_test acquisition_test.cpp)
target_link_libraries(psocal_acquisition_test PRIVATE psocal_host_sim psocal::protocol
                      GTest::gtest_main psocal_warnings)
gtest_discover_tests(psocal_acquisition_test PROPERTIES LABELS "host_sim")

# psocal-sim stream and calibrate as a user runs them; the real recording (skipped, saying so,
# when ../shared/data is absent) and the gnuplot figures (label "plot") are separate.
add_executable(psocal_calibrate_tool_test calibrate_tool_test.cpp)
target_link_libraries(psocal_calibrate_tool_test PRIVATE nlohmann_json::nlohmann_json
                      GTest::gtest_main psocal_warnings)
target_compile_definitions(psocal_calibrate_tool_test PRIVATE
  PSOCAL_SIM_EXECUTABLE="$<TARGET_FILE:psocal-sim>"
  PSOCAL_XSENS_RECORDING="${PROJECT_SOURCE_DIR}/../shared/data/xsens_acc.mat"
  PSOCAL_TEST_OUTPUT="${CMAKE_CURRENT_BINARY_DIR}/calibrate_tool_test")
add_dependencies(psocal_calibrate_tool_test psocal-sim)
gtest_discover_tests(psocal_calibrate_tool_test TEST_FILTER "CalibrateTool.*"
                     PROPERTIES LABELS "host_sim")
gtest_discover_tests(psocal_calibrate_tool_test TEST_FILTER "RealRecording.*"
                     PROPERTIES LABELS "real_data")
gtest_discover_tests(psocal_calibrate_tool_test TEST_FILTER "Plot.*" PROPERTIES LABELS "plot")
