# The firmware application: core + HAL interfaces + protocol codec. No backend, no OS.
add_library(psocal_firmware STATIC
  src/application.cpp
  src/authoriser.cpp
  src/calibration_record.cpp
  src/calibration_store.cpp
  src/in_use_learner.cpp
  src/record_model.cpp
  src/temperature_monitor.cpp
  src/thermal_record.cpp
  src/thermal_store.cpp
)
add_library(psocal::firmware ALIAS psocal_firmware)
target_include_directories(psocal_firmware PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(psocal_firmware
  PUBLIC psocal::core psocal::hal psocal::protocol psocal::protocol_hal
  PRIVATE psocal_warnings psocal_embedded_rules)
