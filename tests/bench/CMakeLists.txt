# Host benchmarks (`make bench`) and their smoke test, and the bare-metal size probe's sources
# (built by cmake/size.cmake in the cortex-m4f configuration, not here).
find_package(benchmark REQUIRED)

add_executable(psocal-bench psocal_bench.cpp)
# The Table 2 scenario is header-only.
target_link_libraries(psocal-bench PRIVATE psocal::core psocal::sim benchmark::benchmark
                      psocal_warnings)
# Ceres is the benchmark's peer only (Debian libceres-dev, in the Makefile's PACKAGES); a
# build without it (a cross build without the target's Ceres) benchmarks psocal alone.
find_package(Ceres QUIET)
if(Ceres_FOUND)
  target_compile_definitions(psocal-bench PRIVATE PSOCAL_BENCH_CERES)
  target_link_libraries(psocal-bench PRIVATE Ceres::ceres)
else()
  message(STATUS "psocal-bench: Ceres not found, ceres_lm/table2 left out")
endif()

# Targets on the reference machine (see docs/benchmarks.md), checked by the smoke test in
# optimised builds only: instrumented builds run the benchmarks but cannot be held to times.
set(PSOCAL_BENCH_MAX_CALIBRATION_US 30 CACHE STRING
    "Most CPU microseconds a double calibration of the Table 2 scenario may take")
set(PSOCAL_BENCH_MIN_SPEEDUP_OVER_CERES 3 CACHE STRING
    "Fewest times (integer) the double calibration must beat Ceres's LM in the same run")
set(PSOCAL_BENCH_MIN_POSE_RESIDUALS_PER_S 20e6 CACHE STRING
    "Fewest pose residuals per CPU second the double cost over 12 poses must evaluate")
if(CMAKE_BUILD_TYPE STREQUAL "Release" AND NOT PSOCAL_SANITIZE)
  set(_enforce_targets ON)
else()
  set(_enforce_targets OFF)
endif()
option(PSOCAL_BENCH_ENFORCE_TARGETS
       "Fail the bench smoke test when the timing targets are missed" ${_enforce_targets})

add_test(NAME bench.smoke
  COMMAND ${CMAKE_COMMAND}
          -DBENCH=$<TARGET_FILE:psocal-bench>
          -DRESULTS=${CMAKE_CURRENT_BINARY_DIR}/bench_smoke.json
          -DENFORCE_TARGETS=${PSOCAL_BENCH_ENFORCE_TARGETS}
          -DMAX_CALIBRATION_US=${PSOCAL_BENCH_MAX_CALIBRATION_US}
          -DMIN_POSE_RESIDUALS_PER_S=${PSOCAL_BENCH_MIN_POSE_RESIDUALS_PER_S}
          -DMIN_SPEEDUP_OVER_CERES=${PSOCAL_BENCH_MIN_SPEEDUP_OVER_CERES}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_targets.cmake)
set_tests_properties(bench.smoke PROPERTIES LABELS bench TIMEOUT 300)
