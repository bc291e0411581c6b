# Warnings for project code only (third-party headers are included as SYSTEM).
add_library(psocal_warnings INTERFACE)
target_compile_options(psocal_warnings INTERFACE
  -Wall -Wextra -Wconversion -Wshadow -Werror)

# Rules of core/ and firmware/ logic: no exceptions, no RTTI.
add_library(psocal_embedded_rules INTERFACE)
target_compile_options(psocal_embedded_rules INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-fno-exceptions -fno-rtti>)
