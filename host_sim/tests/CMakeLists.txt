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
