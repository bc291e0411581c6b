# Simulated HAL backends (ArduPilot SITL style): ordinary implementations of the HAL
# interfaces for the host, with fault knobs, plus the simulated nodes on the bus (pulse
# front-end, pose fixture) and candump formatting. The host on that bus is psocal::host_client,
# the client psocalctl uses too. Host only.
add_library(psocal_sim_backends STATIC
  src/bus_model.cpp
  src/candump.cpp
  src/front_end.cpp
  src/pose_fixture.cpp
  src/sim_can_bus.cpp
  src/sim_digital_io.cpp
  src/sim_storage.cpp
  src/sim_temperature.cpp
)
add_library(psocal::sim_backends ALIAS psocal_sim_backends)
target_include_directories(psocal_sim_backends PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(psocal_sim_backends
  PUBLIC psocal::hal psocal::hal_doubles psocal::protocol psocal::protocol_hal psocal::host_sim
  PRIVATE psocal_warnings)
