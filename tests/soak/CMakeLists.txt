# The soak (docs/reliability.md): psocal-soak runs the firmware application through
# recalibrations, faults, power cycles and storage errors in simulated time, checked by the
# app fuzz target's harness. soak.short is the short run of `make test` (seconds); the long
# run is `psocal-soak --cycles 20000`.
add_executable(psocal-soak soak.cpp)
target_include_directories(psocal-soak PRIVATE ${PROJECT_SOURCE_DIR}/tests/fuzz)
target_link_libraries(psocal-soak PRIVATE psocal::firmware psocal::hal_doubles psocal::hal_mbedtls
  psocal::sim_backends psocal::host_sim psocal_warnings)
add_test(NAME soak.short COMMAND psocal-soak --cycles 1000 --no-read-glitches)
set_tests_properties(soak.short PROPERTIES LABELS "soak")
# With read glitches at boot the soak still meets the store's known rollback (a read failure
# at boot, then a commit, and the older record wins the next boot): an open finding, kept as a
# test that must see the invariant fail. Once it passes, make read glitches part of soak.short.
add_test(NAME soak.open.read_glitches
         COMMAND sh -c "\"$0\" --cycles 2000 2>&1; [ $? -ne 0 ]" $<TARGET_FILE:psocal-soak>)
set_tests_properties(soak.open.read_glitches PROPERTIES LABELS "soak"
  PASS_REGULAR_EXPRESSION "invariant violated")
