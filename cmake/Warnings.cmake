# Warnings for our own targets only (third-party headers are SYSTEM).
add_library(sw_warnings INTERFACE)
target_compile_options(sw_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual -Wimplicit-fallthrough)

# Bit-identical results on x86-64 and aarch64: the integer pipeline is exact
# by construction; after the sub-pixel step floating point must not be fused
# differently per target (aarch64 GCC contracts a*b+c into fmadd by default).
add_compile_options(-ffp-contract=off)

# Code off the measuring path — the app's wiring (CLI, Modbus, service port,
# settings), the service layer and the tests — is built with -O1 in Release:
# it spends its time in I/O and waits, yet at -O3 it took over half of each
# build's compile time (run_cmd.cpp: 25.7 s at -O3, 25.4 at -O2, 18.1 at
# -O1). sw_core (the science) and sw_hal (whose simulated cameras touch every
# pixel) keep the build type's -O3; this comes after it on the command line.
add_library(sw_cold INTERFACE)
target_compile_options(sw_cold INTERFACE $<$<CONFIG:Release>:-O1>)
