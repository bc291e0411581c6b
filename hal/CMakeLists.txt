# hal: the interfaces the firmware sees. Header-only, depending on nothing.
add_library(psocal_hal_interfaces INTERFACE)
add_library(psocal::hal ALIAS psocal_hal_interfaces)
target_include_directories(psocal_hal_interfaces INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

if(PSOCAL_BUILD_HOST)
  add_subdirectory(doubles)
  add_subdirectory(mbedtls)
endif()

# CAN over a serial line (SLCAN): freestanding, for any board with a UART (and host tests).
add_subdirectory(slcan)

# Bare-metal Cortex-M: the MPS2 board family's backends (QEMU mps2-an385/-an386) and
# mbedTLS built from Debian's source for the HMAC.
if(NOT PSOCAL_BUILD_HOST AND CMAKE_SYSTEM_PROCESSOR MATCHES "^cortex-m")
  add_subdirectory(mps2)
  include(mbedtls/mcu/mcu.cmake)
endif()

# Linux board backends: monotonic clock, file storage, SocketCAN, libgpiod.
if(PSOCAL_BUILD_HOST AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_subdirectory(linux)
  add_subdirectory(socketcan)
  add_subdirectory(gpiod)
endif()
