# firmware: the application that runs on the IMU board, HAL-agnostic.
add_subdirectory(protocol)
add_subdirectory(app)

# The host side of the protocol, shared by psocalctl and the simulator: protocol + HAL
# interfaces, nothing of the firmware application.
if(PSOCAL_BUILD_HOST)
  add_subdirectory(host_client)
endif()

# The Linux board's daemon and host client.
if(PSOCAL_BUILD_HOST AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_subdirectory(linux)
endif()
