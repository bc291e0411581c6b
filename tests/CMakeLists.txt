find_package(GTest REQUIRED)
include(GoogleTest)
# Helpers the tests share, one header per concern (tests/support).
add_library(psocal_test_support INTERFACE)
target_include_directories(psocal_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
add_subdirectory(unit)
add_subdirectory(bench)
add_subdirectory(acquisition)
add_subdirectory(protocol)
add_subdirectory(firmware)
# Fuzz targets: replayed on their corpora here; libFuzzer binaries in the fuzz preset.
add_subdirectory(fuzz)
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
