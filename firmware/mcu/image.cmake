# The images, in the Cortex-M4F configuration (included by CMakeLists.txt here).
find_package(Python3 COMPONENTS Interpreter)

# The size tool sits next to the nm that CMake found for the cross toolchain.
get_filename_component(_mcu_binutils_dir "${CMAKE_NM}" DIRECTORY)
string(REGEX REPLACE "nm$" "" _mcu_binutils_prefix "${CMAKE_NM}")
find_program(PSOCAL_MCU_SIZE NAMES ${_mcu_binutils_prefix}size arm-none-eabi-size
             HINTS ${_mcu_binutils_dir})
find_program(PSOCAL_MCU_OBJDUMP NAMES ${_mcu_binutils_prefix}objdump arm-none-eabi-objdump
             HINTS ${_mcu_binutils_dir})
find_program(PSOCAL_QEMU_SYSTEM_ARM qemu-system-arm)

# Per-function stack frames (.su) and the call graph with them (.ci), for the footprint's
# worst-case stack analysis. They change no code.
set(_mcu_stack_flags -fstack-usage -fcallgraph-info=su)
target_compile_options(psocal_core PRIVATE ${_mcu_stack_flags})

# Every allocator entry point becomes an undefined __wrap_<name>: a use of the heap fails the
# link and names the function that asked for it. The image links no system-call stubs
# (no nosys.specs), so _sbrk is undefined too; check_no_heap.cmake scans what is left.
set(_mcu_heap_entry_points
  malloc free calloc realloc memalign aligned_alloc posix_memalign
  _malloc_r _free_r _calloc_r _realloc_r _memalign_r
  _Znwj _Znaj _ZnwjRKSt9nothrow_t _ZnajRKSt9nothrow_t
  _ZdlPv _ZdaPv _ZdlPvj _ZdaPvj)
set(_mcu_heap_trap)
foreach(_symbol IN LISTS _mcu_heap_entry_points)
  list(APPEND _mcu_heap_trap "LINKER:--wrap=${_symbol}")
endforeach()

set(_mcu_linker_script ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an386.ld)
foreach(_image IN ITEMS psocal-mcu-table2 psocal-mcu-baseline psocal-mcu-thermal)
  add_executable(${_image} EXCLUDE_FROM_ALL
    ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/startup.c)
  target_link_libraries(${_image} PRIVATE psocal::core psocal_warnings psocal_embedded_rules)
  # The semihosting trap startup.c shares with hal/mps2 (a header only; nothing else of it).
  target_include_directories(${_image} PRIVATE ${PROJECT_SOURCE_DIR}/hal/mps2/include)
  target_compile_options(${_image} PRIVATE ${_mcu_stack_flags})
  target_link_options(${_image} PRIVATE
    -nostartfiles -specs=nano.specs -T${_mcu_linker_script}
    LINKER:--gc-sections ${_mcu_heap_trap}
    "LINKER:-Map=$<TARGET_FILE:${_image}>.map")
  set_target_properties(${_image} PROPERTIES SUFFIX .elf LINK_DEPENDS ${_mcu_linker_script})
  add_custom_command(TARGET ${_image} POST_BUILD
    COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DIMAGE=$<TARGET_FILE:${_image}>
            -P ${PROJECT_SOURCE_DIR}/tests/bench/check_no_heap.cmake
    VERBATIM)
endforeach()
target_compile_definitions(psocal-mcu-baseline PRIVATE PSOCAL_MCU_BASELINE)
# The thermal model's refit of a commit, timed alone (footprint.py's "refit" section).
target_compile_definitions(psocal-mcu-thermal PRIVATE PSOCAL_MCU_THERMAL_REFIT)
target_link_libraries(psocal-mcu-thermal PRIVATE psocal::firmware)

# The unit image's section of the footprint (app_footprint.py) needs the host's simulated
# front-end (psocal-frontend-log, `make footprint` builds it) to drive the image.
set(PSOCAL_FRONTEND_LOG "" CACHE FILEPATH
    "The host's psocal-frontend-log, for the unit image's part of the footprint (optional)")
set(_mcu_app_footprint ${CMAKE_COMMAND} -E echo
    "unit image footprint skipped: needs mbedTLS's source and PSOCAL_FRONTEND_LOG (make footprint)")
set(_mcu_app_footprint_depends)
if(TARGET psocal::hal_mbedtls AND PSOCAL_FRONTEND_LOG)
  set(_mcu_app_footprint ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/app_footprint.py
      --size ${PSOCAL_MCU_SIZE} --qemu ${PSOCAL_QEMU_SYSTEM_ARM}
      --image $<TARGET_FILE:psocal-mcu-app> --frontend-log ${PSOCAL_FRONTEND_LOG}
      --output ${PROJECT_SOURCE_DIR}/docs/footprint.md)
  set(_mcu_app_footprint_depends psocal-mcu-app)
endif()

# `cmake --build --preset cortex-m4f --target footprint` (`make footprint`): measures the
# image (size, stack, instructions under QEMU) and writes docs/footprint.md.
set(PSOCAL_MCU_REFERENCE "" CACHE FILEPATH
    "The host's psocal-mcu-reference, for footprint's float-against-double table (optional)")
string(TOUPPER "${CMAKE_BUILD_TYPE}" _mcu_build_type)
set(_mcu_cxx_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_mcu_build_type}}")
if(Python3_FOUND)
  add_custom_target(footprint
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/footprint.py
            --size ${PSOCAL_MCU_SIZE}
            --objdump ${PSOCAL_MCU_OBJDUMP}
            --qemu "${PSOCAL_QEMU_SYSTEM_ARM}"
            --image $<TARGET_FILE:psocal-mcu-table2>
            --baseline $<TARGET_FILE:psocal-mcu-baseline>
            --thermal $<TARGET_FILE:psocal-mcu-thermal>
            --core-library $<TARGET_FILE:psocal_core>
            --build-dir ${CMAKE_BINARY_DIR}
            --compiler "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
            --flags "${_mcu_cxx_flags}"
            --build-type "${CMAKE_BUILD_TYPE}"
            --reference "${PSOCAL_MCU_REFERENCE}"
            --output ${PROJECT_SOURCE_DIR}/docs/footprint.md
    COMMAND ${_mcu_app_footprint}
    DEPENDS psocal-mcu-table2 psocal-mcu-baseline psocal-mcu-thermal psocal_core
            ${_mcu_app_footprint_depends}
    VERBATIM
    USES_TERMINAL)
else()
  add_custom_target(footprint
    COMMAND ${CMAKE_COMMAND} -E echo "footprint needs python3 (Debian python3)"
    COMMAND ${CMAKE_COMMAND} -E false)
endif()

# psocal-mcu-app: the whole unit, firmware::Application<float> on the MPS2 backends (its
# composition root is app/main.cpp), heap-free at link time like the images above. It needs
# the mbedTLS that hal/mbedtls/mcu/mcu.cmake builds from Debian's source.
if(TARGET psocal::hal_mbedtls)
  add_executable(psocal-mcu-app EXCLUDE_FROM_ALL
    ${CMAKE_CURRENT_SOURCE_DIR}/app/main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/app/boot_args.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/startup.c)
  target_link_libraries(psocal-mcu-app PRIVATE
    psocal::firmware psocal::hal_mps2 psocal::hal_slcan psocal::hal_mbedtls
    psocal_warnings psocal_embedded_rules)
  foreach(_library IN ITEMS psocal_firmware psocal_protocol psocal_hal_mps2 psocal_hal_slcan
                            psocal_hal_mbedtls psocal_mbedcrypto_mcu)
    target_compile_options(${_library} PRIVATE ${_mcu_stack_flags})
  endforeach()
  target_compile_options(psocal-mcu-app PRIVATE ${_mcu_stack_flags})
  # Not the solver image's compile of startup.c: a compiler cache hit restores .su but not the
  # .ci call graph that footprint.py reads, so the two compiles must not look identical.
  target_compile_definitions(psocal-mcu-app PRIVATE PSOCAL_MCU_UNIT_IMAGE)
  # The budget of the part it stands for (an STM32F405: 1 MiB flash, 128 KiB + 64 KiB RAM);
  # the module's own budget (64 KiB flash, 16 KiB RAM without board and crypto) is checked
  # by footprint.py on the linker map.
  target_link_options(psocal-mcu-app PRIVATE
    -nostartfiles -specs=nano.specs -T${_mcu_linker_script}
    LINKER:--defsym=PSOCAL_FLASH_BUDGET=1024K LINKER:--defsym=PSOCAL_RAM_BUDGET=128K
    LINKER:--gc-sections ${_mcu_heap_trap}
    "LINKER:-Map=$<TARGET_FILE:psocal-mcu-app>.map")
  set_target_properties(psocal-mcu-app PROPERTIES SUFFIX .elf LINK_DEPENDS ${_mcu_linker_script})
  add_custom_command(TARGET psocal-mcu-app POST_BUILD
    COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DIMAGE=$<TARGET_FILE:psocal-mcu-app>
            -P ${PROJECT_SOURCE_DIR}/tests/bench/check_no_heap.cmake
    VERBATIM)
endif()
