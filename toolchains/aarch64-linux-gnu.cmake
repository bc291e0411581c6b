# 64-bit ARM Linux (ARMv8-A, e.g. a Cortex-A53/A72 IMU board), Debian's g++-aarch64-linux-gnu.
# Tests run under qemu-aarch64 (Debian qemu-user). The rules live in linux-cross.cmake.
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(PSOCAL_CROSS_TRIPLE aarch64-linux-gnu)
set(PSOCAL_QEMU_USER qemu-aarch64)
include(${CMAKE_CURRENT_LIST_DIR}/linux-cross.cmake)
