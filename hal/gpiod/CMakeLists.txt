# Backend: digital lines and a pulse counter on the GPIO character device, with libgpiod 1.6's
# C++ bindings (Debian libgpiod-dev). Built only where pkg-config finds libgpiodcxx.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBGPIODCXX REQUIRED IMPORTED_TARGET libgpiodcxx)
add_library(psocal_hal_gpiod STATIC src/gpiod_io.cpp src/gpiod_pulse_source.cpp src/gpiod_lines.cpp)
add_library(psocal::hal_gpiod ALIAS psocal_hal_gpiod)
target_include_directories(psocal_hal_gpiod PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(psocal_hal_gpiod PUBLIC psocal::hal PRIVATE PkgConfig::LIBGPIODCXX psocal_warnings)
