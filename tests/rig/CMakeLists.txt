# Rig tests against a real kernel's CAN stack (vcan): natively when the kernel has vcan,
# otherwise inside User-Mode Linux. Not under sanitizers: the rig tests the binaries as built
# for the board, and AddressSanitizer's shadow memory does not fit a small UML guest.
find_package(CLI11 CONFIG REQUIRED)
add_executable(psocal-frontend-log frontend_log.cpp)
target_link_libraries(psocal-frontend-log PRIVATE psocal::core psocal::protocol CLI11::CLI11 psocal_warnings)

if(NOT PSOCAL_SANITIZE)
  foreach(scenario recalibration faults)
    add_test(NAME rig.can_${scenario}
             COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run.sh ${scenario}
                     ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_CURRENT_BINARY_DIR}/${scenario})
    set_tests_properties(rig.can_${scenario} PROPERTIES
      LABELS "rig" TIMEOUT 600 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
  endforeach()
endif()

# GPIO half of the rig: Debian's kernel under qemu with gpio-sim (gpio-run.sh); the pulse
# counter psocald uses, run on its own so edge counts can be compared with the pulses injected.
add_executable(psocal-gpio-count gpio_count.cpp)
target_link_libraries(psocal-gpio-count PRIVATE psocal::hal_gpiod CLI11::CLI11 psocal_warnings)
