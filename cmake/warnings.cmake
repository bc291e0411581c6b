# Warnings for project code only (third-party headers are included as SYSTEM).
add_library(psocal_warnings INTERFACE)
target_compile_options(psocal_warnings INTERFACE
  -Wall -Wextra -Wconversion -Wshadow -Werror)

# Rules of core/ and firmware/ logic: no exceptions, no RTTI.
add_library(psocal_embedded_rules INTERFACE)
target_compile_options(psocal_embedded_rules INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-fno-exceptions -fno-rtti>)

# clang (the fuzz preset): its -Wconversion also covers signedness, which gcc's does not, so
# -Wno-sign-conversion keeps one rule for both.
target_compile_options(psocal_warnings INTERFACE
  $<$<CXX_COMPILER_ID:Clang>:-Wno-sign-conversion>)
