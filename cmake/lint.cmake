# Lint tests (label "lint"; docs/development.md): the format check and clang-tidy over the
# board code, from this build's compile_commands.json. The host preset turns them on; the
# sanitize, coverage and cross presets build the same sources and leave them out.
find_program(PSOCAL_CLANG_FORMAT NAMES clang-format-14)
find_program(PSOCAL_CLANG_TIDY NAMES clang-tidy-14)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
if(NOT PSOCAL_CLANG_FORMAT OR NOT PSOCAL_CLANG_TIDY)
  message(FATAL_ERROR "PSOCAL_LINT needs clang-format-14 and clang-tidy-14 "
                      "(Debian packages of those names; make deps installs them)")
endif()

add_test(NAME lint.format
         COMMAND ${CMAKE_COMMAND} -DMODE=check -DCLANG_FORMAT=${PSOCAL_CLANG_FORMAT}
                 -P ${PROJECT_SOURCE_DIR}/cmake/lint/format.cmake)
set_tests_properties(lint.format PROPERTIES LABELS lint COST 1)

# clang-tidy: about 340 s of CPU for the 51 translation units (Eigen's headers are most of it).
# Two tests of about equal cost, so that ctest -j2 runs them side by side: core/ with the
# firmware's portable code, and the HAL backends with the Linux board's tools.
set(_tidy ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/cmake/lint/clang_tidy.py
    ${PSOCAL_CLANG_TIDY} ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
add_test(NAME lint.tidy.core
         COMMAND ${_tidy} core firmware/app firmware/protocol firmware/host_client firmware/mcu)
add_test(NAME lint.tidy.board COMMAND ${_tidy} hal firmware/linux)
# COST: after the Cortex-M4F image build (200), which starts the chain to the MCU rig, and
# before the rest, beside the long tests rather than after them.
set_tests_properties(lint.tidy.core lint.tidy.board PROPERTIES LABELS lint COST 100)
