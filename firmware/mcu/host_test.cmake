# The host side, in a native host configuration (included by CMakeLists.txt here): the double
# reference and the ctest of the Cortex-M4F image.
#
#   mcu.image.build   configures and builds the image in the cortex-m4f preset's tree
#                     (PSOCAL_MCU_IMAGE_DIR: toolchains/arm-none-eabi-cortex-m4f.cmake,
#                     MinSizeRel, the heap check runs on its link);
#   mcu.table2        runs it under qemu-system-arm (mps2-an386, semihosting, -icount
#                     shift=0) and compares its canonical result with the double reference;
#   mcu.app.build     builds the unit image psocal-mcu-app the same way (it fetches Debian's
#                     mbedTLS source at configure time);
#   mcu.app           drives the unit image over its SLCAN UART (check_app.py unit): garbage on
#                     the line, self-calibration, power cycles, recalibration, commit by
#                     challenge-response, revert, abort, a failing flash, factory reset;
#   mcu.app_seed      a flash with records 1 and 2 (check_app.py seed), for the next two;
#   mcu.app_powerloss 20 power losses during a commit (check_app.py powerloss), two
#                     emulators at once.
# Both carry the label "mcu". Without qemu-system-arm, arm-none-eabi-g++ or python3 they are
# skipped, and configure says why.
add_executable(psocal-mcu-reference ${CMAKE_CURRENT_SOURCE_DIR}/host_reference.cpp)
target_include_directories(psocal-mcu-reference PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/host_sim/include)
target_link_libraries(psocal-mcu-reference PRIVATE psocal::core psocal_warnings)

find_program(PSOCAL_QEMU_SYSTEM_ARM qemu-system-arm)
find_program(PSOCAL_ARM_NONE_EABI_GXX arm-none-eabi-g++)
find_package(Python3 COMPONENTS Interpreter)

set(PSOCAL_MCU_TOLERANCE 1e-5 CACHE STRING
    "Largest error of the image's float calibration against the double reference (check_table2.py)")

set(_missing)
foreach(_tool IN ITEMS PSOCAL_QEMU_SYSTEM_ARM PSOCAL_ARM_NONE_EABI_GXX Python3_EXECUTABLE)
  if(NOT ${_tool})
    list(APPEND _missing ${_tool})
  endif()
endforeach()

if(_missing)
  string(REPLACE ";" ", " _missing "${_missing}")
  message(STATUS "Cortex-M4F image test skipped: not found: ${_missing} "
                 "(Debian qemu-system-arm, gcc-arm-none-eabi, python3; `make deps` installs them)")
  add_test(NAME mcu.table2
    COMMAND ${CMAKE_COMMAND} -E echo
            "skipped: not found: ${_missing} (Debian qemu-system-arm, gcc-arm-none-eabi, python3)")
  set_tests_properties(mcu.table2 PROPERTIES LABELS mcu SKIP_REGULAR_EXPRESSION "skipped:")
  return()
endif()

set(_image_dir ${PSOCAL_MCU_IMAGE_DIR})
add_test(NAME mcu.image.build
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/build_image.cmake)
# COST: the image is the first link of the chain to the MCU rig, so it starts first.
set_tests_properties(mcu.image.build PROPERTIES
  LABELS mcu FIXTURES_SETUP mcu_image TIMEOUT 1200 RESOURCE_LOCK mcu_image COST 200)

add_test(NAME mcu.table2
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_table2.py
          --qemu ${PSOCAL_QEMU_SYSTEM_ARM}
          --image ${_image_dir}/bin/psocal-mcu-table2.elf
          --reference $<TARGET_FILE:psocal-mcu-reference>
          --tolerance ${PSOCAL_MCU_TOLERANCE})
set_tests_properties(mcu.table2 PROPERTIES
  LABELS mcu FIXTURES_REQUIRED mcu_image TIMEOUT 300 RESOURCE_LOCK mcu_image)

# The unit image's tests replay the rig's simulated front-end (tests/rig, not in the
# sanitizer build, which leaves them out).
if(NOT TARGET psocal-frontend-log)
  return()
endif()
add_test(NAME mcu.app.build
  COMMAND ${CMAKE_COMMAND} --build ${_image_dir} --target psocal-mcu-app -j 2)
set_tests_properties(mcu.app.build PROPERTIES
  LABELS mcu FIXTURES_REQUIRED mcu_image FIXTURES_SETUP mcu_app TIMEOUT 1200
  RESOURCE_LOCK mcu_image)
# The flash with records 1 and 2 (two power-up self-calibrations) is made once, by
# mcu.app_seed, for mcu.app_powerloss and the rig (rig.mcu_unit), which copy it.
set(PSOCAL_MCU_SEED_FLASH ${CMAKE_BINARY_DIR}/mcu-seed/flash.bin)
foreach(_scenario IN ITEMS unit seed powerloss)
  set(_name mcu.app_${_scenario})
  set(_work ${CMAKE_CURRENT_BINARY_DIR}/app-${_scenario})
  set(_extra)
  set(_fixtures mcu_app)
  if(_scenario STREQUAL "unit")
    set(_name mcu.app)
  elseif(_scenario STREQUAL "seed")
    get_filename_component(_work ${PSOCAL_MCU_SEED_FLASH} DIRECTORY)
  elseif(_scenario STREQUAL "powerloss")
    set(_extra --seeded ${PSOCAL_MCU_SEED_FLASH})
    set(_fixtures mcu_app mcu_seed)
  endif()
  add_test(NAME ${_name}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_app.py
            --qemu ${PSOCAL_QEMU_SYSTEM_ARM}
            --image ${_image_dir}/bin/psocal-mcu-app.elf
            --frontend-log $<TARGET_FILE:psocal-frontend-log>
            --work ${_work} ${_extra} ${_scenario})
  set_tests_properties(${_name} PROPERTIES
    LABELS mcu FIXTURES_REQUIRED "${_fixtures}" TIMEOUT 600 RESOURCE_LOCK mcu_image)
endforeach()
set_tests_properties(mcu.app_seed PROPERTIES FIXTURES_SETUP mcu_seed)
# The longest after the rigs: started early, beside a CAN rig.
set_tests_properties(mcu.app_powerloss PROPERTIES COST 90)
