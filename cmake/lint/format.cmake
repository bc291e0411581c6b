# clang-format over the project's C and C++ sources: core/, hal/, firmware/, host_sim/ and
# tests/ (the benchmarks are tests/bench). The tree holds no third-party or generated sources;
# the unit image's mbedTLS is unpacked into the build tree, outside these folders.
#
#   cmake -DMODE=fix -P cmake/lint/format.cmake     rewrites the files (make format)
#   cmake -DMODE=check -P cmake/lint/format.cmake   fails on any file clang-format would change
#                                                   (the ctest test lint.format)
#
# CLANG_FORMAT may name the executable; by default clang-format-14, the version whose output
# .clang-format is written for (another version may format some lines differently).
cmake_minimum_required(VERSION 3.25)

get_filename_component(_root "${CMAKE_CURRENT_LIST_DIR}/../.." ABSOLUTE)
set(_patterns)
foreach(_folder core hal firmware host_sim tests)
  foreach(_ext c h cpp hpp)
    list(APPEND _patterns "${_root}/${_folder}/*.${_ext}")
  endforeach()
endforeach()
file(GLOB_RECURSE _files LIST_DIRECTORIES false RELATIVE "${_root}" ${_patterns})
# The DBC decoder's npm packages (tests/protocol/dbc-check/node_modules) are not ours.
list(FILTER _files EXCLUDE REGEX "/node_modules/")
list(SORT _files)

if(NOT CLANG_FORMAT)
  find_program(CLANG_FORMAT NAMES clang-format-14)
endif()
if(NOT CLANG_FORMAT)
  message(FATAL_ERROR "clang-format-14 not found (Debian package clang-format-14; make deps)")
endif()

if(MODE STREQUAL "fix")
  execute_process(COMMAND "${CLANG_FORMAT}" -i --style=file ${_files}
                  WORKING_DIRECTORY "${_root}" RESULT_VARIABLE _result)
elseif(MODE STREQUAL "check")
  execute_process(COMMAND "${CLANG_FORMAT}" --dry-run --Werror --style=file ${_files}
                  WORKING_DIRECTORY "${_root}" RESULT_VARIABLE _result)
else()
  message(FATAL_ERROR "format.cmake: -DMODE=fix or -DMODE=check")
endif()
list(LENGTH _files _count)
if(NOT _result EQUAL 0)
  message(FATAL_ERROR "clang-format ${MODE}: ${_count} files, failed (${_result}); "
                      "make format rewrites them")
endif()
message(STATUS "clang-format ${MODE}: ${_count} files")
