# The host side of the CAN protocol, one client for psocalctl (firmware/linux) and the
# simulator's host (host_sim): commands with their tags and acks, the unit's status, heartbeat,
# temperature and result frames, and the challenge-response that authorises a command.
# Depends on the protocol and the HAL interfaces only (no backend), so each user brings its
# own link and its own way of waiting. Host code: it uses the heap.
add_library(psocal_host_client STATIC src/host_client.cpp)
add_library(psocal::host_client ALIAS psocal_host_client)
target_include_directories(psocal_host_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(psocal_host_client
  PUBLIC psocal::protocol psocal::protocol_hal psocal::hal
  PRIVATE psocal_warnings)
