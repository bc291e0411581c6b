# cmake -DBENCH=<psocal-bench> -DRESULTS=<json> -DENFORCE_TARGETS=ON|OFF
#       -DMAX_CALIBRATION_US=<us> -DMIN_POSE_RESIDUALS_PER_S=<rate>
#       -DMIN_SPEEDUP_OVER_CERES=<integer> -P check_targets.cmake
#
# Smoke test of psocal-bench: every benchmark must run without error and, when
# ENFORCE_TARGETS is on, the double calibration and cost must meet their targets. The
# calibration is judged against its peer in the same run, Ceres's Levenberg-Marquardt on the
# same poses (a comparison a loaded machine slows on both sides alike); only a build without
# Ceres falls back to the absolute MAX_CALIBRATION_US.
#
# Machine load only ever makes a benchmark slower, so each one runs several short repetitions
# and the best (least CPU time, highest rate) is compared with the target: a target fails
# only when no repetition met it.
set(repetitions 5)
execute_process(
  COMMAND ${BENCH} --benchmark_min_time=0.01 --benchmark_repetitions=${repetitions}
          --benchmark_out=${RESULTS} --benchmark_out_format=json
  RESULT_VARIABLE bench_result)
if(NOT bench_result EQUAL 0)
  message(FATAL_ERROR "psocal-bench exited with ${bench_result}")
endif()
file(READ ${RESULTS} json)
string(JSON run_count LENGTH "${json}" benchmarks)
if(run_count EQUAL 0)
  message(FATAL_ERROR "psocal-bench ran no benchmarks")
endif()

set(best_calibration_us)
set(best_ceres_us)
set(best_cost_rate)
set(errors)
math(EXPR last "${run_count} - 1")
foreach(i RANGE ${last})
  string(JSON name GET "${json}" benchmarks ${i} run_name)
  string(JSON failed ERROR_VARIABLE no_error_field GET "${json}" benchmarks ${i} error_occurred)
  if(NOT no_error_field AND failed)
    string(JSON why GET "${json}" benchmarks ${i} error_message)
    list(APPEND errors "${name}: ${why}")
    continue()
  endif()
  string(JSON run_type GET "${json}" benchmarks ${i} run_type)
  if(NOT run_type STREQUAL "iteration")
    continue()  # mean, median, stddev, cv of the repetitions
  endif()
  if(name STREQUAL "calibrate/table2/double")
    string(JSON unit GET "${json}" benchmarks ${i} time_unit)
    if(NOT unit STREQUAL "us")
      message(FATAL_ERROR "${name} is reported in ${unit}, expected us")
    endif()
    string(JSON cpu_time GET "${json}" benchmarks ${i} cpu_time)
    if(NOT best_calibration_us OR cpu_time LESS best_calibration_us)
      set(best_calibration_us ${cpu_time})
    endif()
  elseif(name STREQUAL "ceres_lm/table2/double")
    string(JSON cpu_time GET "${json}" benchmarks ${i} cpu_time)
    if(NOT best_ceres_us OR cpu_time LESS best_ceres_us)
      set(best_ceres_us ${cpu_time})
    endif()
  elseif(name STREQUAL "cost/12_poses/double")
    string(JSON rate GET "${json}" benchmarks ${i} "pose_residuals/s")
    if(NOT best_cost_rate OR rate GREATER best_cost_rate)
      set(best_cost_rate ${rate})
    endif()
  endif()
endforeach()

if(errors)
  list(REMOVE_DUPLICATES errors)
  string(REPLACE ";" "\n  " errors "${errors}")
  message(FATAL_ERROR "benchmarks failed:\n  ${errors}")
endif()
if(NOT best_calibration_us OR NOT best_cost_rate)
  message(FATAL_ERROR "calibrate/table2/double or cost/12_poses/double is missing")
endif()

message(STATUS "best of ${repetitions}: calibrate/table2/double ${best_calibration_us} us "
               "(target <= ${MAX_CALIBRATION_US}), cost/12_poses/double "
               "${best_cost_rate} pose residuals/s (target >= ${MIN_POSE_RESIDUALS_PER_S})")
# Microseconds (JSON decimals) to integer nanoseconds, for math(EXPR).
function(to_ns value out)
  string(REGEX MATCH "^([0-9]+)(\\.([0-9]*))?" _ "${value}")
  set(whole ${CMAKE_MATCH_1})
  string(SUBSTRING "${CMAKE_MATCH_3}000" 0 3 fraction)
  math(EXPR ns "${whole} * 1000 + 1${fraction} - 1000")
  set(${out} ${ns} PARENT_SCOPE)
endfunction()
if(best_ceres_us)
  to_ns(${best_calibration_us} calibration_ns)
  to_ns(${best_ceres_us} ceres_ns)
  math(EXPR speedup_x100 "100 * ${ceres_ns} / ${calibration_ns}")
  message(STATUS "best of ${repetitions}: ceres_lm/table2/double ${best_ceres_us} us, "
                 "${speedup_x100}/100 times the calibration's (target >= ${MIN_SPEEDUP_OVER_CERES})")
endif()
if(ENFORCE_TARGETS)
  if(best_ceres_us)
    math(EXPR needed_x100 "100 * ${MIN_SPEEDUP_OVER_CERES}")
    if(speedup_x100 LESS needed_x100)
      message(FATAL_ERROR "calibrate/table2/double is only ${speedup_x100}/100 times faster than "
                          "ceres_lm/table2/double (target >= ${MIN_SPEEDUP_OVER_CERES})")
    endif()
  elseif(best_calibration_us GREATER MAX_CALIBRATION_US)
    message(FATAL_ERROR "calibrate/table2/double: ${best_calibration_us} us > ${MAX_CALIBRATION_US} us")
  endif()
  if(best_cost_rate LESS MIN_POSE_RESIDUALS_PER_S)
    message(FATAL_ERROR "cost/12_poses/double: ${best_cost_rate} < ${MIN_POSE_RESIDUALS_PER_S} pose residuals/s")
  endif()
else()
  message(STATUS "timing targets not enforced in this build")
endif()
