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
target_link_libraries(psocal-frontend-log PRIVATE psocal::core psocal::protocol psocal_test_support
                      CLI11::CLI11 psocal_warnings)
# The pulse counter psocald uses, run on its own so edge counts can be compared with the
# pulses injected.
add_executable(psocal-gpio-count gpio_count.cpp)
target_link_libraries(psocal-gpio-count PRIVATE psocal::hal_gpiod CLI11::CLI11 psocal_warnings)

# The CAN rigs (User-Mode Linux: the CAN scenarios and the MCU unit) run beside the other
# tests: each guest has its own /run, /dev and work folder, and a native run its own interface
# (psocal<pid>). The GPIO rigs run alone (RUN_SERIAL): their guest counts edges in real time
# and misses gates (pulse overruns) when it shares the machine with another emulator. COST
# starts the longest first.
#
# soak: one psocald in real time for about a minute (restarts, storage errors, refused and
# authorised commits; open files and memory flat).
foreach(scenario recalibration faults soak)
  add_test(NAME rig.can_${scenario}
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run.sh ${scenario}
                   ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_CURRENT_BINARY_DIR}/${scenario})
  set_tests_properties(rig.can_${scenario} PROPERTIES
    LABELS "rig" TIMEOUT 600 SKIP_RETURN_CODE 77 COST 60)
endforeach()

# fleet: sixteen psocald on one vcan, calibrated at once by psocalctl fleet. About 2 min of
# UML's one CPU (133 s boot to result on the loaded 2-core machine): label "long", left out of
# `make test` (the host test preset excludes it), run by `make rig-long`.
add_test(NAME rig.can_fleet
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/run.sh fleet
                 ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_CURRENT_BINARY_DIR}/fleet)
set_tests_properties(rig.can_fleet PROPERTIES
  LABELS "rig;long" TIMEOUT 900 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)

# gpio-sim.ko and the guest's initramfs are built once per build tree, into gpio-cache.
foreach(scenario lines strap pulses)
  add_test(NAME rig.gpio_${scenario}
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/gpio-run.sh ${scenario}
                   ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_CURRENT_BINARY_DIR}/gpio-${scenario}
                   ${CMAKE_CURRENT_BINARY_DIR}/gpio-cache)
  set_tests_properties(rig.gpio_${scenario} PROPERTIES
    LABELS "rig" TIMEOUT 600 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE COST 50)
endforeach()

# The MCU unit image end to end (mcu-run.sh, mcu-scenarios.sh): qemu-system-arm runs
# psocal-mcu-app in the UML guest with its UART on a pty, slcand makes it slcan0, psocalctl
# drives it. The image is built by mcu.app.build (firmware/mcu/host_test.cmake) into the
# cortex-m4f preset's tree (PSOCAL_MCU_IMAGE_DIR), the flash with records 1 and 2 it starts
# from by mcu.app_seed into mcu-seed/.
find_program(PSOCAL_RIG_QEMU_SYSTEM_ARM qemu-system-arm)
if(PSOCAL_RIG_QEMU_SYSTEM_ARM)
  add_test(NAME rig.mcu_unit
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/mcu-run.sh
                   ${PROJECT_SOURCE_DIR}/firmware/mcu/check_app.py ${PSOCAL_RIG_QEMU_SYSTEM_ARM}
                   ${PSOCAL_MCU_IMAGE_DIR}/bin/psocal-mcu-app.elf
                   $<TARGET_FILE:psocal-frontend-log>
                   ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_CURRENT_BINARY_DIR}/mcu-unit
                   ${CMAKE_BINARY_DIR}/mcu-seed/flash.bin)
  set_tests_properties(rig.mcu_unit PROPERTIES
    LABELS "rig;mcu" TIMEOUT 900 SKIP_RETURN_CODE 77 COST 110
    FIXTURES_REQUIRED "mcu_app;mcu_seed")
endif()
