# Generic bare-metal ARM toolchain (GNU Arm Embedded, arm-none-eabi).
#
# Layered like EmIL's toolchains: this file knows the compiler family and the embedded build
# rules; a CPU file (e.g. arm-none-eabi-cortex-m4f.cmake) sets PSOCAL_ARM_CPU_FLAGS and the
# processor name and then includes this one. Used on its own it builds for the compiler's
# default multilib.
#
# The file may be read several times per configure (once per try_compile), so it only sets
# variables and never appends to them.

set(CMAKE_SYSTEM_NAME Generic)
if(NOT CMAKE_SYSTEM_PROCESSOR)
  set(CMAKE_SYSTEM_PROCESSOR arm)
endif()

set(PSOCAL_ARM_TRIPLE arm-none-eabi)
set(CMAKE_C_COMPILER ${PSOCAL_ARM_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${PSOCAL_ARM_TRIPLE}-g++)
set(CMAKE_ASM_COMPILER ${PSOCAL_ARM_TRIPLE}-gcc)

# There is no OS to run a test executable, and linking one needs a linker script and startup
# code the compiler checks know nothing of: check the compilers by building a library.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

# Embedded rules for everything compiled with this toolchain: no exceptions or RTTI in C++,
# and one section per function and object so the linker's --gc-sections can drop whatever
# the image does not reach (the core instantiates float and double; firmware uses one).
# -Wno-psabi: GCC notes that the passing of some Eigen types changed in GCC 7.1; everything
# in an image is built by this one compiler, so the note is noise.
set(_psocal_arm_common "${PSOCAL_ARM_CPU_FLAGS} -ffunction-sections -fdata-sections")
set(CMAKE_C_FLAGS_INIT "${_psocal_arm_common}")
# EIGEN_GEMM_TO_COEFFBASED_THRESHOLD: Eigen evaluates a fixed-size product whose rows + columns
# + depth exceed 20 with its blocked GEMM kernel, whose workspace code has a heap fallback
# (aligned_malloc) that the heap trap refuses at link time; coefficient-based products of
# every fixed size have none (the quality report's 24x12 products are the largest).
set(CMAKE_CXX_FLAGS_INIT
    "${_psocal_arm_common} -fno-exceptions -fno-rtti -fno-threadsafe-statics -Wno-psabi -DEIGEN_GEMM_TO_COEFFBASED_THRESHOLD=1000")
set(CMAKE_ASM_FLAGS_INIT "${PSOCAL_ARM_CPU_FLAGS}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "-Wl,--gc-sections")
unset(_psocal_arm_common)

# Target libraries and headers come from the cross toolchain only; programs (code generators,
# size and nm) from the host. Packages are searched in both: the only one the core needs,
# Eigen, is header-only and architecture-independent, so the host's copy serves the target.
set(CMAKE_FIND_ROOT_PATH /usr/lib/${PSOCAL_ARM_TRIPLE})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
