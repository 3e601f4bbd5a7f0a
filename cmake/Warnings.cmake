# Warnings for our own targets only (third-party headers are SYSTEM).
add_library(sw_warnings INTERFACE)
target_compile_options(sw_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual -Wimplicit-fallthrough)

# Bit-identical results on x86-64 and aarch64: the integer pipeline is exact
# by construction; after the sub-pixel step floating point must not be fused
# differently per target (aarch64 GCC contracts a*b+c into fmadd by default).
add_compile_options(-ffp-contract=off)
