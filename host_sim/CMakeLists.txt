# host_sim: the simulated accelerometer and the psocal-sim tool. Host only: exceptions, the
# heap and the standard random engines are fine here.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_library(psocal_host_sim STATIC
  src/accelerometer.cpp
  src/methods.cpp
  src/metrics.cpp
  src/poses.cpp
  src/random_sensor.cpp
  src/thermal.cpp
)
add_library(psocal::host_sim ALIAS psocal_host_sim)
target_include_directories(psocal_host_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(psocal_host_sim PUBLIC psocal::core PRIVATE psocal_warnings)

find_package(Threads REQUIRED)
add_executable(psocal-sim
  tools/psocal_sim.cpp
  tools/table2_command.cpp
  tools/montecarlo_command.cpp
  tools/outlier_montecarlo.cpp
)
target_link_libraries(psocal-sim PRIVATE
  psocal_host_sim CLI11::CLI11 nlohmann_json::nlohmann_json Threads::Threads psocal_warnings)

add_subdirectory(tests)

# The firmware on the simulated HAL backends: psocal-sim firmware, and its tests.
add_subdirectory(backends)
target_sources(psocal-sim PRIVATE tools/firmware_command.cpp tools/bus_command.cpp)
target_link_libraries(psocal-sim PRIVATE
  psocal_sim_backends psocal::firmware psocal::hal_mbedtls psocal::hal_doubles)
include(tests/firmware_sim_tests.cmake)

# Continuous count streams, recordings (columns, candump logs), their calibration, and
# gnuplot figures: psocal-sim stream, calibrate and the --plot options.
target_sources(psocal_host_sim PRIVATE
  src/acquisition.cpp src/crb.cpp src/plot.cpp src/recording.cpp src/stream.cpp)
target_link_libraries(psocal_host_sim PRIVATE psocal::protocol)
target_sources(psocal-sim PRIVATE
  tools/acquisition_cli.cpp tools/acquisition_plot.cpp tools/calibrate_command.cpp
  tools/montecarlo_plot.cpp tools/stream_command.cpp tools/table2_plot.cpp)
