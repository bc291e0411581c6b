# hal: the interfaces the firmware sees. Header-only, depending on nothing.
add_library(psocal_hal_interfaces INTERFACE)
add_library(psocal::hal ALIAS psocal_hal_interfaces)
target_include_directories(psocal_hal_interfaces INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

if(PSOCAL_BUILD_HOST)
  add_subdirectory(doubles)
  add_subdirectory(mbedtls)
endif()

# Linux board backends: monotonic clock, file storage, SocketCAN, libgpiod.
if(PSOCAL_BUILD_HOST AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_subdirectory(linux)
  add_subdirectory(socketcan)
  add_subdirectory(gpiod)
endif()
