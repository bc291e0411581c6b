# Tests of the simulated HAL backends and of psocal-sim firmware. Included from
# host_sim/CMakeLists.txt (paths are relative to host_sim/); GTest is found again here because
# imported targets are directory-scoped.
find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(psocal_sim_backends_test tests/sim_backends_test.cpp)
target_link_libraries(psocal_sim_backends_test PRIVATE psocal_sim_backends GTest::gtest_main
                      psocal_warnings)
gtest_discover_tests(psocal_sim_backends_test PROPERTIES LABELS "host_sim")

add_executable(psocal_sim_firmware_test tests/firmware_command_test.cpp)
target_link_libraries(psocal_sim_firmware_test PRIVATE psocal_sim_backends
                      nlohmann_json::nlohmann_json GTest::gtest_main psocal_warnings)
target_compile_definitions(psocal_sim_firmware_test PRIVATE
                           PSOCAL_SIM_EXECUTABLE="$<TARGET_FILE:psocal-sim>")
add_dependencies(psocal_sim_firmware_test psocal-sim)
gtest_discover_tests(psocal_sim_firmware_test PROPERTIES LABELS "host_sim")

# The bus model and psocal-sim bus (sixteen units on one bus; about a second).
add_executable(psocal_sim_bus_test tests/bus_model_test.cpp)
target_link_libraries(psocal_sim_bus_test PRIVATE psocal_sim_backends psocal::protocol
                      nlohmann_json::nlohmann_json GTest::gtest_main psocal_warnings)
target_compile_definitions(psocal_sim_bus_test PRIVATE
                           PSOCAL_SIM_EXECUTABLE="$<TARGET_FILE:psocal-sim>")
add_dependencies(psocal_sim_bus_test psocal-sim)
gtest_discover_tests(psocal_sim_bus_test PROPERTIES LABELS "host_sim")
