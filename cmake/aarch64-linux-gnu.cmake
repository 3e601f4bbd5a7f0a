# Cross build for the box (aarch64 Linux, e.g. Raspberry Pi 5 / CM4) from a
# Debian 12 x86-64 host with arm64 multiarch libraries installed.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

# Multiarch: arm64 libraries live in /usr/lib/aarch64-linux-gnu, headers are
# shared in /usr/include; CMake finds both through CMAKE_LIBRARY_ARCHITECTURE.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")

# Highway 1.0.3 + GCC 12: NEON intrinsics do not inline without +crypto
# (TOOLCHAIN.md). Cortex-A72/A76 (Pi 4/5) both have it.
set(CMAKE_C_FLAGS_INIT "-march=armv8-a+crypto")
set(CMAKE_CXX_FLAGS_INIT "-march=armv8-a+crypto")

# ctest runs aarch64 binaries under qemu. qemu's default "max" CPU has SVE2,
# and Highway would dispatch to it; a Cortex-A76 (Pi 5) makes it take NEON,
# the path the box runs (TOOLCHAIN.md).
set(CMAKE_CROSSCOMPILING_EMULATOR "qemu-aarch64;-cpu;cortex-a76" CACHE STRING "run aarch64 binaries")
