# Backend: CAN over a Linux SocketCAN raw socket (any kernel CAN driver, vcan included).
add_library(psocal_hal_socketcan STATIC src/socketcan_link.cpp)
add_library(psocal::hal_socketcan ALIAS psocal_hal_socketcan)
target_include_directories(psocal_hal_socketcan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(psocal_hal_socketcan PUBLIC psocal::hal PRIVATE psocal_warnings)
