find_package(GTest REQUIRED)
include(GoogleTest)
# Helpers the tests share, one header per concern (tests/support).
add_library(psocal_test_support INTERFACE)
target_include_directories(psocal_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
add_subdirectory(unit)
if(PSOCAL_BUILD_TOOLS)
  add_subdirectory(bench)
endif()
add_subdirectory(acquisition)
add_subdirectory(protocol)
add_subdirectory(firmware)
add_subdirectory(host_client)
# Fuzz targets: replayed on their corpora here; libFuzzer binaries in the fuzz preset.
if(PSOCAL_BUILD_TOOLS OR PSOCAL_FUZZ)
  add_subdirectory(fuzz)
endif()
# The soak of the firmware application in simulated time.
add_subdirectory(soak)
add_subdirectory(hal)
# Host unit tests of the Linux board's storage and configuration (built where the board is).
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_subdirectory(linux)
endif()
# Real-kernel tests of the Linux board (label "rig"); they run the host's own binaries.
if(CMAKE_SYSTEM_NAME STREQUAL "Linux" AND NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(rig)
endif()
