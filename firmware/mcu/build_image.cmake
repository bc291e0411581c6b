# cmake -DSOURCE_DIR=.. -P build_image.cmake
# Configures the cortex-m4f preset's tree (the bare-metal Cortex-M4F, MinSizeRel) and builds
# the mps2-an386 image; its link fails if it uses the heap or exceeds its flash/RAM budget.
# The host's mcu tests use that same tree, so `make test`'s cortex-m4f stage finds it built.
execute_process(
  COMMAND ${CMAKE_COMMAND} --preset cortex-m4f
  WORKING_DIRECTORY ${SOURCE_DIR}
  RESULT_VARIABLE configured)
if(NOT configured EQUAL 0)
  message(FATAL_ERROR "configuring the Cortex-M4F image failed")
endif()
execute_process(
  COMMAND ${CMAKE_COMMAND} --build --preset cortex-m4f --target psocal-mcu-table2 -j 2
  WORKING_DIRECTORY ${SOURCE_DIR}
  RESULT_VARIABLE built)
if(NOT built EQUAL 0)
  message(FATAL_ERROR "building the Cortex-M4F image failed")
endif()
