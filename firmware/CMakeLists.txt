# firmware: the application that runs on the IMU board, HAL-agnostic.
add_subdirectory(protocol)
add_subdirectory(app)
