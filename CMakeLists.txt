cmake_minimum_required(VERSION 3.25)
project(psocal VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Bare-metal targets build the core alone; hosted ones build everything.
option(PSOCAL_BUILD_HOST "Build host tools, simulator, tests and benchmarks" ON)
option(PSOCAL_SANITIZE "Sanitizer build: skip the heavy statistical tests" OFF)
# Cross builds test the board code (core, firmware, HAL backends, psocald) under qemu-user and
# leave out what only the development host runs: psocal-sim and its tests, the benchmarks and
# the fuzz replays (the host and sanitize builds run those).
option(PSOCAL_BUILD_TOOLS "Build psocal-sim, its tests, the benchmarks and the fuzz replays" ON)
# The lint tests (cmake/lint.cmake): clang-format's check and clang-tidy; the host preset.
option(PSOCAL_LINT "Register the lint tests (clang-format-14, clang-tidy-14)" OFF)
option(PSOCAL_FUZZ "Also build the libFuzzer targets of tests/fuzz (clang, the fuzz preset)" OFF)
if(PSOCAL_FUZZ)
  # The fuzz preset's flags name two ignorelists, and clang-14 writes only the sanitizer one
  # into the dependency files: the coverage one's digest as a definition rebuilds everything
  # when it changes, as a change of the other does.
  set(coverage_ignorelist ${PROJECT_SOURCE_DIR}/tests/fuzz/coverage_ignorelist.txt)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${coverage_ignorelist})
  file(MD5 ${coverage_ignorelist} coverage_ignorelist_md5)
  add_compile_definitions(PSOCAL_FUZZ_COVERAGE_IGNORELIST_MD5=${coverage_ignorelist_md5})
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

include(cmake/warnings.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# Dependency rule: core -> Eigen; hal interfaces -> nothing; firmware -> core + hal
# interfaces; host_sim -> hal interfaces (+ core for the tools); one composition root each.
add_subdirectory(core)
add_subdirectory(hal)
add_subdirectory(firmware)

if(PSOCAL_BUILD_HOST)
  # The Cortex-M4F tree the host's mcu and rig tests build and run: the cortex-m4f preset's
  # (firmware/mcu/build_image.cmake), so `make test`'s cortex-m4f stage finds it built.
  set(PSOCAL_MCU_IMAGE_DIR ${PROJECT_SOURCE_DIR}/build/cortex-m4f)
  enable_testing()
  add_subdirectory(host_sim)
  add_subdirectory(tests)
  if(PSOCAL_LINT)
    include(cmake/lint.cmake)
  endif()
endif()

# Footprint report of the bare-metal build (`cmake --build --preset cortex-m4f --target size`).
if(NOT PSOCAL_BUILD_HOST)
  include(cmake/size.cmake)
endif()

# The Cortex-M4F image for QEMU's mps2-an386 (bare-metal builds) and its host test.
add_subdirectory(firmware/mcu)
