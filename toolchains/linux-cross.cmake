# Generic cross toolchain for an ARM Linux board, with Debian's cross compilers
# (g++-<triple>) and multiarch target libraries (libgtest-dev:<arch> and the like).
#
# Layered like EmIL's toolchains and like arm-none-eabi.cmake here: a CPU file
# (aarch64-linux-gnu.cmake, arm-linux-gnueabihf.cmake) sets PSOCAL_CROSS_TRIPLE,
# PSOCAL_QEMU_USER and the processor name and then includes this one.
#
# Tests run under QEMU user-mode emulation: CMAKE_CROSSCOMPILING_EMULATOR makes ctest (and
# gtest_discover_tests) start every target executable through qemu-<cpu> -L /usr/<triple>,
# the cross C library's sysroot. Libraries the cross toolchain does not ship (GoogleTest,
# Google Benchmark, mbedTLS) come from Debian's multiarch packages in /usr/lib/<triple>;
# header-only packages (Eigen, CLI11, nlohmann-json) are architecture-independent and the
# host's copy serves the target.
#
# The file may be read several times per configure (once per try_compile), so it only sets
# variables and never appends to them.

if(NOT PSOCAL_CROSS_TRIPLE)
  message(FATAL_ERROR "linux-cross.cmake: include it from a CPU file that sets PSOCAL_CROSS_TRIPLE")
endif()

set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_C_COMPILER ${PSOCAL_CROSS_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${PSOCAL_CROSS_TRIPLE}-g++)

# Debian's multiarch layout: find_package and find_library look in /usr/lib/<triple> (and
# /usr/lib/<triple>/cmake) before the architecture-independent /usr/lib and /usr/share.
set(CMAKE_LIBRARY_ARCHITECTURE ${PSOCAL_CROSS_TRIPLE})

# Target libraries and headers from the cross sysroot and the multiarch tree, never from the
# host's own architecture; programs (node, size, python) from the host.
set(CMAKE_FIND_ROOT_PATH /usr/${PSOCAL_CROSS_TRIPLE} /)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
# pkg-config, where a package is found through it, must read the target's .pc files.
set(ENV{PKG_CONFIG_LIBDIR} /usr/lib/${PSOCAL_CROSS_TRIPLE}/pkgconfig:/usr/share/pkgconfig)

# Shared libraries from the multiarch tree need their own dependencies at link time.
set(CMAKE_EXE_LINKER_FLAGS_INIT "-Wl,-rpath-link,/usr/lib/${PSOCAL_CROSS_TRIPLE}")
set(CMAKE_SHARED_LINKER_FLAGS_INIT "-Wl,-rpath-link,/usr/lib/${PSOCAL_CROSS_TRIPLE}")

# GCC notes ABI changes of parameter passing on ARM (-Wpsabi) for Eigen types; everything in
# a program is built by this one compiler, so the note is noise (and -Werror would fail it).
set(CMAKE_C_FLAGS_INIT "-Wno-psabi")
set(CMAKE_CXX_FLAGS_INIT "-Wno-psabi")

# The target's dynamic loader and C library come from the cross sysroot (-L); the multiarch
# libraries are on the loader's path through LD_LIBRARY_PATH. A forked child or a new thread
# does not get going under qemu-user here, so the cross test presets leave out GoogleTest death
# tests (*DeathTest*) and AReadOnlyDirectory* (a thread without capabilities), as well as the
# labels heavy, dbc (a host tool) and mcu. The cross presets build no psocal-sim, benchmarks or
# fuzz replays (PSOCAL_BUILD_TOOLS=OFF): those are the development host's.
find_program(PSOCAL_QEMU_USER_EXECUTABLE ${PSOCAL_QEMU_USER})
if(PSOCAL_QEMU_USER_EXECUTABLE)
  set(CMAKE_CROSSCOMPILING_EMULATOR
      ${PSOCAL_QEMU_USER_EXECUTABLE} -L /usr/${PSOCAL_CROSS_TRIPLE}
      -E LD_LIBRARY_PATH=/usr/lib/${PSOCAL_CROSS_TRIPLE})
endif()
