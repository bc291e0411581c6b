# Fuzz targets (docs/reliability.md). Each *_fuzz.cpp defines LLVMFuzzerTestOneInput and
# checks invariants with PSOCAL_FUZZ_CHECK. Built two ways from the same source:
# - every build: psocal-fuzz-replay-<name>, the ordinary compiler with replay_main.cpp, and
#   the test fuzz.<name> that feeds it corpus/<name> and regressions/<name> (`make test`);
# - the fuzz preset (clang, -fsanitize=fuzzer): psocal-fuzz-<name>, a libFuzzer binary
#   (`make fuzz` runs each for a bounded time).
find_package(nlohmann_json 3 REQUIRED)

add_custom_target(psocal-fuzzers)

function(psocal_fuzz_target name)
  set(source ${CMAKE_CURRENT_SOURCE_DIR}/${name}_fuzz.cpp)
  set(replay psocal-fuzz-replay-${name})
  add_executable(${replay} ${source} replay_main.cpp)
  target_include_directories(${replay} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${replay} PRIVATE ${ARGN} psocal_warnings)
  set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  endif()
  add_test(NAME fuzz.${name} COMMAND ${replay} ${inputs})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS "fuzz")
  # A short fuzzing session: mutants of those inputs, the same ones every run (seed 1). Not in
  # the cross builds, where the emulator makes it slow; they replay the inputs.
  if(NOT CMAKE_CROSSCOMPILING)
    add_test(NAME fuzz.mutate.${name}
      COMMAND ${replay} --mutate ${PSOCAL_FUZZ_MUTANTS_${name}} --seed 1 ${inputs})
    set_tests_properties(fuzz.mutate.${name} PROPERTIES LABELS "fuzz")
  endif()
  # Open findings: inputs of known bugs being fixed elsewhere. Each must still fail its
  # invariant; once one passes, its fix has landed: move it to regressions/<name>.
  file(GLOB open_inputs ${CMAKE_CURRENT_SOURCE_DIR}/open/${name}/*)
  foreach(input ${open_inputs})
    get_filename_component(finding ${input} NAME)
    # The target's name as the command, so cross builds run it under their emulator; the
    # expression alone decides (ctest reads stdout and stderr), whatever the exit status.
    add_test(NAME fuzz.open.${name}.${finding} COMMAND ${replay} --expect-violation ${input})
    set_tests_properties(fuzz.open.${name}.${finding} PROPERTIES LABELS "fuzz"
      PASS_REGULAR_EXPRESSION "invariant violated")
  endforeach()
  if(PSOCAL_FUZZ)
    add_executable(psocal-fuzz-${name} ${source})
    target_include_directories(psocal-fuzz-${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(psocal-fuzz-${name} PRIVATE ${ARGN} psocal_warnings)
    target_link_options(psocal-fuzz-${name} PRIVATE -fsanitize=fuzzer)
    add_dependencies(psocal-fuzzers psocal-fuzz-${name})
  endif()
endfunction()

# Mutants per target in `make test`'s short session: at most a few seconds each in the host
# build (candump's seeds are whole logs; an app input runs many polls).
foreach(target codec storage recording daemon_config calibrator slcan)
  set(PSOCAL_FUZZ_MUTANTS_${target} 20000)
endforeach()
set(PSOCAL_FUZZ_MUTANTS_candump 5000)
set(PSOCAL_FUZZ_MUTANTS_app 10000)

psocal_fuzz_target(codec psocal::protocol)
psocal_fuzz_target(storage psocal::firmware psocal::hal_doubles)
psocal_fuzz_target(app psocal::firmware psocal::hal_doubles psocal::hal_mbedtls
  psocal::sim_backends psocal::host_sim psocal_test_support)
psocal_fuzz_target(candump psocal::sim_backends psocal::host_sim)
psocal_fuzz_target(recording psocal::host_sim)
psocal_fuzz_target(daemon_config psocal_psocald_config psocal::hal_doubles)
psocal_fuzz_target(calibrator psocal::core)
psocal_fuzz_target(slcan psocal::hal_slcan psocal::hal_doubles)
# SlcanLink is built without RTTI (the embedded rules); UBSan's vptr check needs typeinfo.
foreach(t psocal-fuzz-replay-slcan psocal-fuzz-slcan)
  if(TARGET ${t})
    target_compile_options(${t} PRIVATE -fno-sanitize=vptr)
    target_link_options(${t} PRIVATE -fno-sanitize=vptr)
  endif()
endforeach()
