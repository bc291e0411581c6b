# The soak (docs/reliability.md): psocal-soak runs the firmware application through
# recalibrations, faults, power cycles and storage errors in simulated time, checked by the
# app fuzz target's harness. soak.short is the short run of `make test` (seconds); the long
# run is `psocal-soak --cycles 20000`.
add_executable(psocal-soak soak.cpp)
target_include_directories(psocal-soak PRIVATE ${PROJECT_SOURCE_DIR}/tests/fuzz)
target_link_libraries(psocal-soak PRIVATE psocal::firmware psocal::hal_doubles psocal::hal_mbedtls
  psocal::sim_backends psocal::host_sim psocal_test_support psocal_warnings)
# About 0.3 s in a release build; the sanitizer build is some fifty times slower, so fewer.
if(PSOCAL_SANITIZE)
  set(soak_cycles 200)
else()
  set(soak_cycles 1000)
endif()
add_test(NAME soak.short COMMAND psocal-soak --cycles ${soak_cycles})
set_tests_properties(soak.short PROPERTIES LABELS "soak")
