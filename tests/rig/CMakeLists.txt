# Real-kernel tests of the Linux board (label "rig"), run on the host's own binaries:
# - CAN (run.sh): natively when this kernel has vcan, otherwise inside User-Mode Linux;
# - GPIO (gpio-run.sh): natively when this kernel has gpio-sim and vcan, otherwise Debian's
#   kernel under qemu-system-x86_64 with gpio-sim built out of tree.
# Not under sanitizers: the rig tests the binaries as built for the board, and
# AddressSanitizer's shadow memory does not fit a small guest. So neither are its tools built.
if(PSOCAL_SANITIZE)
  return()
endif()

find_package(CLI11 CONFIG REQUIRED)
# A simulated front-end's pulse frames as a candump log, for canplayer.
add_executable(psocal-frontend-log frontend_log.cpp)
target_link_libraries(psocal-frontend-log PRIVATE psocal::core psocal::protocol CLI11::CLI11 psocal_warnings)
# The pulse counter psocald uses, run on its own so edge counts can be compared with the
# pulses injected.
add_executable(psocal-gpio-count gpio_count.cpp)
target_link_libraries(psocal-gpio-count PRIVATE psocal::hal_gpiod CLI11::CLI11 psocal_warnings)

foreach(scenario recalibration faults)
  add_test(NAME rig.can_${scenario}
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run.sh ${scenario}
                   ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_CURRENT_BINARY_DIR}/${scenario})
  set_tests_properties(rig.can_${scenario} PROPERTIES
    LABELS "rig" TIMEOUT 600 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
endforeach()

# gpio-sim.ko and the guest's initramfs are built once per build tree, into gpio-cache.
foreach(scenario lines strap pulses)
  add_test(NAME rig.gpio_${scenario}
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/gpio-run.sh ${scenario}
                   ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_CURRENT_BINARY_DIR}/gpio-${scenario}
                   ${CMAKE_CURRENT_BINARY_DIR}/gpio-cache)
  set_tests_properties(rig.gpio_${scenario} PROPERTIES
    LABELS "rig" TIMEOUT 600 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
endforeach()
