# cmake -DSOURCE_DIR=.. -DBINARY_DIR=.. -DGENERATOR=.. -DTOOLCHAIN=.. -P build_image.cmake
# Configures the project for the Cortex-M4F (bare metal, MinSizeRel) in BINARY_DIR and builds
# the mps2-an386 image; its link fails if it uses the heap or exceeds its flash/RAM budget.
execute_process(
  COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${BINARY_DIR} -G ${GENERATOR}
          --toolchain ${TOOLCHAIN} -DCMAKE_BUILD_TYPE=MinSizeRel -DPSOCAL_BUILD_HOST=OFF
  RESULT_VARIABLE configured)
if(NOT configured EQUAL 0)
  message(FATAL_ERROR "configuring the Cortex-M4F image failed")
endif()
execute_process(
  COMMAND ${CMAKE_COMMAND} --build ${BINARY_DIR} --target psocal-mcu-table2 ${EXTRA_TARGETS} -j 2
  RESULT_VARIABLE built)
if(NOT built EQUAL 0)
  message(FATAL_ERROR "building the Cortex-M4F image failed")
endif()
