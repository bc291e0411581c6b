# The host side, in a native host configuration (included by CMakeLists.txt here): the double
# reference and the ctest of the Cortex-M4F image.
#
#   mcu.image.build   configures and builds the image in a nested arm-none-eabi configuration
#                     (toolchains/arm-none-eabi-cortex-m4f.cmake, MinSizeRel, the heap check
#                     runs on its link) under this build tree's mcu-image/;
#   mcu.table2        runs it under qemu-system-arm (mps2-an386, semihosting, -icount
#                     shift=0) and compares its canonical result with the double reference.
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

set(_image_dir ${CMAKE_BINARY_DIR}/mcu-image)
add_test(NAME mcu.image.build
  COMMAND ${CMAKE_COMMAND}
          -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${_image_dir}
          -DGENERATOR=${CMAKE_GENERATOR}
          -DTOOLCHAIN=${PROJECT_SOURCE_DIR}/toolchains/arm-none-eabi-cortex-m4f.cmake
          -P ${CMAKE_CURRENT_SOURCE_DIR}/build_image.cmake)
set_tests_properties(mcu.image.build PROPERTIES
  LABELS mcu FIXTURES_SETUP mcu_image TIMEOUT 1200 RESOURCE_LOCK mcu_image)

add_test(NAME mcu.table2
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_table2.py
          --qemu ${PSOCAL_QEMU_SYSTEM_ARM}
          --image ${_image_dir}/bin/psocal-mcu-table2.elf
          --reference $<TARGET_FILE:psocal-mcu-reference>
          --tolerance ${PSOCAL_MCU_TOLERANCE})
set_tests_properties(mcu.table2 PROPERTIES
  LABELS mcu FIXTURES_REQUIRED mcu_image TIMEOUT 300 RESOURCE_LOCK mcu_image)
