# Every dependency found the CMake way: find_package where the library ships
# a config, pkg-config where it ships a .pc file. No hard-coded paths: the
# aarch64 toolchain file points both at the arm64 multiarch directories.
find_package(PkgConfig REQUIRED)

# OpenCV: core and imgproc exist for arm64; calib3d and imgcodecs do not
# (see README). The firmware uses only core + imgproc everywhere so that the
# box and the laptop run the same code.
find_package(OpenCV 4 QUIET COMPONENTS core imgproc)
if(NOT OpenCV_FOUND)
  list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
  find_package(OpenCVModules REQUIRED)   # aarch64: see cmake/FindOpenCVModules.cmake
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PNG REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)   # SHA-256
find_package(ZLIB REQUIRED)                        # CRC-32
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 QUIET CONFIG)
if(NOT CLI11_FOUND)
  # Debian's libcli11-dev (arch: all) installs only under the build arch's
  # prefix; it is header-only, so the host copy serves the cross build too.
  find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp PATHS /usr/include NO_CMAKE_FIND_ROOT_PATH REQUIRED)
  add_library(CLI11::CLI11 INTERFACE IMPORTED)
  target_include_directories(CLI11::CLI11 SYSTEM INTERFACE ${CLI11_INCLUDE_DIR})
endif()

pkg_check_modules(HWY REQUIRED IMPORTED_TARGET libhwy)
pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET libmodbus)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
# Real hardware backends: built whenever their library is found.
pkg_check_modules(GPIOD IMPORTED_TARGET libgpiod)
pkg_check_modules(LIBCAMERA IMPORTED_TARGET libcamera)

if(SW_BUILD_TESTS)
  find_package(GTest REQUIRED)
  find_package(benchmark QUIET)
endif()

message(STATUS "stereoweigh deps: OpenCV ${OpenCV_VERSION}, Eigen ${Eigen3_VERSION}, Highway ${HWY_VERSION}, "
               "libmodbus ${MODBUS_VERSION}, libgpiod ${GPIOD_VERSION}, libcamera ${LIBCAMERA_VERSION}")
