# The Linux board: the psocald daemon (composition root over SocketCAN, libgpiod, files and
# mbedTLS) and psocalctl, the host-side client over SocketCAN.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_library(psocal_linux_common STATIC common/src/protocol_text.cpp common/src/key_file.cpp)
target_include_directories(psocal_linux_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common/include)
target_link_libraries(psocal_linux_common PUBLIC psocal::protocol psocal::hal psocal::protocol_hal
                      PRIVATE psocal::core psocal_warnings)

# psocald's configuration parser, a library of its own so that tests/linux can test it.
add_library(psocal_psocald_config STATIC psocald/daemon_config.cpp psocald/service_notify.cpp)
target_include_directories(psocal_psocald_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/psocald)
target_link_libraries(psocal_psocald_config
  PUBLIC psocal::firmware psocal::hal_gpiod psocal::hal_linux
  PRIVATE nlohmann_json::nlohmann_json psocal_warnings)

add_executable(psocald psocald/main.cpp)
target_link_libraries(psocald PRIVATE
  psocal_psocald_config
  psocal::firmware psocal::hal_linux psocal::hal_socketcan psocal::hal_gpiod psocal::hal_mbedtls
  psocal_linux_common CLI11::CLI11 nlohmann_json::nlohmann_json psocal_warnings)

# psocalctl's output (the frames as JSON documents and their text), a library of its own so
# that tests/linux can test it.
add_library(psocal_psocalctl_output STATIC psocalctl/output.cpp)
target_include_directories(psocal_psocalctl_output PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/psocalctl)
target_link_libraries(psocal_psocalctl_output
  PUBLIC psocal::host_client psocal::protocol psocal::hal nlohmann_json::nlohmann_json
  PRIVATE psocal::core psocal::protocol_hal psocal_linux_common psocal_warnings)

# psocalctl: the command line (main.cpp), the session with one unit, one file per subcommand
# group, and the fleet. The protocol's host side is psocal::host_client, the simulator's too.
add_executable(psocalctl
  psocalctl/main.cpp psocalctl/session.cpp
  psocalctl/query.cpp psocalctl/authorise.cpp psocalctl/calibrate.cpp psocalctl/monitor.cpp
  psocalctl/fleet.cpp)
target_link_libraries(psocalctl PRIVATE
  psocal_psocalctl_output psocal::core psocal::host_client psocal::hal_socketcan
  psocal::hal_mbedtls psocal_linux_common CLI11::CLI11 nlohmann_json::nlohmann_json psocal_warnings)
