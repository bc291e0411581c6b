# The bare-metal Cortex-M4F image for QEMU's mps2-an386 machine (ARM MPS2 with the AN386 FPGA
# image) and the host test that runs it.
#
# In a Cortex-M4 configuration (the cortex-m4f preset, arm-none-eabi): the image
# psocal-mcu-table2 (a full Calibrator<float> calibration of the Table 2 scenario, printing its
# result over semihosting), the same image without the calibration (its baseline), and the
# `footprint` target that writes docs/footprint.md. Both images are proved heap-free at link
# time. In a native host configuration: the double reference and the ctest that builds the
# image in a nested arm-none-eabi configuration, runs it under qemu-system-arm and compares.
# Anywhere else (the Linux cross builds) nothing.

if(NOT PSOCAL_BUILD_HOST AND CMAKE_SYSTEM_PROCESSOR STREQUAL "cortex-m4"
   AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  include(${CMAKE_CURRENT_SOURCE_DIR}/image.cmake)
elseif(PSOCAL_BUILD_HOST AND NOT CMAKE_CROSSCOMPILING)
  include(${CMAKE_CURRENT_SOURCE_DIR}/host_test.cmake)
endif()
