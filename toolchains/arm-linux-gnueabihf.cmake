# 32-bit ARM Linux with the hard-float ABI (Debian armhf: ARMv7-A, Thumb-2, VFPv3-D16),
# Debian's g++-arm-linux-gnueabihf. Tests run under qemu-arm (Debian qemu-user). The rules
# live in linux-cross.cmake.
set(CMAKE_SYSTEM_PROCESSOR armv7l)
set(PSOCAL_CROSS_TRIPLE arm-linux-gnueabihf)
set(PSOCAL_QEMU_USER qemu-arm)
include(${CMAKE_CURRENT_LIST_DIR}/linux-cross.cmake)
