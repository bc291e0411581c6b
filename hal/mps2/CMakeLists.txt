# Backends of the ARM MPS2 boards (FPGA images AN385/AN386, QEMU's mps2-an385/-an386): the
# CMSDK UART under hal::SerialPort (for hal/slcan), SysTick as hal::Clock, an STM32F4-like
# NOR flash stand-in under hal::Storage, the FPGA LED and boot-argument lines as
# hal::DigitalIo, the host's entropy and a temperature file through semihosting. Cortex-M
# builds only.
add_library(psocal_hal_mps2 STATIC
  src/board_lines.cpp
  src/cmsdk_uart.cpp
  src/emulated_nor_flash.cpp
  src/host_entropy.cpp
  src/host_temperature.cpp
  src/nor_flash_storage.cpp
  src/semihosting.cpp
  src/systick_clock.cpp
)
add_library(psocal::hal_mps2 ALIAS psocal_hal_mps2)
target_include_directories(psocal_hal_mps2 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(psocal_hal_mps2 PUBLIC psocal::hal psocal::hal_slcan
  PRIVATE psocal_warnings psocal_embedded_rules)
