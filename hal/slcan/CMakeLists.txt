# Backend: hal::CanLink over a serial port speaking Lawicel SLCAN (any board with a UART).
# Freestanding like the firmware: no heap, no exceptions, no OS.
add_library(psocal_hal_slcan STATIC src/slcan_link.cpp)
add_library(psocal::hal_slcan ALIAS psocal_hal_slcan)
target_include_directories(psocal_hal_slcan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(psocal_hal_slcan PUBLIC psocal::hal PRIVATE psocal_warnings psocal_embedded_rules)
