cmake_minimum_required(VERSION 3.25)
project(stereoweigh VERSION 0.1.0 DESCRIPTION "Stereo-vision weigher firmware" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SW_BUILD_TESTS "Build the C++ tests" ON)
option(SW_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
# A sealed box measures only from its cameras: the box's firmware refuses the
# replay camera when sealed. Development builds that the tests drive (the
# host presets) turn this on to exercise the seal on recorded scenes; the
# box's build leaves it off, and `stereoweighd --version` says which.
option(SW_SEALED_REPLAY "a development build: a sealed box may still run on the replay camera" OFF)

include(cmake/Warnings.cmake)
include(cmake/Sanitizers.cmake)
include(cmake/Dependencies.cmake)
include(cmake/Version.cmake)

enable_testing()

add_subdirectory(firmware/core)
add_subdirectory(firmware/hal)
add_subdirectory(firmware/service)
add_subdirectory(firmware/app)
if(SW_BUILD_TESTS)
  add_subdirectory(tests)
endif()
include(cmake/Packaging.cmake)
