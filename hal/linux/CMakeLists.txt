# Backends for a Linux board: the monotonic clock, file-backed two-slot storage, getrandom and
# a sysfs (hwmon or IIO) temperature attribute.
add_library(psocal_hal_linux STATIC src/monotonic_clock.cpp src/file_storage.cpp
  src/getrandom_entropy.cpp src/sysfs_temperature.cpp)
add_library(psocal::hal_linux ALIAS psocal_hal_linux)
target_include_directories(psocal_hal_linux PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(psocal_hal_linux PUBLIC psocal::hal PRIVATE psocal_warnings)
