# Cortex-M4 with its single-precision FPU (FPv4-SP-D16), hard-float ABI: float arithmetic runs
# on the FPU, double in software. The compiler and embedded rules live in arm-none-eabi.cmake.
set(CMAKE_SYSTEM_PROCESSOR cortex-m4)
set(PSOCAL_ARM_CPU_FLAGS "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard")
include(${CMAKE_CURRENT_LIST_DIR}/arm-none-eabi.cmake)
