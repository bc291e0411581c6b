# host_sim: the simulated accelerometer and the psocal-sim tool. Host only: exceptions, the
# heap and the standard random engines are fine here.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

# The simulator library: sensors, methods and metrics; continuous count streams, recordings
# (columns, candump logs), their calibration and the gnuplot figures.
add_library(psocal_host_sim STATIC
  src/accelerometer.cpp
  src/methods.cpp
  src/metrics.cpp
  src/poses.cpp
  src/random_sensor.cpp
  src/acquisition.cpp src/crb.cpp src/plot.cpp src/recording.cpp src/stream.cpp
  src/thermal.cpp src/chamber.cpp src/recording_analysis.cpp
)
add_library(psocal::host_sim ALIAS psocal_host_sim)
target_include_directories(psocal_host_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(psocal_host_sim PUBLIC psocal::core PRIVATE psocal::protocol psocal_warnings)

# The simulator's header-only scenarios (Table 2's sensor, seeding) for tests and benchmarks
# that link no simulator code. It brings no core library: the allocation proof compiles the
# core's sources itself, every other user links psocal::core.
add_library(psocal_sim INTERFACE)
add_library(psocal::sim ALIAS psocal_sim)
target_include_directories(psocal_sim INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

# The simulated HAL backends the firmware runs on.
add_subdirectory(backends)

# Cross builds test the board code and leave the tool and its tests out (PSOCAL_BUILD_TOOLS).
if(NOT PSOCAL_BUILD_TOOLS)
  return()
endif()

add_executable(psocal-sim
  tools/psocal_sim.cpp
  tools/table2_command.cpp
  tools/montecarlo_command.cpp
  tools/outlier_montecarlo.cpp
  # psocal-sim firmware and bus: the firmware on the simulated backends.
  tools/firmware_command.cpp tools/firmware/report.cpp tools/firmware/sequence.cpp
  tools/firmware/chamber_unit.cpp tools/firmware/in_use_unit.cpp
  tools/bus_command.cpp
  tools/chamber_command.cpp
  tools/recording_analysis_command.cpp tools/recording_analysis_plot.cpp
  # psocal-sim stream and calibrate, and the --plot options.
  tools/acquisition_cli.cpp tools/acquisition_plot.cpp tools/calibrate_command.cpp
  tools/montecarlo_plot.cpp tools/stream_command.cpp tools/table2_plot.cpp
)
target_link_libraries(psocal-sim PRIVATE
  psocal_host_sim psocal_sim_backends psocal::host_client psocal::firmware psocal::hal_mbedtls
  psocal::hal_doubles CLI11::CLI11 nlohmann_json::nlohmann_json Threads::Threads psocal_warnings)

add_subdirectory(tests)
include(tests/firmware_sim_tests.cmake)
