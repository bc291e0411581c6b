# Footprint of the core on a bare-metal target: `cmake --build --preset cortex-m4f --target size`.
#
# Prints arm-none-eabi-size of libpsocal_core.a (every object, then the totals) and of two
# small images linked as firmware would be (--gc-sections, newlib-nano, no system calls):
#   psocal_size_probe           runs Calibrator<float> on twelve poses held in flash;
#   psocal_size_probe_baseline  the same program without the calibration.
# Their difference is what a float calibration costs in flash and RAM. The probe must not link
# malloc, free or operator new: the link fails if anything references them, and a post-build
# scan of the image's symbols catches what the link-time trap cannot (newlib's _malloc_r).

set(_probe_dir ${PROJECT_SOURCE_DIR}/tests/bench)

# The size tool sits next to the nm that CMake found for the cross toolchain.
get_filename_component(_binutils_dir "${CMAKE_NM}" DIRECTORY)
get_filename_component(_nm_name "${CMAKE_NM}" NAME)
string(REGEX REPLACE "nm$" "size" _size_name "${_nm_name}")
find_program(PSOCAL_SIZE_TOOL NAMES ${_size_name} HINTS ${_binutils_dir} NO_DEFAULT_PATH)
find_program(PSOCAL_SIZE_TOOL NAMES ${_size_name} size)
if(NOT PSOCAL_SIZE_TOOL)
  message(FATAL_ERROR "size.cmake: no ${_size_name} next to ${CMAKE_NM}")
endif()

# References to these become references to undefined __wrap_<name>: any use of the heap
# fails the link and names the function that asked for it.
set(_heap_entry_points
  malloc free calloc realloc memalign aligned_alloc posix_memalign
  _Znwj _Znaj _ZnwjRKSt9nothrow_t _ZnajRKSt9nothrow_t
  _ZdlPv _ZdaPv _ZdlPvj _ZdaPvj)
set(_heap_trap_options)
foreach(_symbol IN LISTS _heap_entry_points)
  list(APPEND _heap_trap_options "LINKER:--wrap=${_symbol}")
endforeach()

set(_firmware_link_options
  -specs=nano.specs -specs=nosys.specs
  LINKER:--gc-sections)

foreach(_probe IN ITEMS psocal_size_probe psocal_size_probe_baseline)
  add_executable(${_probe} EXCLUDE_FROM_ALL ${_probe_dir}/size_probe.cpp)
  target_link_libraries(${_probe} PRIVATE psocal::core psocal_warnings psocal_embedded_rules)
  target_link_options(${_probe} PRIVATE ${_firmware_link_options} ${_heap_trap_options}
    "LINKER:-Map=$<TARGET_FILE:${_probe}>.map")
  set_target_properties(${_probe} PROPERTIES SUFFIX .elf)
  add_custom_command(TARGET ${_probe} POST_BUILD
    COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DIMAGE=$<TARGET_FILE:${_probe}>
            -P ${_probe_dir}/check_no_heap.cmake
    VERBATIM)
endforeach()
target_compile_definitions(psocal_size_probe_baseline PRIVATE PSOCAL_SIZE_PROBE_BASELINE)

add_custom_target(size
  COMMAND ${CMAKE_COMMAND}
          -DSIZE=${PSOCAL_SIZE_TOOL} -DNM=${CMAKE_NM}
          -DLIBRARY=$<TARGET_FILE:psocal_core>
          -DPROBE=$<TARGET_FILE:psocal_size_probe>
          -DBASELINE=$<TARGET_FILE:psocal_size_probe_baseline>
          "-DTARGET_DESCRIPTION=${CMAKE_SYSTEM_PROCESSOR}, ${CMAKE_BUILD_TYPE}"
          -P ${_probe_dir}/size_report.cmake
  DEPENDS psocal_core psocal_size_probe psocal_size_probe_baseline
  VERBATIM
  USES_TERMINAL)
